"""Every strand's taut path among equal rod discs: the taut solver
(:func:`pipeline.geom.taut.taut_path`) as the stages call it (rods, curve, layout,
drive), with the intrusion a doubled rod copy may make into the trace."""

from __future__ import annotations

import numpy as np

from pipeline.geom.taut.path import taut_path

# A doubled copy may stand nearer the trace than a disc radius (see pipeline.rods);
# the homotopy class is fixed relative to the rod centres, so allow that much.
INTRUSION_FRACTION = 0.75


def taut_strings(strands, centres, disc_radius: float) -> list:
    """Taut paths of every strand among equal discs.

    Parameters
    ----------
    strands : sequence of (n_i, 2) float, mm
        The loose curves (their homotopy class relative to the rod centres is kept).
    centres : (m, 2) float, mm
    disc_radius : float, mm
        Rod radius + string radius + clearance.

    Returns
    -------
    list of TautPath
    """
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    radii = np.full(len(centres), disc_radius)
    return [taut_path(s, centres, radii, intrusion_tol=INTRUSION_FRACTION * disc_radius) for s in strands]
