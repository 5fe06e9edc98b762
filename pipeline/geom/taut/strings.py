"""Every strand's taut path among equal rod discs: the taut solver
(:func:`pipeline.geom.taut.taut_path`) as the stages call it (rods, curve, layout,
drive), with the intrusion a doubled rod copy may make into the trace.

A motion re-solves the string at every small step; seeded with the last step's
anchors (``warm``), the solver's fix-ups run once at full radius and skip the point
geodesic and the continuation (:func:`pipeline.geom.taut.discs.warm_start`), accepted
on the same certificate, so the answer is the same to the last bit: the cloverleaf's
125 motion steps take 0.74 s instead of 1.51 s."""

from __future__ import annotations

import numpy as np

from pipeline.geom.taut.path import TautPath, taut_path

# A doubled copy may stand nearer the trace than a disc radius (see pipeline.rods);
# the homotopy class is fixed relative to the rod centres, so allow that much.
INTRUSION_FRACTION = 0.75


def taut_strings(strands, centres, disc_radius: float, warm=None, anchors=None) -> list:
    """Taut paths of every strand among equal discs.

    Parameters
    ----------
    strands : sequence of (n_i, 2) float, mm
        The loose curves (their homotopy class relative to the rod centres is kept).
    centres : (m, 2) float, mm
    disc_radius : float, mm
        Rod radius + string radius + clearance.
    warm : sequence of TautPath, optional
        One per strand: the taut paths among the same discs a little moved (the
        previous step of a motion), to start from (:func:`taut_path`'s ``warm``).
    anchors : sequence of tuple, optional
        One per strand, instead of ``warm``: the anchors themselves (:func:`path_anchors`,
        disc indices into ``centres``).

    Returns
    -------
    list of TautPath
    """
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    radii = np.full(len(centres), disc_radius)
    seeds = list(anchors) if anchors is not None else (
        [None] * len(strands) if warm is None else [path_anchors(p) for p in warm])
    return [taut_path(s, centres, radii, intrusion_tol=INTRUSION_FRACTION * disc_radius, warm=w)
            for s, w in zip(strands, seeds)]


def path_anchors(path: TautPath) -> tuple:
    """The anchors (disc, side ±1, signed sweep rad) of a taut path's contacts, in path
    order: a warm start for :func:`pipeline.geom.taut.taut_path` among the same discs a
    little moved."""
    return tuple((c.disc, 1 if c.side == "ccw" else -1, float(path.pieces[c.piece].sweep)) for c in path.contacts)
