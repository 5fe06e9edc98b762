"""The staircase cuts y = f(x) between the halves (thesis §4.1.2, §4.2; DESIGN §5).

A cut is a list of steps (x0, x1, y), mm in the block frame: flat through the centre of
every vertical element (hole or rod) it passes, stepping between them. The middle halves'
cut (:func:`staircase`) passes through every vertical hole and rod; the six-piece top and
bottom halves' cut (:func:`steps_clear_of_grooves`) through the rods only, its steps placed
where they leave no fin along a groove and cross no steep bend.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.arrangement.block import STRIP_MM
from pipeline.arrangement.grooves import bend_cores, groove_regions
from pipeline.fits import RIB, ROD_HOLE_SEGMENTS
from pipeline.geom.fins import cut_fault, fin_flags
from pipeline.geom.grid import GRID_MM


def staircase(elems, X):
    """Steps (x0, x1, y) of the cut y = f(x): flat through each element's centre.

    Between neighbours the step goes through a string section's hole — ``inside`` mm
    from its centre, past the string and its clearance, so the hole's void takes the
    step and no thin fin is left — or, between two rods, midway (rod intervals carry a
    wall on either side). ``elems`` are (x, y, half-width, key, inside or None).
    """
    elems = sorted(elems, key=lambda e: (e[0], e[1]))
    for (xa, _, wa, ka, _), (xb, _, wb, kb, _) in zip(elems, elems[1:]):
        if xa + wa > xb - wb + 2 * GRID_MM:  # planned exactly; each centre snapped by ≤ half a cell
            raise ValueError(f"{ka} and {kb} overlap along the cut axis ({xb - xa:.2f} mm apart, "
                             f"{wa + wb:.2f} mm needed)")
    if not elems:
        return [(0.0, X, 0.0)]
    out, start = [], -1.0
    for i, (x, y, w, _, inside) in enumerate(elems):
        if i == len(elems) - 1:
            end = X + 1.0
        else:
            xb, _, wb, _, inside_b = elems[i + 1]
            end = x + inside if inside is not None else xb - inside_b if inside_b is not None else \
                (x + w + xb - wb) / 2
        out.append((float(start), float(end), float(y)))
        start = end
    return out


def steps_clear_of_grooves(cut, elems, route, dim, rods, rod_hole, X, Y):
    """The six-piece top and bottom halves' cut: flat through each rod, and between two
    rods the staircase (one step, or two with a level between) that runs along no groove
    and crosses no steep bend (:func:`stair_between`).

    ``cut`` is :func:`staircase` of the rod elements ``elems``: one flat per rod, which
    needs the cut flat at its height over ρ, its hole and a wall, either side of its centre.
    """
    from pipeline.geom import solid as so

    regions = list(groove_regions(route, dim, rods, rod_hole).values())
    cores = bend_cores(route, dim)
    wall = dim.wall
    elems = sorted(elems, key=lambda e: (e[0], e[1]))
    if not elems:
        return list(cut)
    rho = so.circle_reach(rod_hole, ROD_HOLE_SEGMENTS) + wall
    levels = (RIB[1] / 2 + 3.0, Y - RIB[1] / 2 - 3.0)
    transitions = []  # (x, level after it)
    for i in range(len(elems) - 1):
        (xa, ya, *_), (xb, yb, *_) = elems[i], elems[i + 1]
        transitions += stair_between((xa + rho, ya), (xb - rho, yb), cut[i][1], regions, cores, wall, levels)
    out, x_prev, y_now = [], cut[0][0], elems[0][1]
    for x, y in transitions:
        out.append((float(x_prev), float(x), float(y_now)))
        x_prev, y_now = x, y
    out.append((float(x_prev), float(cut[-1][1]), float(y_now)))
    return _free_ends(out, elems[0], elems[-1], regions, wall, rho, X, Y, cores)


STAIR_GRID_MM = 0.5  # where steps and levels may go, and how finely faults are counted
STAIR_TOOTH_MM = 4.0  # the least flat between two steps


def stair_between(a, b, default, regions, cores, wall, levels) -> list:
    """Steps [(x, level after), ...] from a = (x0, ya) to b = (x1, yb), x0 ≤ steps ≤ x1:
    none (ya = yb), one, or two with a level ym between, whichever has the least fault
    (the length along which the cut leaves a fin or crosses a steep bend: see
    :func:`pipeline.geom.fins.cut_fault`), then the fewest steps, then the nearest ``default``.

    Faults are counted on a raster of ``STAIR_GRID_MM``: every point of the box between
    the elements is tested once for a vertical and once for a horizontal cut through it,
    and a segment's fault is its points' count (prefix sums), so all O(nx² · ny) two-step
    stairs are compared exactly on that raster in one numpy pass per level.
    """
    g = STAIR_GRID_MM
    (x0, ya), (x1, yb) = a, b
    xs = np.arange(x0, x1 + 1e-9, g) if x1 > x0 else np.array([(x0 + x1) / 2])
    ys = np.unique(np.concatenate([np.arange(levels[0], levels[1] + 1e-9, g), [ya, yb]]))
    bad_v, bad_h, corner = _fault_raster(xs, ys, regions, cores, wall)
    ia, ib = int(np.searchsorted(ys, ya)), int(np.searchsorted(ys, yb))
    # prefix sums: along x per row (horizontal cuts), along y per column (vertical cuts)
    ph = np.concatenate([np.zeros((len(ys), 1)), np.cumsum(bad_h, axis=1)], axis=1) * g
    pv = np.concatenate([np.zeros((1, len(xs))), np.cumsum(bad_v, axis=0)], axis=0) * g

    def h(row, c0, c1):  # row's fault from column c0 to c1 (inclusive)
        return ph[row, c1 + 1] - ph[row, c0]

    def v(col, r0, r1):
        lo_, hi_ = min(r0, r1), max(r0, r1)
        return pv[hi_ + 1, col] - pv[lo_, col]

    n = len(xs)
    best = None

    def offer(key, steps):
        nonlocal best
        if best is None or key < best[0]:
            best = (key, steps)

    full = n - 1
    if ia == ib:
        offer((round(h(ia, 0, full), 6), 0, 0.0, 0.0), [])
    for k in range(n):  # one step at xs[k], turning at (xs[k], ya) and (xs[k], yb)
        fault = h(ia, 0, k) + v(k, ia, ib) + h(ib, k, full) + (corner[ia, k] + corner[ib, k]) * g \
            if ia != ib else None
        if fault is not None:
            offer((round(fault, 6), 1, abs(float(xs[k]) - default), float(xs[k])), [(float(xs[k]), yb)])
    if best is not None and best[0][0] == 0.0:
        return best[1]
    # two steps: x1 < x2 a tooth apart, a level ym between
    tooth = int(math.ceil(STAIR_TOOTH_MM / g))
    if n > tooth:
        ha = np.array([h(ia, 0, k) for k in range(n)])
        hb = np.array([h(ib, k, full) for k in range(n)])
        first = np.arange(n - tooth)  # k1; its partner k2 runs from k1 + tooth to n - 1
        for m in range(len(ys)):
            if m in (ia, ib):
                continue
            c1, c2, cost = _best_two_steps(ha, hb, ph, pv, corner, ia, ib, m, g, tooth, first)
            offer((cost, 2, abs(float(xs[c1]) - default) + abs(float(xs[c2]) - default), float(xs[c1])),
                  [(float(xs[c1]), float(ys[m])), (float(xs[c2]), yb)])
    return best[1] if best is not None else [(float(xs[n // 2]), yb)]


def _best_two_steps(ha, hb, ph, pv, corner, ia, ib, m, g, tooth, first):
    """(k1, k2, fault) of the least-fault two-step stair through level ``m``: up at
    column k1, along row m, down at k2 ≥ k1 + ``tooth``; the first such pair in row-major
    order where several tie.

    The fault is F(k1) + Q(k2) + g·(a(k1) or b(k2)), the last term one grid step where
    any of the four turns sits beside a groove (a: the turns at k1, b: those at k2). Every
    term counts raster points times the grid step, an exact binary fraction, so the sums
    give the same float in any order, and the least over k2 ≥ k1 + tooth is a suffix
    minimum: of Q + g where a(k1), of Q + g·b where not. O(n) per level where the table
    of pairs was O(n²)."""
    n = len(ha)
    up = np.abs(pv[max(ia, m) + 1] - pv[min(ia, m)])  # the vertical fault of every column
    down = np.abs(pv[max(ib, m) + 1] - pv[min(ib, m)])
    f = ha + up - ph[m, :n]
    q = ph[m, 1:n + 1] + down + hb
    a = corner[ia] | corner[m]
    b = corner[m] | corner[ib]
    low_a, at_a = _suffix_min(q + g)
    low_b, at_b = _suffix_min(q + b * g)
    k2 = first + tooth
    total = f[first] + np.where(a[first], low_a[k2], low_b[k2])
    c1 = int(np.argmin(total))
    c2 = at_a[c1 + tooth] if a[c1] else at_b[c1 + tooth]
    return c1, int(c2), float(total[c1])


def _suffix_min(q):
    """(low, at): low[k] = min(q[k:]) and at[k] the first index ≥ k where q is that low."""
    n = len(q)
    low = np.minimum.accumulate(q[::-1])[::-1]
    # the first index at or after k that holds its own suffix minimum holds low[k]
    held = np.where(q == low, np.arange(n), n)
    return low, np.minimum.accumulate(held[::-1])[::-1]


def _fault_raster(xs, ys, regions, cores, wall):
    """(bad_v, bad_h, corner): (len(ys), len(xs)) bools, whether a vertical / horizontal cut
    through each point there leaves a fin (:func:`pipeline.geom.fins.fin_flags`) or crosses a steep bend's
    core, and whether a step turning there would (within a wall of a groove, outside it)."""
    import shapely

    gx, gy = np.meshgrid(xs, ys)
    pts = shapely.points(gx.ravel(), gy.ravel())
    corner = np.zeros(len(pts), dtype=bool)
    bad_v, bad_h = fin_flags(pts, regions, wall, [(0.0, 1.0), (1.0, 0.0)], close=corner)
    if cores is not None and not cores.is_empty:
        inside = shapely.contains(cores, pts)
        bad_v |= inside
        bad_h |= inside
    shape = (len(ys), len(xs))
    return bad_v.reshape(shape), bad_h.reshape(shape), corner.reshape(shape)


def _free_ends(cut, first, last, regions, wall, rho, X, Y, cores):
    """Past the first and the last element the cut is free: where its flat end would run
    along a groove, step it to the level (within the block, rib room kept) that does not."""
    lo_y, hi_y = RIB[1] / 2 + 3.0, Y - RIB[1] / 2 - 3.0
    out = list(cut)
    # the first flat: from x = −1 to the first element's strip
    x_e, y_e = first[0], first[1]
    base = cut_fault([(0.0, y_e), (x_e - rho, y_e)], regions, cores, wall)
    if base > 0 and x_e - rho > STRIP_MM + 4:
        step = _end_step(base, lo_y, hi_y, np.arange(STRIP_MM + 3.0, x_e - rho, 1.0), regions, cores, wall,
                         lambda xs, ys: ([(0.0, ys), (xs, ys)], [(xs, ys), (xs, y_e)], [(xs, y_e), (x_e - rho, y_e)]))
        if step is not None:
            xs, ys = step
            x0, x1, y = out[0]
            out = [(x0, xs, ys), (xs, x1, y)] + out[1:]
    x_e, y_e = last[0], last[1]
    base = cut_fault([(x_e + rho, y_e), (X, y_e)], regions, cores, wall)
    if base > 0 and X - (x_e + rho) > STRIP_MM + 4:
        step = _end_step(base, lo_y, hi_y, np.arange(X - STRIP_MM - 3.0, x_e + rho, -1.0), regions, cores, wall,
                         lambda xs, ys: ([(xs, ys), (X, ys)], [(xs, y_e), (xs, ys)], [(x_e + rho, y_e), (xs, y_e)]))
        if step is not None:
            xs, ys = step
            x0, x1, y = out[-1]
            out = out[:-1] + [(x0, xs, y), (xs, x1, ys)]
    return out


def _end_step(base, lo_y, hi_y, xs_range, regions, cores, wall, segments):
    """The (x, level) of a step at a free end of the cut with less fin than ``base``
    (the first with none), or None; ``segments(x, level)`` gives the cut's three pieces."""
    best = (base, None)
    for ys in np.arange(lo_y, hi_y, 2.0):
        for xs in xs_range:
            fin = sum(cut_fault(seg, regions, cores, wall) for seg in segments(xs, ys))
            if fin < best[0] - 1e-9:
                best = (fin, (float(xs), float(ys)))
            if best[0] == 0:
                return best[1]
    return best[1]


def cut_polygon(cut, Y):
    """The front region y < f(x) (shapely Polygon), overshooting the block by 1 mm."""
    from shapely.geometry import Polygon

    pts = [(cut[0][0], -1.0), (cut[-1][1], -1.0)]
    for x0, x1, y in reversed(cut):
        pts += [(x1, y), (x0, y)]
    return Polygon(pts)


def cut_segments(cut):
    """The cut y = f(x) as segments: its flats and the steps between them."""
    segs = [((x0, y), (x1, y)) for x0, x1, y in cut]
    segs += [((a[1], a[2]), (a[1], b[2])) for a, b in zip(cut, cut[1:]) if abs(a[2] - b[2]) > 1e-9]
    return segs


def f_at(cut, x):
    for x0, x1, y in cut:
        if x0 <= x <= x1:
            return y
    return cut[-1][2] if x > cut[-1][1] else cut[0][2]
