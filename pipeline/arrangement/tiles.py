"""Tiles: a piece longer than the bed prints in strips cut across x, joined by glued
dovetails (``pipeline.fits.TAB``) placed clear of every channel, hole, bolt, key and step."""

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
    each cut: ([(x, (tab y, ...)), ...], whether x runs along the bed's long side).

    Cuts are planes x = const (across the cut axis, so a tile of any piece moves with its
    piece), spread evenly and shifted clear of every vertical hole and rod; each joint
    gets up to two dovetail tabs where a tab and a wall around it meet no channel, hole,
    bolt, key or (six-piece) the staircase. Raises ValueError when the block is wider
    than the bed's long side or no joint can be placed.
    """
    from shapely.geometry import Polygon

    short, long_ = sorted(float(b) for b in printer.bed_mm[:2])
    if max(X, Y) <= long_ and min(X, Y) <= short:
        return [], X >= Y
    if Y > long_:
        raise ValueError(f"the block is {Y:.0f} mm across the cut axis, more than the bed's {long_:.0f} mm")
    along = long_ if Y <= short else short
    long_side_x = Y <= short
    usable = along - TAB[2] - 2.0
    n = int(math.ceil(X / usable))
    wall = dim.wall
    blocked, voids, cores = _obstacles(m, dim, route, rods, rod_hole)
    root, tip, depth = TAB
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
                tabs = (ok[0], ok[-1]) if ok[-1] - ok[0] > tip + 2 * wall else (ok[len(ok) // 2],)
                found = (float(xc), tabs)
                break
        if found is None:
            raise ValueError(f"no place to cut the {X:.0f} mm block into tiles near x = {nominal:.0f} mm")
        cuts.append(found)
    return cuts, long_side_x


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


def tile_solids(solid, cuts, X, Y, H):
    """The tiles of one piece: plan strips between the cuts, each with the dovetails
    that stick out of it into the next strip."""
    from shapely.geometry import Polygon, box

    from pipeline.geom import solid as so

    root, tip, depth = TAB
    edges = [-5.0] + [x for x, _ in cuts] + [X + 5.0]
    tabs = [[Polygon([(x - 0.01, y - root / 2), (x + depth, y - tip / 2), (x + depth, y + tip / 2),
                      (x - 0.01, y + root / 2)]) for y in ys] for x, ys in cuts]
    out = []
    for k in range(len(edges) - 1):
        region = box(edges[k], -5.0, edges[k + 1], Y + 5.0)
        if k < len(cuts):
            for t in tabs[k]:
                region = region.union(t)
        if k > 0:
            for t in tabs[k - 1]:
                region = region.difference(t)
        out.append(drop_slivers(solid ^ so.prism([region], -60.0, H + 60.0)))
    return out
