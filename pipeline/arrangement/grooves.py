"""The grooves of the top and bottom pieces and the steep halves of the bends, in plan
(shapely regions, mm, block frame): what cuts through a piece must not run along."""

from __future__ import annotations

import numpy as np


def groove_regions(route, dim, rods, rod_hole):
    """Plan regions of the top and bottom pieces' voids: runs, bends, rod holes."""
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    from pipeline.geom.polyline import cumulative_length, sub_polyline

    c, R = dim.c, dim.R
    out = {}
    for layer in ("top", "bottom"):
        shapes = [LineString(r.points).buffer(c / 2) for r in route.runs if r.layer == layer]
        for sec in route.sections:
            plan = np.asarray(route.plan[sec.strand])
            cum = cumulative_length(plan)
            s0 = arc_on(plan, sec.q)
            a, b = (s0 - R - 1, s0 + c / 2) if sec.from_layer == layer else (s0 - c / 2, s0 + R + 1)
            shapes.append(LineString(sub_polyline(plan, cum, max(0.0, a), min(float(cum[-1]), b))).buffer(c / 2))
        shapes += [Point(p).buffer(rod_hole) for _, p in rods]
        out[layer] = unary_union(shapes)
    return out


def bend_cores(route, dim):
    """Plan region (shapely) over the steep half of every bend between a layer and its
    vertical hole, widened by half a channel and a wall. A cut plane crossing a bend where
    it rises steeper than 60° meets the channel at a glancing angle and leaves a feather
    edge, however square the crossing looks in plan; so cuts do not cross these."""
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    from pipeline.geom.polyline import cumulative_length, sub_polyline

    c, R, wall = dim.c, dim.R, dim.wall
    shapes = []
    for sec in route.sections:
        plan = np.asarray(route.plan[sec.strand])
        cum = cumulative_length(plan)
        s0 = arc_on(plan, sec.q)
        for a, b in ((s0 - R / 2, s0), (s0, s0 + R / 2)):
            piece = sub_polyline(plan, cum, max(0.0, a), min(float(cum[-1]), b))
            if len(piece) > 1:
                shapes.append(LineString(piece).buffer(c / 2 + wall))
    return unary_union(shapes)


def arc_on(plan, q):
    from pipeline.geom.channel import _arc_of
    from pipeline.geom.polyline import cumulative_length

    pts = np.asarray(plan)
    return _arc_of(pts, cumulative_length(pts), q)
