"""The occlusion plan's 1-D core (:mod:`pipeline.geom.occlusion`): single-machine
scheduling of lengths w_i with start windows (unions of closed intervals, mm along the
cut axis), and the largest slack between them.

A density test (jobs released in [r, d] need Σw ≤ d − r, on window hulls) rejects early;
an earliest-deadline-first sweep tries first; for equal widths it is repeated with the
forbidden regions of Garey, Johnson, Simons & Tarjan (SIAM J. Comput. 10(2), 1981;
:mod:`pipeline.geom.forbidden`), which makes it exact when every window is one interval; otherwise, for n ≤
``exact_limit``, a MILP (scipy.optimize.milp / HiGHS) decides. Cost per call: O(n²) for
the sweep, O(n³ log ρ) for the forbidden regions (ρ regions, kept as the sorted
components of their union), and a MILP only below the bound.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.forbidden import _gjst_regions, _outside

_EXACT_LIMIT = 14       # largest n handed to the MILP
_MILP_MARGIN = 1e-6     # mm added to every MILP gap, so the re-placement in exact arithmetic succeeds
_MILP_NODES = 50_000    # deterministic work limit; hitting it counts as infeasible (conservative)


def _merge(intervals) -> np.ndarray:
    """(m, 2): sorted union of closed intervals."""
    iv = np.array(sorted((min(a, b), max(a, b)) for a, b in intervals), dtype=np.float64).reshape(-1, 2)
    out = []
    for lo, hi in iv:
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def _earliest(starts, t, regions):
    """First start time ≥ t inside the union ``starts`` (m, 2) and outside the open regions."""
    for lo, hi in starts:
        if hi < t:
            continue
        x = _outside(max(lo, t), regions, forward=True)
        if x <= hi:
            return x
        t = x
    return None


def _edf(wins, w, regions=()):
    """Earliest-deadline-first sweep: at the earliest possible start, start the available job whose
    window (hull) ends first.  O(n²) window look-ups.  Returns centres (n,) or None."""
    n = len(w)
    starts = [win - wi / 2 for win, wi in zip(wins, w)]
    deadline = np.array([win[-1, 1] for win in wins]) + w / 2
    est = [None] * n
    todo, cent, t = list(range(n)), np.empty(n), -np.inf
    while todo:
        for i in todo:
            if est[i] is None or est[i] < t:   # it only changes once the sweep has passed it
                est[i] = _earliest(starts[i], t, regions)
                if est[i] is None:
                    return None
        t0 = min(est[i] for i in todo)
        j = min((deadline[i], i) for i in todo if est[i] <= t0)[1]
        cent[j], t = t0 + w[j] / 2, t0 + w[j]
        todo.remove(j)
    return cent


def _density_ok(lo, hi, w):
    """Jobs whose start windows lie in [r, d] need Σw ≤ d − r (hulls; a necessary condition)."""
    r, d = lo - w / 2, hi + w / 2
    inside = (r[None, :] >= r[:, None]).astype(float) * w[None, :]          # [a, k]: r_k >= r_a
    need = inside @ (d[:, None] <= d[None, :]).astype(float)                # [a, b]: d_k <= d_b
    room = d[None, :] - r[:, None]
    return bool(np.all((need == 0) | (need <= room + 1e-12 * (1.0 + np.abs(room)))))


def _milp(wins, w):
    """Exact feasibility by MILP: centre x_i, a binary per window piece, a big-M order binary per pair."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    n = len(w)
    lo = np.array([win[0, 0] for win in wins])
    hi = np.array([win[-1, 1] for win in wins])
    rows, cols, vals, blo, bhi = [], [], [], [], []
    nvar = n

    def row(entries, lb, ub):
        for c, v in entries:
            rows.append(len(blo))
            cols.append(c)
            vals.append(v)
        blo.append(lb)
        bhi.append(ub)

    for i, win in enumerate(wins):
        if len(win) > 1:
            z = range(nvar, nvar + len(win))
            nvar += len(win)
            row([(i, 1.0)] + [(q, -a) for q, a in zip(z, win[:, 0])], 0.0, np.inf)
            row([(i, 1.0)] + [(q, -b) for q, b in zip(z, win[:, 1])], -np.inf, 0.0)
            row([(q, 1.0) for q in z], 1.0, 1.0)
    big = float(hi.max() - lo.min() + w.max()) + 1.0
    for i in range(n):
        for j in range(i + 1, n):
            g = (w[i] + w[j]) / 2 + _MILP_MARGIN
            ij, ji = lo[i] + g <= hi[j], lo[j] + g <= hi[i]   # which orders the hulls allow
            if not (ij or ji):
                return None
            if ij and ji:
                y, nvar = nvar, nvar + 1
                row([(j, 1.0), (i, -1.0), (y, -big)], g - big, np.inf)   # y = 1: i before j
                row([(i, 1.0), (j, -1.0), (y, big)], g, np.inf)          # y = 0: j before i
            else:
                a, b = (i, j) if ij else (j, i)
                row([(b, 1.0), (a, -1.0)], g, np.inf)
    integ = np.r_[np.zeros(n), np.ones(nvar - n)]
    lb = np.r_[lo, np.zeros(nvar - n)]
    ub = np.r_[hi, np.ones(nvar - n)]
    cons = []
    if blo:
        cons = [LinearConstraint(coo_matrix((vals, (rows, cols)), shape=(len(blo), nvar)), blo, bhi)]
    res = milp(np.zeros(nvar), constraints=cons, integrality=integ, bounds=Bounds(lb, ub),
               options={"node_limit": _MILP_NODES})
    if res.status != 0 or res.x is None:
        return None
    order = np.lexsort((np.arange(n), res.x[:n]))
    return _place_in_order(wins, w, order, 0.0)


def _schedule(wins, w, exact_limit=_EXACT_LIMIT):
    """Centres (n,) with pairwise disjoint intervals and each centre in its window, or None."""
    n = len(w)
    if n == 0:
        return np.zeros(0)
    if any(len(win) == 0 for win in wins):
        return None
    lo = np.array([win[0, 0] for win in wins])
    hi = np.array([win[-1, 1] for win in wins])
    if not _density_ok(lo, hi, w):
        return None
    cent = _edf(wins, w)
    if cent is not None:
        return cent
    if np.ptp(w) <= 1e-12 * w.max():
        p = float(w.max())
        regions = _gjst_regions(lo - p / 2, hi + p / 2, p)   # hulls: valid for unions too
        if regions is None:
            return None
        cent = _edf(wins, np.full(n, p), regions) if regions else None
        if cent is not None or all(len(win) == 1 for win in wins):
            return cent   # GJST: EDF with forbidden regions is exact for one-interval windows
    return _milp(wins, w) if n <= exact_limit else None


def _place_in_order(wins, w, order, s):
    """Leftmost placement in a fixed order with every gap ≥ s (exact for a fixed order)."""
    cent = np.empty(len(w))
    end = -np.inf
    for i in order:
        need = end + s + w[i] / 2
        win = wins[i]
        k = np.searchsorted(win[:, 1], need)   # first piece that ends at or after need
        if k == len(win):
            return None
        cent[i] = max(win[k, 0], need)
        end = cent[i] + w[i] / 2
    return cent


def _slack_bound(lo, hi, w):
    """Closed-form largest s for a fixed order with one-interval windows [lo, hi] (in order)."""
    if len(w) < 2:
        return np.inf
    g = np.r_[0.0, np.cumsum((w[:-1] + w[1:]) / 2)]
    i, j = np.triu_indices(len(w), 1)
    return float(np.min((hi[j] - lo[i] - (g[j] - g[i])) / (j - i)))


def _gaps(cent, w, order):
    c = cent[order]
    return (c[1:] - w[order][1:] / 2) - (c[:-1] + w[order][:-1] / 2)


def _max_slack(wins, w, order):
    """(slack, centres): the largest min-gap placement for a fixed order (may be negative)."""
    order = np.asarray(order)
    lo = np.array([win[0, 0] for win in wins])[order]
    hi = np.array([win[-1, 1] for win in wins])[order]
    if len(w) < 2:
        return np.inf, _place_in_order(wins, w, order, 0.0)
    s_hi = _slack_bound(lo, hi, w[order])
    scale = 1.0 + float(hi.max() - lo.min() + w.sum())
    s_lo = -scale - 1.0                        # so negative that every centre sits at its window start
    cent = None
    if all(len(win) == 1 for win in wins):     # exact closed form; nudge down for rounding only
        for eps in (0.0, 1e-13, 1e-12, 1e-11, 1e-10):
            cent = _place_in_order(wins, w, order, s_hi - eps * scale)
            if cent is not None:
                break
    if cent is None:
        if _place_in_order(wins, w, order, s_hi) is not None:
            s_lo = s_hi
        for _ in range(200):
            if s_hi - s_lo <= 1e-12 * scale:
                break
            mid = 0.5 * (s_lo + s_hi)
            ok = _place_in_order(wins, w, order, mid) is not None
            s_lo, s_hi = (mid, s_hi) if ok else (s_lo, mid)
        cent = _place_in_order(wins, w, order, s_lo)
    return float(np.min(_gaps(cent, w, order))), cent


def _span_slack_bound(wins, w):
    """Largest common gap any order could reach: n intervals of width w_i + s fit in the window span
    plus half the two widest intervals."""
    span = max(v[-1, 1] for v in wins) - min(v[0, 0] for v in wins)
    return (span + np.sort(w)[-2:].sum() / 2 - w.sum()) / (len(w) - 1)


def _inflated_slack(wins, w, cent, exact_limit, floor=-np.inf):
    """(slack, centres), improving on the order of ``cent``.

    Gaps ≥ s everywhere ⇔ intervals of width w + s are disjoint, so s is bisected with the scheduler
    (which may choose other orders) from max(own slack, ``floor``) to the span bound, then the exact
    fixed-order optimum of the best order met is taken.  If the scheduler fails at ``floor`` the own
    fixed-order slack is returned at once (the caller's gate).  At most ~40 schedules."""
    n = len(w)
    order = np.lexsort((np.arange(n), cent))
    s0, c0 = _max_slack(wins, w, order)
    if n < 2:
        return s0, c0
    s_lo, s_hi, best = s0, _span_slack_bound(wins, w), order
    if floor > s0:
        got = _schedule(wins, w + floor, exact_limit) if floor < s_hi else None
        if got is None:
            return s0, c0
        s_lo, best = floor, np.lexsort((np.arange(n), got))
    for _ in range(40):
        if s_hi - s_lo <= 1e-6 * (1.0 + abs(s_hi)):
            break
        mid = 0.5 * (s_lo + s_hi)
        got = _schedule(wins, w + mid, exact_limit)
        if got is None:
            s_hi = mid
        else:
            s_lo, best = mid, np.lexsort((np.arange(n), got))
    s1, c1 = _max_slack(wins, w, best)
    return (s1, c1) if s1 > s0 else (s0, c0)


def schedule_on_axis(windows, widths, *, exact_limit=_EXACT_LIMIT) -> tuple:
    """Place intervals of given lengths with centres in their windows, pairwise disjoint.

    Parameters
    ----------
    windows : sequence of sequences of (lo, hi), mm
        Allowed centres per element, a union of closed intervals (a point for a rod).
    widths : (n,) float, mm
        Interval lengths, > 0.
    exact_limit : int
        Largest n for which a greedy failure is settled by the MILP (see module notes).

    Returns
    -------
    centres : (n,) float mm, or None
        None when infeasible (certain for n ≤ exact_limit or equal widths with one-interval windows).
    slack : float, mm
        Largest smallest gap for the order found (inf for n < 2, -inf when infeasible).
    """
    w = np.asarray(widths, dtype=np.float64).reshape(-1)
    wins = [_merge(win) for win in windows]
    if len(wins) != len(w) or np.any(w <= 0):
        raise ValueError("need one window per width and widths > 0")
    cent = _schedule(wins, w, exact_limit)
    if cent is None:
        return None, -np.inf
    slack, cent = _inflated_slack(wins, w, cent, exact_limit)
    return cent, slack
