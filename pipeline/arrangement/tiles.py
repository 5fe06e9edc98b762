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
    from shapely.geometry import Polygon

    root, tip, depth = TAB
    n = int(math.ceil(X / usable))
    cuts = []
    for k in range(1, n):
        nominal = k * X / n
        found = None
        prev = cuts[-1][0] if cuts else 0.0
        for shift in sorted(np.arange(-X / (2 * n) + 2, X / (2 * n) - 2, 0.5), key=abs):
            xc = nominal + shift
            if xc - prev > usable or (k == n - 1 and X - xc > usable) or xc - prev < depth + 10:
                continue
            if cut_fault([(xc, 0.0), (xc, Y)], voids, cores, wall) > 0 or \
                    cut_fault([(xc + depth, 0.0), (xc + depth, Y)], voids, cores, wall) > 0:
                continue
            ok = []
            for yc in np.arange(tip / 2 + 2 * wall, Y - tip / 2 - 2 * wall, 0.5):
                tab = Polygon([(xc - 0.01, yc - root / 2), (xc + depth, yc - tip / 2), (xc + depth, yc + tip / 2),
                               (xc - 0.01, yc + root / 2)])
                if not tab.buffer(wall).intersects(blocked):
                    ok.append(float(yc))
            if ok:
                found = (float(xc), ok)
                break
        if found is None:
            raise ValueError(f"no place to cut the {X:.0f} mm block into tiles near x = {nominal:.0f} mm")
        cuts.append(found)
    return cuts


def _y_joints(xs, X, Y, usable, wall, blocked, voids, cores):
    """Each strip between the x cuts ``xs`` cut across y into tiles at most ``usable`` mm
    deep: [(strip x0, strip x1, y, (tab x, ...))], strip by strip, each cut shifted clear
    of the block's voids like an x cut, its tabs clear of the strip's edges and of the
    dovetails an x joint pushes into the strip."""
    from shapely.geometry import Polygon

    root, tip, depth = TAB
    edges = [0.0] + list(xs) + [X]
    n = int(math.ceil(Y / usable))
    out = []
    for x0, x1 in zip(edges[:-1], edges[1:]):
        lo = x0 + (depth if x0 > 0 else 0.0) + tip / 2 + 2 * wall  # past the dovetails from the left
        hi = x1 - tip / 2 - 2 * wall
        prev = 0.0
        for k in range(1, n):
            nominal = k * Y / n
            found = None
            for shift in sorted(np.arange(-Y / (2 * n) + 2, Y / (2 * n) - 2, 0.5), key=abs):
                yc = nominal + shift
                if yc - prev > usable or (k == n - 1 and Y - yc > usable) or yc - prev < depth + 10:
                    continue
                if cut_fault([(x0, yc), (x1, yc)], voids, cores, wall) > 0 or \
                        cut_fault([(x0, yc + depth), (x1, yc + depth)], voids, cores, wall) > 0:
                    continue
                ok = []
                for xc in np.arange(lo, hi, 0.5):
                    tab = Polygon([(xc - root / 2, yc - 0.01), (xc - tip / 2, yc + depth), (xc + tip / 2, yc + depth),
                                   (xc + root / 2, yc - 0.01)])
                    if not tab.buffer(wall).intersects(blocked):
                        ok.append(float(xc))
                if ok:
                    found = (float(x0), float(x1), float(yc), _pick(ok, tip + 2 * wall))
                    break
            if found is None:
                raise ValueError(f"no place to cut the strip x = {x0:.0f}..{x1:.0f} mm into tiles near "
                                 f"y = {nominal:.0f} mm")
            out.append(found)
            prev = found[2]
    return out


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
    from shapely.geometry import Polygon, box

    from pipeline.geom import solid as so

    root, tip, depth = TAB
    edges = [-5.0] + [x for x, _ in cuts] + [X + 5.0]
    tabs = [[Polygon([(x - 0.01, y - root / 2), (x + depth, y - tip / 2), (x + depth, y + tip / 2),
                      (x - 0.01, y + root / 2)]) for y in ys] for x, ys in cuts]
    out = []
    for k in range(len(edges) - 1):
        rows = [(y, [Polygon([(t - root / 2, y - 0.01), (t - tip / 2, y + depth), (t + tip / 2, y + depth),
                              (t + root / 2, y - 0.01)]) for t in ts])
                for x0, _, y, ts in ycuts if edges[k] < x0 + 1e-9 and x0 < edges[k + 1] - 1e-9]
        ys = [-5.0] + [y for y, _ in rows] + [Y + 5.0]
        for j in range(len(ys) - 1):
            region = box(edges[k], ys[j], edges[k + 1], ys[j + 1])
            # a dovetail across an x joint belongs to the tile beside it in y (rows keep
            # every x joint's dovetails clear of their cuts)
            beside = [(not rows) or ys[j] < t.centroid.y < ys[j + 1] for t in (tabs[k] if k < len(cuts) else ())]
            before = [(not rows) or ys[j] < t.centroid.y < ys[j + 1] for t in (tabs[k - 1] if k > 0 else ())]
            if k < len(cuts):
                for t, here in zip(tabs[k], beside):
                    if here:
                        region = region.union(t)
            if k > 0:
                for t, here in zip(tabs[k - 1], before):
                    if here:
                        region = region.difference(t)
            if j < len(rows):
                for t in rows[j][1]:
                    region = region.union(t)
            if j > 0:
                for t in rows[j - 1][1]:
                    region = region.difference(t)
            out.append(drop_slivers(solid ^ so.prism([region], -60.0, H + 60.0)))
    return out

