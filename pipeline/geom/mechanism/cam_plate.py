"""A turning cam's plate in its own frame (thesis §4.3.4): each slot is the pin's path
seen from the turning plate, and slots on one plate must keep a wall between them
(:func:`pipeline.geom.mechanism.check.kinematic_report` asks ``2·(rod radius +
clearance) + wall`` centre to centre; :mod:`pipeline.drive.parts` cuts them).
"""

from __future__ import annotations

import math

import numpy as np


def cam_slot(mech, s, th, x):
    """The slot's centreline in the plate's frame (steps, 2): the pin's path seen from
    the plate, R(−sense·θ)·(X − O)."""
    o = np.asarray(mech.shafts[s.shaft])
    a = -mech.sense * np.radians(th)
    rel = x - o[None, :]
    return np.stack([np.cos(a) * rel[:, 0] - np.sin(a) * rel[:, 1], np.sin(a) * rel[:, 0] + np.cos(a) * rel[:, 1]],
                    axis=1)


def plates(mech, st, th, table, need: float):
    """(largest plate radius mm, least slot-to-slot centreline distance mm, which pair).

    The distance is exact where it is below ``need`` (the first pair, in slider order, at
    the least distance); when no two slots of a plate come within ``need``, it is
    ``math.inf`` and the pair None. Only the sample pairs closer than ``need`` are
    measured (:func:`pipeline.geom.neighbours.close_pairs`), with the formula every pair
    of samples was measured with before: the same value, and the same pair named, at a
    cost that grows with the close samples, not with sliders² × steps² (90 % of a chain of
    10 overhands' drive, 253 s of a chain of 60's, on turning plates that all fail).
    """
    from pipeline.geom.neighbours import close_pairs

    slots = {s.index: cam_slot(mech, s, th, table[s.index][1]) for s in mech.sliders}
    radius = max(float(np.max(np.hypot(*sl.T))) for sl in slots.values()) + st.rod_r + st.clearance + 2 * st.wall
    rank = {s.index: k for k, s in enumerate(mech.sliders)}
    best, who, who_rank = math.inf, None, None
    for shaft in sorted({s.shaft for s in mech.sliders}):
        members = [s.index for s in mech.sliders if s.shaft == shaft]
        pts = np.concatenate([slots[i] for i in members])
        owner = np.repeat(np.asarray([rank[i] for i in members]), [len(slots[i]) for i in members])
        pairs = close_pairs(pts, need * (1.0 + 1e-9) + 1e-9)
        a, b = owner[pairs[:, 0]], owner[pairs[:, 1]]
        other = a != b
        if not np.any(other):
            continue
        i, j = pairs[other, 0], pairs[other, 1]
        d = np.hypot(pts[i, 0] - pts[j, 0], pts[i, 1] - pts[j, 1])
        lo, hi = np.minimum(a[other], b[other]), np.maximum(a[other], b[other])
        below = d < need   # the pairs found a hair beyond need (the search radius's margin) are not gaps
        if not np.any(below):
            continue
        d, lo, hi = d[below], lo[below], hi[below]
        at = np.lexsort((hi, lo, d))[0]   # the least distance, then the first pair in slider order
        if d[at] < best or (d[at] == best and (int(lo[at]), int(hi[at])) < who_rank):
            best, who_rank = float(d[at]), (int(lo[at]), int(hi[at]))
            who = f"of sliders {mech.sliders[lo[at]].index} and {mech.sliders[hi[at]].index}"
    return radius, best, who
