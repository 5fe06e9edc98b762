"""The forbidden start regions of Garey, Johnson, Simons & Tarjan (SIAM J. Comput. 10(2),
1981) for the occlusion plan's schedules (:mod:`pipeline.geom.schedule`): equal lengths p,
release times r and deadlines d (mm along the cut axis). With them, an earliest-deadline-
first sweep is exact for one-interval windows. The regions are open intervals kept as the
sorted components of their union (:class:`_Regions`), so pushing a point out of them is a
binary search; each deadline's back-schedule is kept between release times and stepped as
a row of one array.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right

import numpy as np


def _outside(x, regions, forward: bool):
    """``x`` pushed out of every open region that contains it, to the region's upper end
    (``forward``) or lower end, repeated until no region contains it. ``regions``: a
    :class:`_Regions` (a binary search) or a sequence of (a, b) (passes over it)."""
    if isinstance(regions, _Regions):
        return regions.outside(x, forward)
    moved = True
    while moved:
        moved = False
        for a, b in regions:
            if a < x < b:
                x, moved = (b if forward else a), True
    return x


class _Regions:
    """Open intervals (a, b), kept as the sorted, disjoint components of their union
    (intervals that overlap merge; ones that only touch do not, the shared end being in
    neither), so that pushing a point out of them is a binary search.

    Repeated passes over the intervals move a point inside a component to an interval's
    end that lies inside the component again, until it reaches the component's own end:
    the same float, found in O(log ρ) instead of O(ρ²). It was the forbidden regions'
    cost (:func:`_gjst_regions`): most of the layout stage for a chain of 30 overhands."""

    def __init__(self):
        self.lo, self.hi = [], []
        self.count = 0  # intervals added, empty ones too (they forbid nothing)

    def __len__(self) -> int:
        return self.count

    def __iter__(self):
        return iter(zip(self.lo, self.hi))

    def append(self, interval):
        """Add an open interval; returns the component it is now part of, (lo, hi), or None
        when it is empty. Only points inside that component are pushed differently."""
        a, b = interval
        self.count += 1
        if not a < b:
            return None
        first = bisect_right(self.hi, a)       # the first component ending after a
        last = bisect_left(self.lo, b) - 1     # the last one starting before b
        if first <= last:
            a, b = min(a, self.lo[first]), max(b, self.hi[last])
        self.lo[first:last + 1] = [a]
        self.hi[first:last + 1] = [b]
        return a, b

    def outside(self, x, forward: bool):
        k = bisect_left(self.lo, x) - 1        # the last component starting before x
        if k >= 0 and x < self.hi[k]:
            return self.hi[k] if forward else self.lo[k]
        return x

    def below_all(self, x) -> np.ndarray:
        """:meth:`outside` of every point of ``x`` (an array), pushed down (``forward``
        False): the same comparisons, as one binary search."""
        if not self.lo:
            return x
        lo, hi = np.asarray(self.lo, dtype=np.float64), np.asarray(self.hi, dtype=np.float64)
        k = np.searchsorted(lo, x, side="left") - 1   # the last component starting before x
        kk = np.maximum(k, 0)
        return np.where((k >= 0) & (x < hi[kk]), lo[kk], x)


def _gjst_regions(r, d, p):
    """Forbidden start regions of Garey–Johnson–Simons–Tarjan for equal lengths p: open
    intervals (:class:`_Regions`), or None if some set of jobs cannot fit.

    For each release time r_i (latest first) and each deadline d_j, the m jobs released at
    or after r_i and due by d_j are back-scheduled from d_j, never starting in a region
    (m steps x ← push(x − p)); the earliest such start bounds a new region. As r_i falls,
    a deadline's m only grows and the regions change only inside the component a new one
    joins, so each deadline's chain of starts is kept: it is cut back to its first step
    that lands in the changed component and then run on to its m. Every step is the one
    the chain from scratch takes, so the floats are the same; the steps are O(n²) in all
    where the chains rarely reach the changed component (they end near the latest
    release, where the new region lies), O(n³) at worst.

    The chains are the rows of one array, cut and stepped together (:func:`_cut_chains`,
    :func:`_run_chains`: a step of every chain that needs one is one binary search of the
    regions' components, vectorised). Run one Python call per chain step, they were 1.3
    million calls and 20 s of a chain of 20 overhands' layout (80 s)."""
    regions = _Regions()
    tol = 1e-12 * (1.0 + np.max(np.abs(d)))
    deadlines = np.unique(d)                          # one chain per deadline, a row
    row_of = np.searchsorted(deadlines, d)            # each job's deadline's row
    starts = np.zeros((len(deadlines), len(d) + 1))   # starts[j, t]: chain j after t steps
    starts[:, 0] = deadlines
    steps = np.zeros(len(deadlines), dtype=np.int64)  # the steps each chain has taken
    due = np.zeros(len(deadlines), dtype=np.int64)    # jobs released so far, due by each deadline
    seen = np.zeros(len(deadlines), dtype=bool)       # the deadlines of the jobs released so far
    changed = None
    for ri in np.unique(r)[::-1]:
        if changed is not None:   # every chain so far is met again: the job sets only grow
            _cut_chains(starts, steps, p, *changed)
        new = row_of[r == ri]   # the jobs released at ri join every set due at or after theirs
        due += np.cumsum(np.bincount(new, minlength=len(deadlines)))
        seen[new] = True
        rows = np.flatnonzero(seen)   # each deadline's m: its whole set, the binding one
        m = due[rows]
        _run_chains(starts, steps, rows, m, p, regions)
        cmin = starts[rows, m].min()
        if cmin < ri - tol:
            return None
        changed = regions.append((cmin - p, ri)) if cmin < ri + p else None
    return regions


def _cut_chains(starts, steps, p, lo, hi) -> None:
    """Forget, in every chain, every step from the first whose value before its push
    (``starts[j, t] − p`` for step t + 1; the values fall with t) lies in (lo, hi).

    A chain is cut exactly when one of its values lies in (lo, hi) (then the first below
    hi is one of them), so only chains whose first value is above lo and whose last is
    below hi are looked at step by step."""
    live = np.flatnonzero(steps > 0)
    if not len(live):
        return
    live = live[(starts[live, 0] - p > lo) & (starts[live, steps[live] - 1] - p < hi)]
    if not len(live):
        return
    width = int(steps[live].max())
    before = starts[live, :width] - p
    below = (before < hi) & (np.arange(width)[None, :] < steps[live, None])
    t = below.argmax(axis=1)   # the first step whose value is below hi (if any is)
    cut = below.any(axis=1) & (before[np.arange(len(live)), t] > lo)
    steps[live[cut]] = t[cut]


def _run_chains(starts, steps, rows, m, p, regions) -> None:
    """Step the chains ``rows`` on to ``m`` steps each (the steps not yet taken): x ←
    push(x − p), pushed down out of the regions (:meth:`_Regions.below_all`, for all the
    chains at once)."""
    need = m - steps[rows]
    todo = need > 0
    if not todo.any():
        return
    rows, need = rows[todo], need[todo]
    for k in range(int(need.max())):
        if k:
            more = need > k
            rows, need = rows[more], need[more]
        at = steps[rows]
        starts[rows, at + 1] = regions.below_all(starts[rows, at] - p)
        steps[rows] = at + 1
