"""Step 1 of the layout: the tight configuration (thesis §4.2.1, §4.3.3).

By default the traced geometry at the rods stage's scale (the knot as photographed,
scaled up just enough that every rod fits); with ``fixture.tight: reduce``,
ReduceRopeLength: each moving rod slides along the line to its unit's centre and stops
k·d + rod radius + clearance from it (k = crossings of that line with the drawing),
backed off (bisection) until the taut string keeps the knot. Then the distance
constraints (:mod:`pipeline.layout.constraints`), measured with the passes stacked.

Also the layout's one taut solver with its certificate (:func:`certifier`), which every
later step asks again for configurations it met before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import KnotError
from pipeline.geom.taut.strings import taut_strings
from pipeline.geom.taut.certify import cell_test
from pipeline.layout.constraints import meet_constraints
from pipeline.layout.loose import discs_overlap


class WorkingFrame:
    """Diagram mm → the rods stage's working frame (mm): a scaling by ``rods.scale``
    about ``rods.scale_centre``. (Not :class:`pipeline.svg.Frame`, a drawing's viewport.)"""

    def __init__(self, rods):
        self.c = np.asarray(rods.scale_centre)
        self.s = rods.scale

    def __call__(self, points):
        return self.c + (np.asarray(points, dtype=np.float64) - self.c) * self.s


@dataclass(frozen=True)
class Tight:
    """The tight configuration: rod id → (2,) centre (mm, working frame), the strands'
    plan curves (homotopy representatives, mm), the stationary rods' ids, the
    constraints' report and the stacking they were measured with
    (:func:`pipeline.layout.constraints.meet_constraints`)."""

    rods: dict
    strands: list
    stationary: set
    constraints: list
    stacking: str


def certifier(diagram, rods, string_d: float):
    """``certify(strands, centres)`` → (taut paths, (curves, CodeCheck) or None), or
    (None, None) when the solver refuses the configuration (a rod's disc cut by the
    string, overlapping discs).

    Both are pure in the curves' and centres' values, and the constraints, the loose
    search and the motion ask again for configurations they met before: each is solved
    once (keyed by the exact float64 bytes), from the latest solution as a warm start
    (:func:`pipeline.geom.taut.taut_path`'s ``warm``: the same answer, found faster)."""
    test = cell_test(diagram, string_d)
    solved: dict = {}
    last: dict = {}  # (strand count, rod count) → the latest taut paths: a near start for the next

    def certify(strands, centres):
        key = _configuration_key(strands, centres)
        if key not in solved:
            shape = (len(strands), len(centres))
            try:
                paths = taut_strings(strands, centres, rods.disc_radius_mm, warm=last.get(shape))
            except (ValueError, RuntimeError):
                paths = None
            if paths is not None:
                last[shape] = paths
            solved[key] = (None, None) if paths is None else (paths, test(paths, strands))
        paths, found = solved[key]
        return (None, None) if paths is None else (list(paths), found if found is None else (list(found[0]), found[1]))

    return certify


def tight_layout(diagram, rods, knot, fixture, frame, certify, string_d: float, clearance: float) -> Tight:
    """Step 1 (module docstring): the tight rods with the distance constraints met.

    ``fixture.tight`` is ``traced`` or ``reduce``; lengths in mm.

    Raises
    ------
    KnotError
        A constraint cannot be met, or the constrained configuration loses the knot.
    """
    strands = [np.asarray(s) for s in rods.strands]
    tight = {r.id: np.asarray(r.centre) for r in rods.rods}
    stationary = {r.id for r in rods.rods if r.stationary}
    if fixture.tight == "reduce":
        tight = _reduce_rope_length(diagram, rods, frame, tight, stationary, strands, certify, string_d, clearance)
    tight, strands, report, stacking = meet_constraints(knot, diagram, rods, tight, stationary, strands, certify,
                                                        string_d)
    _, found = certify(strands, [tight[i] for i in sorted(tight)])
    if found is None:
        raise KnotError("the tight configuration does not keep the knot", where="constraints",
                        fix="relax the distance constraints or trace rounder cells")
    return Tight(tight, strands, stationary, report, stacking)


def _configuration_key(strands, centres) -> bytes:
    """The exact values of some curves and rod centres, as one hashable key (sha256 of
    their float64 bytes and shapes)."""
    import hashlib

    h = hashlib.sha256()
    for points in (*strands, centres):
        arr = np.ascontiguousarray(np.asarray(points, dtype=np.float64))
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    h.update(str(len(strands)).encode())
    return h.digest()


def _reduce_rope_length(diagram, rods, frame, tight, stationary, strands, certify, string_d, clearance):
    """ReduceRopeLength (thesis §4.3.3): moving rods slide towards their unit's centre.

    The segment runs from each rod to the centre c; a rod stops at distance
    k·string_d + rod radius + clearance from c, k = crossings of the segment with
    the drawing (the thesis' formula omits the rod radius). If the taut string then
    loses the knot, all moves are scaled back by bisection.
    """
    import shapely

    centre = frame(np.mean([c.position for c in diagram.crossings], axis=0))
    drawing = shapely.MultiLineString([np.asarray(s) for s in strands])
    goal = {}
    for i, p in tight.items():
        if i in stationary:
            goal[i] = p
            continue
        seg = shapely.LineString([p, centre])
        hit = seg.intersection(drawing)
        k = len(shapely.get_parts(hit)) if not hit.is_empty else 0
        stop = k * string_d + rods.rod_radius_mm + clearance
        d = float(np.hypot(*(p - centre)))
        goal[i] = p if d <= stop else centre + (p - centre) * (stop / d)

    def at(f):
        return {i: tight[i] + f * (goal[i] - tight[i]) for i in tight}

    lo, hi = 0.0, 1.0
    if _valid(at(1.0), rods.disc_radius_mm, strands, certify):
        return at(1.0)
    for _ in range(20):
        mid = (lo + hi) / 2
        if _valid(at(mid), rods.disc_radius_mm, strands, certify):
            lo = mid
        else:
            hi = mid
    return at(lo)


def _valid(centres, disc_r, strands, certify) -> bool:
    pts = np.array([centres[i] for i in sorted(centres)])
    if discs_overlap(centres, disc_r):
        return False
    try:
        return certify(strands, list(pts))[1] is not None
    except (ValueError, RuntimeError):
        return False
