"""The fixture's solids (manifolds, mm, assembly frame): the channel's voids, the vertical
holes with their reliefs, rod and bolt holes, alignment ribs and slots, and the pieces they
leave when the block is cut along the staircases (:mod:`pipeline.arrangement.stairs`)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.arrangement.air import inlets_and_bores
from pipeline.arrangement.block import DELTA, STRIP_MM
from pipeline.arrangement.grooves import arc_on
from pipeline.arrangement.stairs import cut_polygon, cut_segments, f_at
from pipeline.fits import RIB, ROD_HOLE_SEGMENTS

BOLT_DIAMETER_MM = 3.4  # M3 clearance (printed + printer.hole_compensation_mm: pipeline.fits)


def block_solids(route, dim, rods, rod_hole, printer, cut, cut_outer, X, Y, six, fixture, material) -> dict:
    """Every solid of the fixture (manifolds), keyed by name; see :mod:`pipeline.arrangement.stage`.

    ``route`` is the channel's route in the block frame, ``rods`` [(id, (x, y))] the
    six-piece rods (mm) with holes of radius ``rod_hole``, ``cut`` and ``cut_outer`` the
    staircases (:mod:`pipeline.arrangement.stairs`), X × Y the block's plan (mm). Besides
    the solids (``voids`` per slab, ``through``, ``rods``, ``bolt_solids``, ``inlet_top``,
    ``inlet_bottom``, ``front``, ``front_outer`` and the keys' ``rib_*`` and ``slot_*``) it
    holds the ``bolts`` (x, y, diameter), ``keys``, ``inlets`` and both cuts.
    """
    from pipeline import fits
    from pipeline.geom import solid as so

    H = dim.H
    voids, through = _voids(route, dim, rods, rod_hole, cut, X, Y)
    front, front_outer = cut_polygon(cut, Y), cut_polygon(cut_outer, Y)
    bolt_d = BOLT_DIAMETER_MM + fits.compensation(printer)
    bolts, keys, key_solids = _bolts_and_keys(route, dim, bolt_d, cut, cut_outer, X, Y)
    bolt_solids = [so.prism([so.circle((x, y), d / 2)], -DELTA, H + DELTA) for x, y, d in bolts]

    # inlets: the channel's open ends, and extra air inlets along long runs
    inlets, inlet_solids = inlets_and_bores(route, dim, material, fixture, X, Y, cut_outer if six else None,
                                            layers=("top",) if six else ("top", "bottom"))

    out = {"voids": {k: so.union(v) for k, v in voids.items()}, "through": so.union(through + bolt_solids),
           "rods": so.union(through), "bolt_solids": so.union(bolt_solids),
           "inlet_top": so.union(inlet_solids["top"]), "inlet_bottom": so.union(inlet_solids["bottom"]),
           "front": so.prism([front], -DELTA - 50.0, H + DELTA + 50.0),
           "front_outer": so.prism([front_outer], -DELTA - 50.0, H + DELTA + 50.0),
           "bolts": tuple(bolts), "keys": tuple(keys), "inlets": tuple(inlets), "cut": cut, "cut_outer": cut_outer}
    for k, v in key_solids.items():
        out[k] = so.union(v)
    return out


def _voids(route, dim, rods, rod_hole, cut, X, Y):
    """The channel's voids per slab ({"top", "bottom", "middle"}: lists of manifolds) and
    the rods' through holes (list): runs swept to their piece's face, the bends, the
    vertical holes with their reliefs at the cut."""
    from shapely.geometry import LineString

    from pipeline.geom import channel as ch
    from pipeline.geom import solid as so

    c, R, f, H = dim.c, dim.R, dim.f, dim.H
    h1, h2, zb, zt = dim.h1, dim.h2, dim.zb, dim.zt
    voids = {"top": [], "bottom": [], "middle": []}
    for run in route.runs:
        # round caps: where a run meets its bend the cap tucks under the bend's rising
        # floor instead of leaving a corner sticking out on the inside of a turn (the
        # open ends run on past the block's faces, so their caps are outside it)
        foot = LineString(_open_ends(run, c, X, Y)).buffer(c / 2, cap_style="round", join_style="round", quad_segs=8)
        if run.layer == "bottom":
            voids["bottom"].append(so.prism([foot], f, h1 + DELTA))
        else:
            voids["top"].append(so.prism([foot], h2 - DELTA, H - f))
    for s in route.sections:
        plan = route.plan[s.strand]
        s_on = arc_on(plan, s.q)
        for layer in ("bottom", "top"):
            side = -1 if s.from_layer == layer else 1  # the layer's run is before / after the hole
            floor_z, face_z = (f, h1) if layer == "bottom" else (H - f, h2)
            for slab in ch.bend_slices(plan, s_on, side, layer, R=R, c=c, floor_z=floor_z, face_z=face_z,
                                       layer_z=zb if layer == "bottom" else zt, overshoot=DELTA):
                voids[layer].append(so.hull(slab))
        voids["middle"].append(so.prism([so.circle(s.q, c / 2)], h1 - DELTA, h2 + DELTA))
    reliefs = hole_reliefs(cut, [(s.q, c / 2) for s in route.sections], dim.wall)
    if reliefs:
        voids["middle"].append(so.prism(reliefs, h1 - DELTA, h2 + DELTA))
    through = [so.prism([so.circle(p, rod_hole, ROD_HOLE_SEGMENTS)], -DELTA, H + DELTA) for _, p in rods]
    return voids, through


def _bolts_and_keys(route, dim, bolt_d, cut, cut_outer, X, Y):
    """The margins' clamp bolts [(x, y, diameter)], alignment keys [dict] and the keys'
    solids ({"rib_bottom", "slot_middle", "rib_middle", "slot_top"}: lists of manifolds),
    in the two x-strips, clear of the channels and of the cuts (mm)."""
    from shapely.geometry import LineString, Point, Polygon

    from pipeline.geom import solid as so

    c, clr, h1, h2 = dim.c, dim.clr, dim.h1, dim.h2
    # margins: bolts and keys in the two x-strips, clear of channels and of the cut
    taken = [LineString(r.points).buffer(c / 2 + dim.wall) for r in route.runs]
    bolts, keys, key_solids = [], [], {"rib_bottom": [], "slot_middle": [], "rib_middle": [], "slot_top": []}
    rw, rl, rh = RIB
    for xs in (STRIP_MM / 2 + 1.0, X - STRIP_MM / 2 - 1.0):
        fy, fo = f_at(cut, xs), f_at(cut_outer, xs)
        # a bolt near each corner: the first spot, walking in from the corner, that keeps
        # clear of the channels and (a rib's half length further) of both cuts
        for ys in (np.arange(5.0, Y / 3, 0.5), np.arange(Y - 5.0, 2 * Y / 3, -0.5)):
            for yb in ys:
                spot = Point(xs, yb).buffer(bolt_d / 2 + dim.wall)
                if min(abs(yb - fy), abs(yb - fo)) > rl / 2 + bolt_d / 2 + dim.wall + 1.0 and \
                        not any(spot.intersects(t) for t in taken):
                    bolts.append((float(xs), float(yb), bolt_d))
                    break
        rib = Polygon([(xs - rw / 2, fy - rl / 2), (xs + rw / 2, fy - rl / 2), (xs + rw / 2, fy + rl / 2),
                       (xs - rw / 2, fy + rl / 2)])
        if 0 < fy - rl / 2 and fy + rl / 2 < Y and not any(rib.buffer(clr + dim.wall).intersects(t) for t in taken):
            key_solids["rib_bottom"].append(so.prism([rib], h1 - DELTA, h1 + rh))
            key_solids["slot_middle"].append(so.prism([rib.buffer(clr, join_style="mitre")], h1 - DELTA,
                                                      h1 + rh + clr))
            keys.append({"rib_on": "bottom", "slot_in": "middle", "centre": [float(xs), float(fy)],
                         "size_mm": [rw, rl, rh], "along": "y"})
        for side, yc in (("front", (fy + 0.0) / 2), ("back", (fy + Y) / 2)):
            lm = min(8.0, abs(fy - (0.0 if side == "front" else Y)) - 4 * dim.wall)
            if lm < 4.0:
                continue
            rib2 = Polygon([(xs - rw / 2, yc - lm / 2), (xs + rw / 2, yc - lm / 2), (xs + rw / 2, yc + lm / 2),
                            (xs - rw / 2, yc + lm / 2)])
            if any(rib2.buffer(clr + dim.wall).intersects(Point(b[0], b[1]).buffer(b[2] / 2)) for b in bolts):
                continue
            if any(rib2.buffer(clr + dim.wall).intersects(t) for t in taken):
                continue
            # its slot must lie wholly in the top half above that middle half
            if (side == "front" and yc + lm / 2 + clr + dim.wall > fo) or \
                    (side == "back" and yc - lm / 2 - clr - dim.wall < fo):
                continue
            key_solids["rib_middle"].append(so.prism([rib2], h2 - DELTA, h2 + rh))
            key_solids["slot_top"].append(so.prism([rib2.buffer(clr, join_style="mitre")], h2 - DELTA, h2 + rh + clr))
            keys.append({"rib_on": f"middle-{side}", "slot_in": "top", "centre": [float(xs), float(yc)],
                         "size_mm": [rw, lm, rh], "along": "z"})
    return bolts, keys, key_solids


RELIEF_MIN_DEG = 60.0  # the least angle of material where the cut leaves a hole


def relief_reach(d, r, h, extent, min_deg):
    """How far along a cut segment (from the foot of the hole's centre, mm) a relief must
    reach so that material meets the cut at ``min_deg`` or more: the wedge at the relief's
    corner E is 180° − (atan(d/u) + asin(r/|OE|)), u the distance along the segment."""
    for u in np.arange(h, extent + 1e-9, 0.05):
        if u <= 0:
            continue
        wedge = 180.0 - math.degrees(math.atan2(d, u) + math.asin(min(1.0, r / math.hypot(d, u))))
        if wedge >= min_deg:
            return float(u)
    return float(extent)


def hole_reliefs(cut, holes, wall, min_deg: float = RELIEF_MIN_DEG) -> list:
    """Plan polygons widening vertical holes where the cut leaves them at a glancing angle.

    A cut plane at distance d < r from a hole's centre meets its wall at acos(d/r): near
    d = r that leaves a feather edge of material on the side holding the centre. Each such
    crossing gets the hull of the hole and a point E further along the cut, placed so that
    the material at E meets the cut at ``min_deg`` or more; the string, in the middle of
    the hole, is not touched, and the relief stays within the hole's own wall zone.
    """
    from shapely.geometry import MultiPoint

    from pipeline.geom import solid as so

    out = []
    for q, radius in holes:
        o = np.asarray(q, dtype=np.float64)
        r = so.circle_reach(radius)
        ring = so.circle(o, radius)
        for a, b in cut_segments(cut):
            a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
            length = float(np.linalg.norm(b - a))
            if length < 1e-9:
                continue
            t = (b - a) / length
            foot = float(np.dot(o - a, t))  # the centre's foot on the segment's line
            d = abs(float(t[0] * (o - a)[1] - t[1] * (o - a)[0]))
            if d >= r or math.degrees(math.acos(d / r)) >= min_deg:
                continue
            h = math.sqrt(r * r - d * d)
            for sgn in (1.0, -1.0):
                at = foot + sgn * h  # where the segment leaves the hole
                if not (1e-6 < at < length - 1e-6):
                    continue
                extent = (length - foot) if sgn > 0 else foot
                u = relief_reach(d, r, h, min(extent, h + r + wall), min_deg)
                e = a + t * (foot + sgn * u)
                out.append(MultiPoint([tuple(p) for p in ring] + [tuple(e)]).convex_hull)
    return out


def _open_ends(run, c, X, Y):
    """A run's plan polyline with its open ends carried on through the block face far
    enough that the whole flat end of the channel lies outside: by (c/2)·tan θ + 1/cos θ
    + 1 mm, θ the angle between the channel and the face's normal."""
    pts = np.asarray(run.points, dtype=np.float64)
    out = [pts]
    for head, at_end, (p, prev) in ((True, run.starts_at_end, (pts[0], pts[1])),
                                    (False, run.ends_at_end, (pts[-1], pts[-2]))):
        if not at_end:
            continue
        d = p - prev
        d = d / np.linalg.norm(d)
        normal = max(abs(d[0]), abs(d[1])) if (p[0] <= 1e-6 or p[0] >= X - 1e-6 or p[1] <= 1e-6 or
                                              p[1] >= Y - 1e-6) else 1.0
        cos_t = max(normal, 0.2)
        e = (c / 2) * math.sqrt(1 - cos_t * cos_t) / cos_t + 1 / cos_t + 1.0
        extra = p + e * d
        out = [np.vstack([[extra], out[0]])] if head else [np.vstack([out[0], [extra]])]
    return out[0]


def declared_voids(m, dim, X, Y):
    """The voids the pieces leave by design, each clipped to the slab it is cut from."""
    from pipeline.geom import solid as so

    h1, h2, H = dim.h1, dim.h2, dim.H
    sb, sm, st = so.box(0, 0, 0, X, Y, h1), so.box(0, 0, h1, X, Y, h2), so.box(0, 0, h2, X, Y, H)
    items = [("channel, bottom layer", m["voids"]["bottom"] ^ sb), ("vertical holes", m["voids"]["middle"] ^ sm),
             ("channel, top layer", m["voids"]["top"] ^ st), ("rod and bolt holes", m["through"] ^ so.box(0, 0, 0, X, Y, H)),
             ("air inlets", (m["inlet_top"] ^ st) + (m["inlet_bottom"] ^ sb)),
             ("key clearance, middle", (m["slot_middle"] ^ sm) - m["rib_bottom"]),
             ("key clearance, top", (m["slot_top"] ^ st) - m["rib_middle"])]
    out = []
    for name, solid in items:
        if not solid.is_empty():
            v, t = so.arrays(solid)
            out.append((name, v, t))
    return tuple(out)


def piece_solids(m, dim, X, Y, six):
    """The fixture's pieces in assembly pose: name → manifold."""
    from pipeline.geom import solid as so

    h1, h2, H = dim.h1, dim.h2, dim.H
    bottom = (so.box(0, 0, 0, X, Y, h1) + m["rib_bottom"]) - m["voids"]["bottom"] - m["through"] - m["inlet_bottom"]
    middle = ((so.box(0, 0, h1, X, Y, h2) - m["slot_middle"]) + m["rib_middle"]) - m["voids"]["middle"] - m["through"]
    top = so.box(0, 0, h2, X, Y, H) - m["voids"]["top"] - m["through"] - m["inlet_top"] - m["slot_top"]
    front, outer = m["front"], m["front_outer"]
    pieces = {}
    if six:
        pieces["top-front"], pieces["top-back"] = top ^ outer, top - outer
    else:
        pieces["top"] = top
    pieces["middle-front"], pieces["middle-back"] = middle ^ front, middle - front
    if six:
        pieces["bottom-front"], pieces["bottom-back"] = bottom ^ outer, bottom - outer
    else:
        pieces["bottom"] = bottom
    return {name: drop_slivers(solid) for name, solid in pieces.items()}


def drop_slivers(solid, min_volume_mm3: float = 1e-3):
    """A piece less the zero-volume shells booleans can leave where faces coincide
    (real fragments are kept, and verify rejects a piece in two)."""
    from pipeline.geom import solid as so

    parts = solid.decompose()
    if len(parts) < 2:
        return solid
    return so.union([p for p in parts if abs(p.volume()) >= min_volume_mm3])
