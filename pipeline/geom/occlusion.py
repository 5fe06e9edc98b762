"""Occlusion removal for the arrangement fixture's vertical elements.

The middle pieces of the arrangement fixture are split by a vertical wall y' = f(x') (a staircase) that
passes through the centre of every vertical element: each vertical string section and, in the six-piece
variant, each rod standing through the block (W. Wang 2016, §4.1.2, §4.2.1 and Fig 4.14c; DESIGN.md §5
"One workable scheme for separation").  Such a wall exists when the elements' intervals on one axis
direction u are pairwise disjoint.  This module chooses u, slides each string section along its c-path
(avoiding crossing neighbourhoods) and, if no direction works, stretches the layout along u by the least
factor k ≥ 1 that makes one work.  The thesis removes occlusions by hand-guided moves (the proof of its
Proposition 2); this is an automatic search that meets the same certificate.

Method
------
* Window: an element's allowed centre projections u·x over its path minus the open forbidden discs, a
  union of closed intervals.  The stretch x ↦ c + (x − c) + (k − 1)·u·(u·(x − c)) is affine and maps
  u·x to u·c + k·(u·x − u·c), so the pieces of the path are cut by the discs once and each direction and
  stretch only re-projects them.
* 1-D core (:mod:`pipeline.geom.schedule`, :func:`~pipeline.geom.schedule.schedule_on_axis`): single-machine
  scheduling of lengths w_i with start windows.  A
  density test (jobs released in [r, d] need Σw ≤ d − r, on window hulls) rejects early; an
  earliest-deadline-first sweep tries first; for equal widths it is repeated with the forbidden regions of
  Garey, Johnson, Simons & Tarjan (SIAM J. Comput. 10(2), 1981), which makes it exact when every window
  is one interval (plain EDF is not exact for real-valued windows, even with equal lengths); otherwise,
  for n ≤ ``exact_limit`` (default 14, where the ≤ 91 big-M order binaries still solve in milliseconds),
  a MILP (scipy.optimize.milp / HiGHS) decides.  Above the bound a greedy failure counts as infeasible.
* Slack: gaps ≥ s everywhere ⇔ intervals of width w + s disjoint, so the largest slack is a bisection
  on s over the scheduler (exact for n ≤ ``exact_limit``, to 1e-6 relative and the MILP margin),
  finished by the exact optimum of the order it found: closed form min_{i<j} (b_j − a_i − Σ half-widths)
  / (j − i) for one-interval windows, else bisection with a leftmost greedy (exact for a fixed order).
* Directions: a 1° grid plus critical directions (the swap direction of every pair of window end points;
  for two rods also their joining line, where that pair is farthest apart), at most ``max_candidates``.
  Feasibility is monotone in k (a placement scaled about u·c stays in the scaled windows and its gaps
  grow), so a branch and bound over directions sorted by a lower bound on k (adjacent rods, window span)
  bisects k geometrically to 1e-3 relative.  Among the directions that reach the best k, each must beat
  the best slack so far in one call of the quick scheduler (no MILP) before its slack is bisected; the
  winner is then bisected with the exact one.  So k is searched exactly per direction (n ≤ 14), the slack
  across directions heuristically (ties: smallest angle).

Cost: cutting O(Σ m_i · D) for path vertices m_i and D discs; the candidate bounds O(P² + P·C) for P
piece end points and C candidates; per tested (direction, k) O(n²) for the sweep, O(n³ log ρ) for the
forbidden regions (ρ regions, kept as the sorted components of their union), and a MILP
only below the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geom.directions import candidate_angles
from pipeline.geom.schedule import (_EXACT_LIMIT, _inflated_slack, _max_slack, _schedule, _slack_bound,
                                    _span_slack_bound)

_K_RTOL, _TIE_RTOL = 1e-3, 1e-9  # the stretch bisection's tolerance; tried just above a bound (≫ noise)
_GEOM_TOL = 1e-9        # mm


@dataclass(frozen=True, eq=False)
class Element:
    """A vertical element (string section or rod) that needs its own interval on the axis.

    Attributes
    ----------
    key : str
        Unique name, e.g. ``"section 3-/4+"`` or ``"rod 5"``.
    width_mm : float
        Interval length needed on the axis (element width + wall + clearance), mm, > 0.
    path : (m, 2) float, mm
        Polyline the element may slide on; a rod (fixed) has m = 1.
    forbidden : tuple of (cx, cy, r)
        Discs (mm) the element's position must avoid (their interior; the boundary is allowed).
    """

    key: str
    width_mm: float
    path: np.ndarray
    forbidden: tuple = ()

    def __post_init__(self):
        path = np.array(self.path, dtype=np.float64).reshape(-1, 2)
        if len(path) == 0 or not np.all(np.isfinite(path)):
            raise ValueError(f"{self.key}: path must be a non-empty (m, 2) array of finite mm")
        if not (math.isfinite(self.width_mm) and self.width_mm > 0):
            raise ValueError(f"{self.key}: width_mm must be finite and > 0")
        discs = tuple(tuple(float(v) for v in d) for d in self.forbidden)
        if any(len(d) != 3 or d[2] < 0 or not all(map(math.isfinite, d)) for d in discs):
            raise ValueError(f"{self.key}: forbidden discs are (cx, cy, r) with finite r >= 0")
        path.setflags(write=False)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "forbidden", discs)

    @property
    def fixed(self) -> bool:
        """True for a rod (a single point)."""
        return len(self.path) == 1


@dataclass(frozen=True)
class Placement:
    """Where one element ended up (stretched frame).

    Attributes
    ----------
    key : str
    position : (x, y) mm
        Its centre, on its stretched path and outside its stretched forbidden discs.
    interval : (lo, hi) mm
        Occupied interval on the axis, centre u·position.
    window : ((lo, hi), ...) mm
        Its allowed centre projections; ``()`` when every point of its path is forbidden.
    """

    key: str
    position: tuple
    interval: tuple
    window: tuple


@dataclass(frozen=True)
class OcclusionPlan:
    """Result of :func:`plan_occlusion`.

    Attributes
    ----------
    feasible : bool
    axis_deg : float
        Direction of u in [0, 180) degrees.
    stretch : float
        k ≥ 1 (``max_stretch`` for an infeasible best attempt).
    centre : (x, y) mm
        Stretch centre.
    placements : tuple of Placement, input order
    slack_mm : float
        Smallest gap between adjacent intervals (≥ 0 when feasible, < 0 = worst overlap of the best
        attempt, inf for fewer than two elements).
    block_length_mm : float
        From the lowest interval start to the highest end.
    order : tuple of str
        Element keys by increasing axis coordinate.
    """

    feasible: bool
    axis_deg: float
    stretch: float
    centre: tuple
    placements: tuple
    slack_mm: float
    block_length_mm: float
    order: tuple

    def stretch_point(self, p) -> np.ndarray:
        """Map points ``(2,)`` or ``(m, 2)`` mm of the unstretched layout into the stretched frame."""
        return _stretch(np.asarray(p, dtype=np.float64), _unit(self.axis_deg), self.stretch,
                        np.asarray(self.centre, dtype=np.float64))

    def unstretch_point(self, p) -> np.ndarray:
        """Inverse of :meth:`stretch_point`."""
        return _stretch(np.asarray(p, dtype=np.float64), _unit(self.axis_deg), 1.0 / self.stretch,
                        np.asarray(self.centre, dtype=np.float64))

    def to_dict(self) -> dict:
        """Plain-Python (JSON-ready) form; a non-finite slack becomes ``None``."""
        return {
            "feasible": self.feasible, "axis_deg": self.axis_deg, "stretch": self.stretch,
            "centre": list(self.centre),
            "placements": [{"key": p.key, "position": list(p.position), "interval": list(p.interval),
                            "window": [list(w) for w in p.window]} for p in self.placements],
            "slack_mm": self.slack_mm if math.isfinite(self.slack_mm) else None,
            "block_length_mm": self.block_length_mm, "order": list(self.order),
        }


# --------------------------------------------------------------------------- geometry


def _unit(axis_deg):
    a = math.radians(axis_deg)
    return np.array([math.cos(a), math.sin(a)])


def _stretch(p, u, k, c):
    d = p - c
    return c + d + (k - 1.0) * np.multiply.outer(d @ u, u)


def _allowed_pieces(element) -> np.ndarray:
    """(P, 2, 2) mm: end points of the closed sub-segments of the path outside every open disc."""
    path = element.path
    segs = [(path[0], path[0])] if len(path) == 1 else list(zip(path[:-1], path[1:]))
    out = []
    for a, b in segs:
        d = b - a
        keep = [(0.0, 1.0)]
        for cx, cy, r in element.forbidden:
            f = a - (cx, cy)
            qa, qb, qc = d @ d, 2.0 * (f @ d), f @ f - r * r
            if qa == 0.0:   # a point: removed iff strictly inside
                cut = (-np.inf, np.inf) if qc < 0 else None
            else:
                disc = qb * qb - 4.0 * qa * qc
                # tangency (disc <= 0) removes nothing: the boundary is allowed
                cut = None if disc <= 0 else ((-qb - math.sqrt(disc)) / (2 * qa),
                                              (-qb + math.sqrt(disc)) / (2 * qa))
            if cut is not None:
                keep = [iv for t0, t1 in keep
                        for iv in ((t0, min(t1, cut[0])), (max(t0, cut[1]), t1)) if iv[0] <= iv[1]]
        for t0, t1 in keep:
            # exact vertices at t = 0, 1 keep adjacent pieces' projections identical, so they merge
            pa = a if t0 == 0.0 else a + t0 * d
            pb = b if t1 == 1.0 else a + t1 * d
            out.append((pa, pb))
    return np.array(out, dtype=np.float64).reshape(-1, 2, 2)


def _unit_window(pieces, u):
    """Merged window at k = 1 of pieces ``(P, 2, 2)`` on axis u."""
    return _window_of(pieces[:, 0] @ u, pieces[:, 1] @ u)


def _window_of(qa, qb) -> np.ndarray:
    """:func:`_merge` of the intervals between the projections ``qa``, ``qb`` (P,): the same floats
    (Python's ``min``/``max`` of each pair, a sort of the pairs, the same merge), on plain floats
    rather than numpy rows, which is most of the cost at these sizes."""
    iv = [(b, a) if b < a else (a, b) if b > a else (a, a) for a, b in zip(qa.tolist(), qb.tolist())]
    iv.sort()
    out = []
    for lo, hi in iv:
        if out and lo <= out[-1][1]:
            if hi > out[-1][1]:
                out[-1][1] = hi
        else:
            out.append([lo, hi])
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def _hull_of(qa, qb) -> tuple:
    """(first lo, last hi) of :func:`_window_of` without merging: the least lo and the greatest hi
    (the last merged piece's end is the running maximum over all pieces); exact unless the extreme
    is a zero or not finite, which merges."""
    lo, hi = np.minimum(qa, qb).min(), np.maximum(qa, qb).max()
    if not (lo and hi and math.isfinite(lo) and math.isfinite(hi)):
        win = _window_of(qa, qb)
        return win[0, 0], win[-1, 1]
    return lo, hi


def _scale(win, uc, k):
    return uc + k * (win - uc)


def element_window(element, axis_deg, stretch=1.0, centre=(0, 0)) -> tuple:
    """Allowed centre projections of one element, stretched frame.

    Parameters
    ----------
    element : Element
    axis_deg : float
        Direction of u, degrees.
    stretch : float
        k ≥ 1 (any k > 0 works).
    centre : (2,) float, mm
        Stretch centre c.

    Returns
    -------
    tuple of (lo, hi), mm
        Sorted disjoint closed intervals; ``()`` if the whole path is forbidden.  A rod gives one
        degenerate interval.  Cost O(m·D) for m path vertices and D discs.
    """
    u = _unit(axis_deg)
    win = _scale(_unit_window(_allowed_pieces(element), u), float(np.asarray(centre, float) @ u), stretch)
    return tuple((float(a), float(b)) for a, b in win)


def lower_bound_block_length(elements) -> float:
    """Sum of widths, mm: the least block length any axis direction and stretch can give."""
    return float(sum(e.width_mm for e in elements))


# --------------------------------------------------------------------------- direction search


def _lower_bounds(units, pieces, fixed, w):
    """(C,) lower bound on k per direction: adjacent rods and the window span."""
    n, C = len(w), len(units)
    lb = np.ones(C)
    hlo, hhi = np.full((n, C), np.inf), np.full((n, C), -np.inf)
    for i, pc in enumerate(pieces):
        if len(pc):
            q = pc.reshape(-1, 2) @ units.T
            hlo[i], hhi[i] = q.min(axis=0), q.max(axis=0)
    if fixed.sum() >= 2:
        q = hlo[fixed]
        ws = w[fixed]
        idx = np.argsort(q, axis=0, kind="stable")
        qs, wsd = np.take_along_axis(q, idx, 0), ws[idx]
        need, gap = (wsd[1:] + wsd[:-1]) / 2, np.diff(qs, axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(gap > 0, need / gap, np.inf)
        lb = np.maximum(lb, ratio.max(axis=0))
    if n >= 2 and np.all(np.isfinite(hlo)):
        span = hhi.max(axis=0) - hlo.min(axis=0)
        need = w.sum() - np.sort(w)[-2:].sum() / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            lb = np.maximum(lb, np.where(span > 0, need / span, np.inf if need > 0 else 1.0))
    return lb


def plan_occlusion(elements, centre, *, max_stretch=4.0, angle_step_deg=1.0,
                   max_candidates=2000) -> OcclusionPlan:
    """Choose an axis, a least stretch and element positions so the vertical elements do not occlude.

    Parameters
    ----------
    elements : sequence of Element
        Unique keys.
    centre : (2,) float, mm
        Stretch centre c.
    max_stretch : float
        Largest k tried (≥ 1).
    angle_step_deg : float
        Grid step of the direction search, degrees.
    max_candidates : int
        Cap on the number of directions (grid + critical), deterministic subsampling.

    Returns
    -------
    OcclusionPlan
        Smallest k (to 1e-3 relative) over the candidate directions and, for it, the largest slack.
        If even ``max_stretch`` fails everywhere: feasible=False, stretch=max_stretch and the
        direction and placement (in window-midpoint order) with the least overlap.  An element whose
        whole path is forbidden makes every direction fail; its best-attempt position ignores the
        discs and its window is reported as ``()``.
    """
    elements = list(elements)
    keys = [e.key for e in elements]
    if len(set(keys)) != len(keys):
        raise ValueError("element keys must be unique")
    if not max_stretch >= 1.0:
        raise ValueError("max_stretch must be >= 1")
    c = np.asarray(centre, dtype=np.float64).reshape(2)
    n = len(elements)
    if n == 0:
        return OcclusionPlan(True, 0.0, 1.0, tuple(map(float, c)), (), math.inf, 0.0, ())
    w = np.array([e.width_mm for e in elements])
    fixed = np.array([e.fixed for e in elements])
    pieces = [_allowed_pieces(e) for e in elements]
    # an element with no allowed point makes every direction infeasible; its whole path is kept
    # only to show a best-attempt position
    shown = [pc if len(pc) else _allowed_pieces(Element(e.key, e.width_mm, e.path))
             for pc, e in zip(pieces, elements)]
    pts = [np.unique(pc.reshape(-1, 2), axis=0) for pc in shown]
    owner = np.concatenate([np.full(len(p), i) for i, p in enumerate(pts)])
    angles = candidate_angles(np.vstack(pts), owner, fixed, angle_step_deg, max_candidates, _GEOM_TOL)
    units = np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], axis=1)
    lbs = _lower_bounds(units, pieces, fixed, w)

    cache = {}

    def unit_windows(ci):
        if ci not in cache:
            cache[ci] = [_unit_window(pc, units[ci]) if len(pc) else np.zeros((0, 2)) for pc in pieces]
        return cache[ci]

    def windows(ci, k):
        uc = float(c @ units[ci])
        return [_scale(win, uc, k) for win in unit_windows(ci)]

    if any(len(pc) == 0 for pc in pieces):
        # an empty window fails every schedule, so the search below would record nothing
        return _best_attempt(elements, shown, pieces, w, angles, units, c, max_stretch, cache)

    # branch and bound over directions by increasing lower bound; records: (k, ci, centres)
    best_k, records = None, []
    for ci in np.lexsort((np.arange(len(angles)), lbs)):
        target = max_stretch if best_k is None else best_k
        lo = max(1.0, float(lbs[ci]))
        if lo > target * (1 + 1e-12):
            break
        cent = _schedule(windows(ci, target), w)
        if cent is None:
            continue
        hi = target
        if hi > lo * (1 + 1e-12):
            probe = max(lo, hi / (1 + _K_RTOL))
            got = _schedule(windows(ci, probe), w)
            if got is not None:
                hi, cent = probe, got
                if probe > lo:
                    # a bound above 1 is often tight: at exactly lo no slack, the last bit decides
                    tight = lo * (1 + _TIE_RTOL) if lbs[ci] > 1.0 else lo
                    got = _schedule(windows(ci, tight), w)
                    if got is not None:
                        hi, cent = tight, got
                    else:
                        while hi > lo * (1 + _K_RTOL):
                            mid = math.sqrt(lo * hi)
                            got = _schedule(windows(ci, mid), w)
                            lo, hi, cent = (lo, mid, got) if got is not None else (mid, hi, cent)
        best_k = hi if best_k is None else min(best_k, hi)
        records.append((hi, int(ci), cent))

    if best_k is None:
        return _best_attempt(elements, shown, pieces, w, angles, units, c, max_stretch, cache)

    # among directions feasible at best_k, the largest slack: visit them by the hull bound of their
    # own order; each one must first beat the best so far with the quick scheduler (one call), only
    # then is its slack bisected; the winner is finally bisected with the exact scheduler
    ties = []
    for k, ci, cent in records:
        if k == best_k:   # best_k is one of the recorded values, so equality is exact
            wins = windows(ci, best_k)
            order = np.lexsort((np.arange(n), cent))
            bound = _slack_bound(np.array([v[0, 0] for v in wins])[order],
                                 np.array([v[-1, 1] for v in wins])[order], w[order])
            ties.append((-bound, ci, cent, wins))
    ties.sort(key=lambda t: (t[0], t[1]))
    best = None
    for _, ci, cent, wins in ties:
        if best is not None and (n < 2 or _span_slack_bound(wins, w) <= best[0]):
            continue
        slack, cent = _inflated_slack(wins, w, cent, 0, -np.inf if best is None else best[0])
        if best is None or slack > best[0]:
            best = (slack, ci, cent, wins)
    slack, ci, cent, wins = best
    slack, cent = _inflated_slack(wins, w, cent, _EXACT_LIMIT, slack)
    return _finish(True, elements, shown, pieces, w, angles[ci], units[ci], best_k, c, cent,
                   max(slack, 0.0) if slack > -_GEOM_TOL else slack, wins)


def _best_attempt(elements, shown, pieces, w, angles, units, c, k, cache=None):
    """Infeasible: at stretch k, the direction whose window-midpoint order overlaps least.

    The directions are visited in index order and one is skipped when its hull bound cannot beat
    the best slack so far. The bound needs only the windows' ends, so it is first taken for every
    direction at once from one product per element (:func:`_rough_bounds`), whose rounding differs
    from the per-direction projections by far less than a margin: a direction whose rough bound is
    below the best by more than the margin, in an order no rounding can change, is skipped as the
    exact bound would skip it; every other one is judged exactly as before. So the same
    directions are evaluated and the result is the same floats. ``cache`` holds the search's unit
    windows of ``pieces`` by direction index."""
    cache = {} if cache is None else cache
    rough, unsure, margin = _rough_bounds(shown, w, units, c, k)
    best = None
    for ci in range(len(angles)):
        if best is not None and not unsure[ci] and rough[ci] + margin <= best[0]:
            continue   # the exact hull bound is below the best too
        u = units[ci]
        uc = float(c @ u)
        known = cache.get(ci)
        if known is not None and all(len(pc) for pc in pieces):
            proj, unit = None, known
            ends = np.array([(v[0, 0], v[-1, 1]) for v in unit])
        else:
            proj = [(pc[:, 0] @ u, pc[:, 1] @ u) for pc in shown]
            unit = None
            ends = np.array([_hull_of(qa, qb) for qa, qb in proj])
        ends = _scale(ends, uc, k)
        mid = (ends[:, 0] + ends[:, 1]) / 2
        order = np.lexsort((np.arange(len(w)), mid))
        bound = _slack_bound(ends[:, 0][order], ends[:, 1][order], w[order])
        if best is not None and bound <= best[0]:
            continue   # the hull bound cannot beat the best exact value
        if unit is None:
            unit = [_window_of(qa, qb) for qa, qb in proj]
        wins = [_scale(v, uc, k) for v in unit]
        slack, cent = _max_slack(wins, w, order)
        if best is None or slack > best[0]:
            best = (slack, ci, cent)
    slack, ci, cent = best
    uc = float(c @ units[ci])
    wins = [_scale(_unit_window(pc, units[ci]), uc, k) if len(pc) else np.zeros((0, 2)) for pc in pieces]
    return _finish(False, elements, shown, pieces, w, angles[ci], units[ci], k, c, cent, slack, wins)


def _rough_bounds(shown, w, units, c, k):
    """(bound (C,), unsure (C,) bool, margin): :func:`_best_attempt`'s hull bound per direction from
    one matrix product per element, and a margin that covers its difference from the exact one.

    The product rounds differently from the per-direction projections, by a few ulps of the
    coordinates; ``margin`` is 1e-9 of the problem's scale, millions of times more. The midpoint
    order is the exact one when neighbouring midpoints are more than twice the margin apart;
    otherwise (or on a non-finite value) the direction is ``unsure`` and judged exactly."""
    n, C = len(w), len(units)
    lo, hi = np.empty((n, C)), np.empty((n, C))
    for i, pc in enumerate(shown):
        q = pc.reshape(-1, 2) @ units.T
        lo[i], hi[i] = q.min(axis=0), q.max(axis=0)
    uc = units @ c
    lo, hi = uc + k * (lo - uc), uc + k * (hi - uc)
    scale = 1.0 + float(np.max(np.abs(np.concatenate([pc.reshape(-1) for pc in shown])))) \
        + float(np.abs(c).sum()) + float(w.sum())
    margin = 1e-9 * (1.0 + k) * scale
    mid = (lo + hi) / 2
    order = np.argsort(mid, axis=0, kind="stable")
    unsure = ~np.all(np.isfinite(mid), axis=0)
    if n >= 2:
        unsure |= np.any(np.diff(np.take_along_axis(mid, order, 0), axis=0) <= 2 * margin, axis=0)
    if n < 2:
        return np.full(C, np.inf), unsure, margin
    lo, hi, wo = np.take_along_axis(lo, order, 0), np.take_along_axis(hi, order, 0), w[order]
    g = np.vstack([np.zeros((1, C)), np.cumsum((wo[:-1] + wo[1:]) / 2, axis=0)])
    # min over i < j of (hi_j − lo_i − (g_j − g_i)) / (j − i), taken one gap d = j − i at a
    # time: the same terms as over all pairs at once, without gathering (n²/2, C) arrays
    bound = np.full(C, np.inf)
    for d in range(1, n):
        terms = (hi[d:] - lo[:-d] - (g[d:] - g[:-d])) / d
        bound = np.minimum(bound, np.min(terms, axis=0))
    return bound, unsure | ~np.isfinite(bound), 4 * margin


def _position(pc, u, uc, k, c, p):
    """A point of the stretched pieces whose projection is p (the nearest piece if rounding bites)."""
    qa, qb = pc[:, 0] @ u, pc[:, 1] @ u
    q = uc + (p - uc) / k
    miss = np.maximum(np.minimum(qa, qb) - q, 0.0) + np.maximum(q - np.maximum(qa, qb), 0.0)
    j = int(np.argmin(miss))
    span = qb[j] - qa[j]
    tau = 0.0 if span == 0 else min(max((q - qa[j]) / span, 0.0), 1.0)
    return _stretch(pc[j, 0] + tau * (pc[j, 1] - pc[j, 0]), u, k, c)


def _finish(feasible, elements, shown, pieces, w, angle, u, k, c, cent, slack, wins):
    uc = float(c @ u)
    placements = tuple(
        Placement(e.key, tuple(float(v) for v in _position(sh, u, uc, k, c, cent[i])),
                  (float(cent[i] - w[i] / 2), float(cent[i] + w[i] / 2)),
                  tuple((float(a), float(b)) for a, b in wins[i]))
        for i, (e, sh) in enumerate(zip(elements, shown)))
    order = np.lexsort((np.arange(len(w)), cent))
    length = float(np.max(cent + w / 2) - np.min(cent - w / 2))
    return OcclusionPlan(bool(feasible), float(angle), float(k), (float(c[0]), float(c[1])), placements,
                         float(slack), length, tuple(elements[i].key for i in order))
