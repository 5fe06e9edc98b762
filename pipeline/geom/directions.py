"""The occlusion plan's candidate directions (:func:`pipeline.geom.occlusion.plan_occlusion`):
a grid of angles, then the critical angles of point pairs of different elements, along
the pair (two fixed rods meet in projection) or across it (a window's end meets another
element's), capped by an even, deterministic subsample of each sorted set. Degrees.
"""

from __future__ import annotations

import numpy as np

PAIR_BLOCK = 1 << 20      # point pairs per block of the critical angles


def candidate_angles(points, owner, fixed, step, cap, tol_mm):
    """Sorted candidate directions, degrees: a grid, then rod-pair, then window-end critical
    angles (of pairs farther apart than ``tol_mm``, the occlusion plan's tolerance).

    The critical angles of all point pairs of different elements are found a block of
    rows at a time (about ``PAIR_BLOCK`` pairs), each block's rounded angles made unique
    before the blocks are joined: the same values as from every pair at once, without the
    pair arrays of a long chain (O(points²) of them: 18 s of a chain of 30 overhands'
    layout went to building and sorting them whole)."""
    grid = np.arange(0.0, 180.0, step)
    if len(grid) > cap:
        grid = grid[np.unique(np.linspace(0, len(grid) - 1, cap).round().astype(int))]
    n = len(points)
    found = ([], [])   # per block: the rounded angles of pairs of fixed elements, of the others
    rows = max(1, PAIR_BLOCK // max(n, 1))
    for i0 in range(0, max(n - 1, 0), rows):
        a, b = _pairs_from_rows(i0, min(n - 1, i0 + rows), n)
        keep = owner[a] != owner[b]
        a, b = a[keep], b[keep]
        d = points[b] - points[a]
        ok = np.hypot(d[:, 0], d[:, 1]) > tol_mm
        a, b, d = a[ok], b[ok], d[ok]
        along = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
        both = fixed[owner[a]] & fixed[owner[b]]
        for out, g in zip(found, (np.r_[along[both], along[both] + 90.0], along[~both] + 90.0)):
            out.append(np.unique(np.round(np.mod(g, 180.0), 9)))
    chosen = [grid]
    for parts in found:
        g = np.unique(np.concatenate(parts)) if parts else np.zeros(0)
        g = g[(g < 180.0 - 1e-9)]
        g = np.setdiff1d(g, np.round(np.concatenate(chosen), 9))
        room = cap - sum(len(c) for c in chosen)
        if room <= 0:
            break
        if len(g) > room:   # deterministic even subsample of the sorted angles
            g = g[np.unique(np.linspace(0, len(g) - 1, room).round().astype(int))]
        chosen.append(g)
    return np.unique(np.concatenate(chosen))


def _pairs_from_rows(i0: int, i1: int, n: int):
    """The pairs (a, b), a in [i0, i1), a < b < n, row by row (``np.triu_indices(n, 1)``'s
    rows i0 to i1 − 1)."""
    a = np.arange(i0, i1)
    counts = n - 1 - a
    start = np.cumsum(counts) - counts
    ai = np.repeat(a, counts)
    bi = np.arange(int(counts.sum())) - np.repeat(start, counts) + ai + 1
    return ai, bi
