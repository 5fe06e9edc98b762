"""Following the taut string through a rod motion, and carrying a loose curve with
moving rods (used by the layout's tightening motion, its constraints and loose layout,
and by the drive's schedule).

**Following.** Each step re-tautens the previous step's curve among the moved rods
(:func:`carry_curve` first, so it follows the string's real homotopy class), with
steps small enough that no rod moves more than a quarter of a disc radius. Every step
must keep the signed Gauss code and cells (the certificate) and must not lengthen the
rope (by more than ``LENGTH_SLACK_MM``): the thesis' failures in §4.3.2 were strings
gone slack.
"""

from __future__ import annotations

import numpy as np

from pipeline.errors import KnotError

LENGTH_SLACK_MM = 1e-6  # rope length may not grow by more than this per step
SAMPLE_MM = 0.5
# Following carries only the samples within this many disc radii of a rod that moves
# (carry_curve's ``reach``): a step moves a rod by at most a quarter radius.
CARRY_REACH = 6.0
INFLUENCE = 3.0  # carrying weighs the rods within this many reaches of a point (_carried_nearby)
NEARBY_RODS = 64  # ... when there are more rods than this (the Ruyi's 25: every rod is cheaper)


def follow_motion(paths, centres_at, start: float, times, ids, disc_radius_mm: float, test, *, what: str, on_step=None):
    """Follow the taut string through a rod motion, step by step (module docstring).

    Parameters
    ----------
    paths : list of TautPath
        The taut string at the first configuration, ``centres_at(start)``.
    centres_at : callable
        Time → rod centres (list of (2,) float, mm, in ``ids`` order).
    start : float
        The time of the first configuration.
    times : sequence of float
        The steps after ``start``, increasing; each must move no rod by
        more than a quarter of a disc radius (the caller's refinement).
    ids : list of int
        Rod ids, in the order of the centres (for messages).
    disc_radius_mm : float
    test : callable
        The cell test (:func:`pipeline.geom.taut.certify.cell_test`): the certificate,
        ``test(paths, strands=None, plain_too=False, memo=None)``: each step is searched
        from the order that certified the step before (``memo``), then from the carried
        loose curve's stacking order, then the plain search (``plain_too``).
    what : str
        What the times are, for messages (``motion parameter``, ``input angle``).
    on_step : callable, optional
        Called as ``on_step(t, paths, centres)`` after each certified step.

    Returns
    -------
    schedule : list of (t, rope length mm), the first entry at the start
    paths : list of TautPath at the last step

    Raises
    ------
    KnotError
        When rods collide, the string cannot be followed, loses a crossing or lengthens.
    """
    from pipeline.geom.taut.certify import OrderMemo
    from pipeline.geom.taut.strings import taut_strings

    schedule = [(float(start), float(sum(p.length for p in paths)))]
    previous = centres_at(start)
    memo = OrderMemo()   # each step first tries the order that certified the step before
    for t in times:
        current = centres_at(t)
        carried = carried_paths(paths, previous, current, disc_radius_mm)
        pts = np.asarray(current)
        gaps = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)) + np.eye(len(pts)) * 1e9
        if gaps.min() < 2 * disc_radius_mm:
            a, b = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
            raise KnotError(f"rods {ids[a]} and {ids[b]} would collide at {what} {t:.3f}",
                            where="fixture", fix="try fixture.tight: reduce, or report this knot")
        try:
            paths = taut_strings(carried, current, disc_radius_mm, warm=paths)  # the last step's: a near start
        except (ValueError, RuntimeError) as exc:
            raise KnotError(f"at {what} {t:.3f} the taut string cannot be followed ({exc})",
                            where="fixture", fix="report this knot") from None
        previous = current
        # From the order that certified the step before (the passes cannot slip past each
        # other on a rod in one small step), then the carried loose curve's own order on every
        # shared rod (the order the passes physically keep), then the plain search (beyond 64
        # orders it reaches only the first 256, which flip the last 8 shared rods: a chain of 30
        # overhands failed its first step that way), so every step the plain search certifies
        # still passes.
        ok = test(paths, carried, plain_too=True, memo=memo) is not None
        length = float(sum(p.length for p in paths))
        if not ok:
            raise KnotError(f"at {what} {t:.3f} the taut string loses the knot's crossings",
                            where="fixture", fix="try fixture.tight: reduce, a larger loose layout, or report it")
        if length > schedule[-1][1] + LENGTH_SLACK_MM:
            raise KnotError(f"at {what} {t:.3f} the rope would lengthen by "
                            f"{length - schedule[-1][1]:.3f} mm (the string would go slack)", where="fixture",
                            fix="try fixture.tight: reduce, or report this knot")
        schedule.append((float(t), length))
        if on_step is not None:
            on_step(t, paths, current)
    return schedule, paths


def carried_paths(paths, before, after, disc_radius_mm: float) -> list:
    """The taut ``paths`` sampled and carried with the rods from ``before`` to ``after``
    (:func:`carry_curve`, within ``CARRY_REACH`` disc radii of a moving rod): one step of
    following, before its re-tautening (``taut_strings(carried, after, r, warm=paths)``)."""
    return [carry_curve(p.sample(SAMPLE_MM), before, after, reach=CARRY_REACH * disc_radius_mm) for p in paths]


def carry_curve(points, before, after, power: int = 4, reach: float | None = None) -> np.ndarray:
    """Move a curve with the rods: every point by the inverse-distance-weighted mean
    (weights 1/d^power) of the rods' displacements, stationary rods moving by zero.

    Near a rod the weight of that rod dominates, so the curve moves with it and never
    crosses its centre while each step moves a rod less than a quarter of its disc
    radius (relative motion < half a radius at a point a radius away): the string's
    homotopy class relative to the rods is carried through the step, as in the fixture,
    where a rod can only push the string, never pass through it. The curve's two ends
    stay where they are: they run through eyelets to their weights.

    ``reach`` (mm): only the points within it of a rod that moves are moved (each by the
    rods near it, :func:`_carried_nearby`); the rest stay. At a seam between a moved point
    and a still one, the moved point went at most the largest rod step, and every moving
    rod is farther than ``reach`` from the still point, so with ``reach`` well above a step
    plus a sample the seam's sliver meets no moving rod; a still rod near the seam keeps
    the points near it almost where they were anyway, by its own weight.
    :func:`follow_motion` gives it (its carried curve only fixes the homotopy class and
    the stacking order searched first, not a float it returns): a step of a long chain's
    motion moves one unit's rods, and carrying every sample by every rod was
    O(samples × rods), 25 s of a chain of 30 overhands' layout (142 s).
    """
    pts = np.asarray(points, dtype=np.float64)
    b = np.asarray(before, dtype=np.float64).reshape(-1, 2)
    d = np.asarray(after, dtype=np.float64).reshape(-1, 2) - b
    if not len(b) or not np.any(d):
        return pts.copy()
    if power % 2:
        raise ValueError("carry_curve's power must be even")
    if reach is None:
        return _carried(pts, b, d, power)
    from pipeline.geom.neighbours import near_any

    moved = np.flatnonzero(np.any(d != 0, axis=1))
    near = near_any(pts, b[moved], float(reach))
    near[0] = near[-1] = False
    out = pts.copy()
    idx = np.flatnonzero(near)
    if len(idx):
        many = len(b) > NEARBY_RODS   # a tile loop costs more than weighing a few rods
        out[idx] = _carried_nearby(pts[idx], b, d, power, float(reach)) if many else \
            _carried(pts[idx], b, d, power, keep_ends=False)
    return out


def _carried_nearby(pts, b, d, power: int, reach: float) -> np.ndarray:
    """:func:`_carried` of ``pts`` by the rods near them only: the points in square tiles
    of side ``reach``, each tile by the rods within ``INFLUENCE × reach`` of it (every rod
    that near a point, and some farther). A rod beyond weighs at most (1/INFLUENCE)⁴ =
    1/81 of one within ``reach`` (every point carried has a moving rod that near), and
    its displacement is at most a step: the carried point moves by a small share of a
    step otherwise, and still with the rods around it. Weighing every rod cost
    points × rods, 22 % of a chain of 60 overhands' layout and 44 % of its drive."""
    span = reach * INFLUENCE
    lo0 = pts.min(axis=0)
    key = np.floor((pts - lo0) / reach).astype(np.int64)
    tiles, which = np.unique(key, axis=0, return_inverse=True)
    order = np.argsort(which.reshape(-1), kind="stable")
    bounds = np.searchsorted(which.reshape(-1)[order], np.arange(len(tiles) + 1))
    out = np.empty_like(pts)
    for t in range(len(tiles)):
        sel = order[bounds[t]:bounds[t + 1]]
        lo, hi = lo0 + tiles[t] * reach - span, lo0 + (tiles[t] + 1) * reach + span
        rods = np.flatnonzero((b[:, 0] >= lo[0]) & (b[:, 0] <= hi[0]) & (b[:, 1] >= lo[1]) & (b[:, 1] <= hi[1]))
        out[sel] = _carried(pts[sel], b[rods], d[rods], power, keep_ends=False)
    return out


def _carried(pts, b, d, power: int, keep_ends: bool = True) -> np.ndarray:
    """:func:`carry_curve` of every point ``pts`` (n, 2) by rods at ``b`` moving by ``d``."""
    # The element-wise part runs on (n, m) rows, one contiguous row per rod; the weights are
    # then laid out (m, n) for the product. d^power is the squared distance multiplied up:
    # plain IEEE products and sums, with no hypot or pow, whose last bits are the CPU's.
    dx, dy = pts[:, 0] - b[:, 0, None], pts[:, 1] - b[:, 1, None]
    sq = dx * dx
    sq += dy * dy
    np.maximum(sq, 1e-18, out=sq)
    dist = sq.copy()
    for _ in range(power // 2 - 1):
        dist *= sq
    w = np.divide(1.0, dist, out=dist).T.copy()
    out = pts + (w @ d) / w.sum(axis=1, keepdims=True)
    if keep_ends:
        out[0], out[-1] = pts[0], pts[-1]
    return out
