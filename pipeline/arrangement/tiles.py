"""Tiles: a piece longer than the bed prints in strips cut across x and, when the block is
also wider than the bed, each strip cut across y; the tiles are joined by glued dovetails
(``pipeline.fits.TAB``) placed clear of every channel, hole, bolt, key and step."""

from __future__ import annotations

import math

import numpy as np

from pipeline.arrangement.air import AIR_BORE_SEGMENTS
from pipeline.arrangement.grooves import bend_cores, groove_regions
from pipeline.arrangement.solids import drop_slivers
from pipeline.fits import TAB
from pipeline.geom.fins import cut_fault


def tile_cuts(m, dim, X, Y, printer, route, rods, rod_hole):
    """Where pieces too large for the bed are cut into tiles, and the dovetails across
    each cut: (x joints [(x, (tab y, ...)), ...], y joints [(x0, x1, y, (tab x, ...)),
    ...], whether x runs along the bed's long side).

    Cuts are planes x = const (across the cut axis, so a tile of any piece moves with its
    piece), spread evenly and shifted clear of every vertical hole and rod; each joint
    gets up to two dovetail tabs where a tab and a wall around it meet no channel, hole,
    bolt, key or (six-piece) the staircase. A block wider than the bed's long side is
    cut across y as well, strip by strip (:func:`_y_joints`), so that every tile fits
    the bed. Raises ValueError when no joint can be placed.
    """
    short, long_ = sorted(float(b) for b in printer.bed_mm[:2])
    if max(X, Y) <= long_ and min(X, Y) <= short:
        return [], [], X >= Y
    two_way = Y > long_
    along = long_ if Y <= short or two_way else short
    long_side_x = Y <= short or two_way
    usable = along - TAB[2] - 2.0
    obstacles = _obstacles(m, dim, route, rods, rod_hole)
    cuts = _x_joints(X, Y, usable, dim.wall, *obstacles)
    if not two_way:
        return [(x, _pick(ok, TAB[1] + 2 * dim.wall)) for x, ok in cuts], [], long_side_x
    ycuts = _y_joints([x for x, _ in cuts], X, Y, short - TAB[2] - 2.0, dim.wall, *obstacles)
    return _x_tabs_between(cuts, ycuts, dim.wall), ycuts, long_side_x


def _pick(ok, apart):
    """Of a joint's tab positions ``ok`` (ascending, mm): both ends when farther apart than
    ``apart``, else the middle one."""
    return (ok[0], ok[-1]) if ok[-1] - ok[0] > apart else (ok[len(ok) // 2],)


def _x_joints(X, Y, usable, wall, blocked, voids, cores):
    """The cuts x = const into strips at most ``usable`` mm wide: [(x, [every tab y])]."""
    root, tip, depth = TAB
    n = int(math.ceil(X / usable))
    tab_ys = np.arange(tip / 2 + 2 * wall, Y - tip / 2 - 2 * wall, 0.5)
    cuts = []
    for k in range(1, n):
        prev = cuts[-1][0] if cuts else 0.0
        found = _joint_near(X, k, n, prev, usable, lambda c: [(c, 0.0), (c, Y)], tab_ys, True,
                            wall, blocked, voids, cores)
        if found is None:
            raise ValueError(f"no place to cut the {X:.0f} mm block into tiles near x = {k * X / n:.0f} mm")
        cuts.append(found)
    return cuts


def _y_joints(xs, X, Y, usable, wall, blocked, voids, cores):
    """Each strip between the x cuts ``xs`` cut across y into tiles at most ``usable`` mm
    deep: [(strip x0, strip x1, y, (tab x, ...))], strip by strip, each cut shifted clear
    of the block's voids like an x cut, its tabs clear of the strip's edges and of the
    dovetails an x joint pushes into the strip."""
    root, tip, depth = TAB
    edges = [0.0] + list(xs) + [X]
    n = int(math.ceil(Y / usable))
    out = []
    for x0, x1 in zip(edges[:-1], edges[1:]):
        lo = x0 + (depth if x0 > 0 else 0.0) + tip / 2 + 2 * wall  # past the dovetails from the left
        hi = x1 - tip / 2 - 2 * wall
        prev = 0.0
        for k in range(1, n):
            found = _joint_near(Y, k, n, prev, usable, lambda c: [(x0, c), (x1, c)], np.arange(lo, hi, 0.5), False,
                                wall, blocked, voids, cores)
            if found is None:
                raise ValueError(f"no place to cut the strip x = {x0:.0f}..{x1:.0f} mm into tiles near "
                                 f"y = {k * Y / n:.0f} mm")
            out.append((float(x0), float(x1), found[0], _pick(found[1], tip + 2 * wall)))
            prev = found[0]
    return out


def _joint_near(total, k, n, prev, usable, segment, along, x_joint, wall, blocked, voids, cores):
    """The k-th of n joints across a length ``total`` (mm), as near k·total/n as it can be:
    tiles at most ``usable`` mm long after the joint at ``prev``, the cut plane and the
    dovetails' tips (``segment(c)``: the cut at c in plan) leaving no fin and crossing no
    steep bend. Returns (c, [every dovetail position of ``along`` clear of ``blocked`` by
    a wall]) for the nearest c with one, or None."""
    depth = TAB[2]
    nominal = k * total / n
    for shift in sorted(np.arange(-total / (2 * n) + 2, total / (2 * n) - 2, 0.5), key=abs):
        c = nominal + shift
        if c - prev > usable or (k == n - 1 and total - c > usable) or c - prev < depth + 10:
            continue
        if cut_fault(segment(c), voids, cores, wall) > 0 or cut_fault(segment(c + depth), voids, cores, wall) > 0:
            continue
        ok = [float(t) for t in along if not _tab(c, t, x_joint).buffer(wall).intersects(blocked)]
        if ok:
            return float(c), ok
    return None


def _tab(c, t, x_joint):
    """The dovetail across the joint at c (mm; the plane x = c when ``x_joint``, else
    y = c) centred at t along it: from just behind the plane (its root) to ``depth``
    past it (its wider tip)."""
    from shapely.geometry import Polygon

    root, tip, depth = TAB
    pts = [(t - root / 2, c - 0.01), (t - tip / 2, c + depth), (t + tip / 2, c + depth), (t + root / 2, c - 0.01)]
    return Polygon([(b, a) for a, b in pts] if x_joint else pts)


def _x_tabs_between(cuts, ycuts, wall):
    """Each x joint's tabs (of its candidates ``ok``) kept clear of the y joints (and
    their dovetails) in the strips on either side, then picked per tile of the strip on
    the joint's low side: [(x, (tab y, ...))]. Raises ValueError for a joint left with none."""
    root, tip, depth = TAB
    out = []
    for x, ok in cuts:
        beside = [y for x0, x1, y, _ in ycuts if abs(x0 - x) < 1e-9 or abs(x1 - x) < 1e-9]
        clear = [t for t in ok if all(t + tip / 2 + 2 * wall < y or t - tip / 2 - 2 * wall > y + depth for y in beside)]
        low = sorted(y for x0, x1, y, _ in ycuts if abs(x1 - x) < 1e-9)
        bounds = [-math.inf] + low + [math.inf]
        tabs = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            inside = [t for t in clear if a < t < b]
            if inside:
                tabs += _pick(inside, tip + 2 * wall)
        if not tabs:
            raise ValueError(f"no place for a dovetail across the tile joint x = {x:.0f} mm clear of the y joints")
        out.append((x, tuple(tabs)))
    return out


def _obstacles(m, dim, route, rods, rod_hole):
    """What the tile cuts keep clear of (shapely, mm, block frame): ``blocked``, where no
    dovetail tab (and a wall round it) may go; ``voids``, the regions a cut plane must not
    run along (:func:`pipeline.geom.fins.cut_fault`); ``cores``, the steep bends."""
    from shapely.geometry import LineString, Point, Polygon
    from shapely.ops import unary_union

    from pipeline.geom import solid as so

    c, wall = dim.c, dim.wall
    keep_out = [LineString(r.points).buffer(c / 2 + wall) for r in route.runs]
    keep_out += [Point(s.q).buffer(c / 2 + wall) for s in route.sections]
    keep_out += [Point(p).buffer(rod_hole + wall) for _, p in rods]
    keep_out += [Point(x, y).buffer(d / 2 + wall) for x, y, d in m["bolts"]]
    keep_out += [Point(k["centre"]).buffer(max(k["size_mm"][:2]) / 2 + 2 * wall) for k in m["keys"]]
    keep_out += [Point(i["point"][:2]).buffer(2 + wall) for i in m["inlets"] if i["kind"] == "air"]
    for cut in (m["cut"], m["cut_outer"]):  # a tab stays within one half
        keep_out.append(LineString([p for x0, x1, y in cut for p in ((x0, y), (x1, y))]).buffer(wall))
    # what a tile cut must not run along (closer than a wall, nearly parallel): the
    # voids of each slab in plan, one region per slab (a groove of one layer is
    # material in the others)
    grooves = groove_regions(route, dim, rods, rod_hole)
    cores = bend_cores(route, dim)
    common = [Point(x, y).buffer(d / 2) for x, y, d in m["bolts"]]
    # a tile cut along a step would leave a fin too (the steps are their own region: near
    # a step the nearest edge would otherwise always be the step's)
    stairs = unary_union([LineString([p for x0, x1, y in cut for p in ((x0, y), (x1, y))]).buffer(0.01)
                          for cut in (m["cut"], m["cut_outer"])])
    slots = [Polygon([(k["centre"][0] - w / 2, k["centre"][1] - ln / 2), (k["centre"][0] + w / 2, k["centre"][1] - ln / 2),
                      (k["centre"][0] + w / 2, k["centre"][1] + ln / 2), (k["centre"][0] - w / 2, k["centre"][1] + ln / 2)])
             for k in m["keys"] for w, ln in [(k["size_mm"][0] + 2 * dim.clr, k["size_mm"][1] + 2 * dim.clr)]]
    # an air bore rises through the solid ceiling (floor) over its groove, where in plan it
    # hides inside the groove: so the bores are a region of their own too (16-gons)
    air = {layer: [Point(i["point"][:2]).buffer(so.circle_reach(i["diameter_mm"] / 2, AIR_BORE_SEGMENTS))
                   for i in m["inlets"] if i["kind"] == "air" and i.get("layer") == layer]
           for layer in ("top", "bottom")}
    voids = [unary_union([grooves["top"]] + common + slots + air["top"]),
             unary_union([Point(s.q).buffer(c / 2) for s in route.sections] + [Point(p).buffer(rod_hole) for _, p in rods]
                         + common + slots),
             unary_union([grooves["bottom"]] + common + slots + air["bottom"]), stairs,
             unary_union(air["top"] + air["bottom"] + common)]
    blocked = unary_union(keep_out)
    return blocked, voids, cores


def tile_solids(solid, cuts, X, Y, H, ycuts=()):
    """The tiles of one piece: plan strips between the x cuts (each strip cut across y
    at its ``ycuts``), each tile with the dovetails that stick out of it into the next
    tile along x and along y; strip by strip, along y within a strip."""
    from shapely.geometry import box

    from pipeline.geom import solid as so

    edges = [-5.0] + [x for x, _ in cuts] + [X + 5.0]
    tabs = [[_tab(x, y, True) for y in ys] for x, ys in cuts]
    out = []
    for k in range(len(edges) - 1):
        strip = [(y, ts) for x0, _, y, ts in ycuts if edges[k] < x0 + 1e-9 and x0 < edges[k + 1] - 1e-9]
        rows = [[_tab(y, t, False) for t in ts] for y, ts in strip]
        ys = [-5.0] + [y for y, _ in strip] + [Y + 5.0]
        for j in range(len(ys) - 1):
            # a dovetail across an x joint belongs to the tile beside it in y (rows keep
            # every x joint's dovetails clear of their cuts)
            def beside(tab):
                return not rows or ys[j] < tab.centroid.y < ys[j + 1]

            region = box(edges[k], ys[j], edges[k + 1], ys[j + 1])
            for t in (tabs[k] if k < len(cuts) else ()):
                if beside(t):
                    region = region.union(t)
            for t in (tabs[k - 1] if k > 0 else ()):
                if beside(t):
                    region = region.difference(t)
            for t in (rows[j] if j < len(rows) else ()):
                region = region.union(t)
            for t in (rows[j - 1] if j > 0 else ()):
                region = region.difference(t)
            out.append(drop_slivers(solid ^ so.prism([region], -60.0, H + 60.0)))
    return out
