"""The drive's printed parts as meshes in print pose, each flat on the bed (mm).

Every part is a prism (or a union of prisms) over a shapely region, so each is closed
and one volume by construction; verify still reads every STL back and checks it.
Assembly frame: the layout's plan frame, z = 0 on the base plate's top.

* **base plate** — the hull of every rod position, the shaft and the columns, 15 mm
  wider; a slot per track, rod diameter + clearance wide, whose closed end is the
  slider's end stop at its tight position; press-fit holes for the stationary rods;
  M3 holes for the legs and the mount's columns. Larger than the bed, it is cut into
  tiles (:func:`tile_cuts`): first across x into strips, then each strip across y,
  every cut clear of slots and holes by a dovetail's depth and a wall, with dovetail
  tabs (the arrangement's ``TAB``) where a tab and a wall around it meet nothing.
* **slider** — the carriage riding on the plate: a disc of ``slider_carriage_mm``
  around each of its rods (their hull for a shared slider), rod bores press fit;
  **collar** — the same footprint under the plate, so the rod stands square.
* **coupler** — a flat link, an eye for the rod's lower end and one for the crank pin.
* **crank** — a disc on the shaft holding every crank pin at its radius and phase.
* **cam plate** — a disc with one slot per slider (the pin's path seen from the
  plate, :func:`pipeline.geom.mechanism.cam_plate.cam_slot`), one per shaft.
* **motor mount** — a plate under the crank with the motor's bolt pattern, standing on
  columns screwed to the base plate; **legs** carry the plate above the table.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.drive.prisms import circle, footed_part, placed_part

TAB = (6.0, 9.0, 5.0)  # dovetail root width, tip width, depth (mm): the arrangement's tiles' tab
PLATE_MARGIN_MM = 15.0
M3_CLEAR_MM = 3.4
LEG_D_MM = 16.0
COLUMN_D_MM = 10.0
NEMA17_BOLTS_MM = 31.0
NEMA17_BOSS_MM = 22.5
NEMA17_BODY_MM = 42.3
MOTOR_LENGTH_MM = 48.0
BEARING_OD_MM = 16.0  # 625ZZ
BAR_MM = 24.0  # the bars joining the shafts of one mount
D_SHAFT_MM = 5.0
HORN_SCREW_CIRCLE_MM = 16.0


# ------------------------------------------------------------------------ the plate


def plate_region(points, margin_mm: float = None):
    """The plate outline: the hull of ``points`` grown by ``margin_mm`` (``PLATE_MARGIN_MM``)."""
    from shapely.geometry import MultiPoint

    margin = PLATE_MARGIN_MM if margin_mm is None else margin_mm
    return MultiPoint([tuple(p) for p in points]).convex_hull.buffer(margin, quad_segs=8)


def track_slot(a, b, rod_r: float, clearance: float):
    """A track's slot from rod centre ``a`` to ``b`` (mm): the segment grown by the rod's
    radius and half the clearance, so the rod slides with ``clearance`` in all (the
    fit-test coupon, :mod:`pipeline.coupon`, cuts its slot by this rule too)."""
    from shapely.geometry import LineString

    return LineString([tuple(a), tuple(b)]).buffer(rod_r + clearance / 2, quad_segs=16)


def slot_regions(mech, stack):
    """One slot per rod track: the segment loose → tight grown by half the slot."""
    out = []
    for s in mech.sliders:
        tight = np.asarray(s.tight)
        loose = tight + s.stroke_mm * np.asarray(s.u)
        for off in ((0.0, 0.0),) + tuple(s.offsets):
            a, b = tight + np.asarray(off), loose + np.asarray(off)
            out.append((s, track_slot(a, b, stack.rod_r, stack.clearance)))
    return out


def tile_cuts(outline, keep_out, bed, wall: float):
    """Guillotine tiling: x cuts into strips, then y cuts per strip, so every tile fits
    the bed (either way round). Returns [(strip box, [tile boxes])] as shapely boxes, and
    the joints [(orientation 'x'|'y', position, (lo, hi), tab centres)], or raises
    ValueError naming where no cut fits."""
    from shapely.geometry import LineString, box

    short, long_ = sorted(float(b) for b in bed[:2])
    root, tip, depth = TAB
    x0, y0, x1, y1 = outline.bounds
    blocked = keep_out.buffer(wall + depth)

    def cuts_along(lo, hi, full, line_at):
        """Cuts c with every tile (its tabs, ``depth`` past its high cut, included) at most
        ``full`` long, each as far along as a clear line allows."""
        out, start = [], lo
        while hi - start > full:
            c = start + full - depth - 1.0
            while c > start + depth + 10.0:
                if not line_at(c).intersects(blocked):
                    break
                c -= 0.5
            else:
                raise ValueError(f"no place to cut the base plate between {start:.0f} and {start + full:.0f} mm")
            out.append(float(c))
            start = c
        return out

    width_y = y1 - y0
    full_x = (long_ if width_y <= short else short) - 1.0
    xs = cuts_along(x0, x1, full_x, lambda c: LineString([(c, y0 - 1), (c, y1 + 1)]).intersection(outline))
    edges = [x0 - 1.0] + xs + [x1 + 1.0]
    strips, joints = [], []
    for k in range(len(edges) - 1):
        strip = box(edges[k], y0 - 1.0, edges[k + 1], y1 + 1.0)
        part = strip.intersection(outline)
        sx0, sy0, sx1, sy1 = part.bounds
        full_y = (long_ if sx1 - sx0 + depth <= short else short) - 1.0
        ys = cuts_along(sy0, sy1, full_y, lambda c: LineString([(sx0 - 1, c), (sx1 + 1, c)]).intersection(part))
        yedges = [y0 - 1.0] + ys + [y1 + 1.0]
        strips.append((strip, [box(edges[k], yedges[j], edges[k + 1], yedges[j + 1]) for j in range(len(yedges) - 1)]))
        for c in ys:
            seg = LineString([(sx0, c), (sx1, c)]).intersection(part)
            joints.append(("y", c, seg.bounds, k))
    for c in xs:
        seg = LineString([(c, y0), (c, y1)]).intersection(outline)
        joints.append(("x", c, seg.bounds, None))
    return strips, joints


def tile_cuts_either_way(outline, keep_out, bed, wall):
    """:func:`tile_cuts` with strips across x first, else across y (the plate mirrored about
    x = y, tiled, mirrored back)."""
    from shapely import affinity

    try:
        return tile_cuts(outline, keep_out, bed, wall)
    except ValueError as first:
        def swap(g):
            return affinity.affine_transform(g, [0, 1, 1, 0, 0, 0])

        try:
            strips, joints = tile_cuts(swap(outline), swap(keep_out), bed, wall)
        except ValueError:
            raise first from None
        strips = [(swap(strip), [swap(t) for t in row]) for strip, row in strips]
        joints = [("y" if kind == "x" else "x", c, (b[1], b[0], b[3], b[2]), k) for kind, c, b, k in joints]
        return strips, joints


def _tabs(joint, outline, keep_out, wall):
    """Dovetail tabs across one joint: up to two, where the tab grown by a wall stays in
    the plate and meets no slot or hole."""
    from shapely.geometry import Polygon

    root, tip, depth = TAB
    kind, c, (bx0, by0, bx1, by1), _ = joint
    lo, hi = (by0, by1) if kind == "x" else (bx0, bx1)
    inner = outline.buffer(-wall)
    ok = []
    for w in np.arange(lo + tip, hi - tip, 0.5):
        if kind == "x":
            tab = Polygon([(c - 0.01, w - root / 2), (c + depth, w - tip / 2), (c + depth, w + tip / 2),
                           (c - 0.01, w + root / 2)])
        else:
            tab = Polygon([(w - root / 2, c - 0.01), (w - tip / 2, c + depth), (w + tip / 2, c + depth),
                           (w + root / 2, c - 0.01)])
        if inner.contains(tab) and not tab.buffer(wall).intersects(keep_out):
            ok.append((float(w), tab))
    if not ok:
        raise ValueError(f"no room for a dovetail across the base plate's joint at {kind} = {c:.1f} mm")
    if ok[-1][0] - ok[0][0] > 3 * tip:
        return [ok[len(ok) // 5], ok[-1 - len(ok) // 5]]
    return [ok[len(ok) // 2]]


def base_plate_parts(outline, holes, keep_out, bed, stack, name="base-plate", role="base-plate",
                     thickness=None, z=None):
    """A plate as tiles that fit the bed (the base plate by default; a cam plate too):
    (parts, joints as (kind, position mm, tab centres))."""
    from shapely.ops import unary_union

    thickness = stack.plate_t if thickness is None else thickness
    z = -stack.plate_t if z is None else z
    plate = outline.difference(unary_union(holes))
    strips, joints = tile_cuts_either_way(outline, keep_out, bed, stack.wall)
    tab_sets = [(_j, _tabs(_j, outline, keep_out, stack.wall)) for _j in joints]
    tiles = [t for _, row in strips for t in row]
    parts = []
    for n, tile in enumerate(tiles):
        region = tile
        for (kind, c, _, strip), tabs in tab_sets:
            for _, tab in tabs:
                # the tab belongs to the tile on the joint's low side and is cut from the other
                probe = tab.centroid
                low_side = tile.contains(_shift(probe, kind, -1.0))
                if low_side and tile.buffer(1e-6).intersects(tab):
                    region = region.union(tab)
                elif tile.contains(_shift(probe, kind, 1.0)):
                    region = region.difference(tab)
        piece = region.intersection(plate)
        if piece.is_empty or piece.area < 1.0:
            continue
        if piece.geom_type != "Polygon":
            piece = max(piece.geoms, key=lambda g: g.area)
        tile_name = name if len(tiles) == 1 else f"{name}-{len(parts) + 1}"
        parts.append(placed_part(tile_name, role, piece, thickness, z))
    out_joints = tuple((kind, round(float(c), 3), tuple(round(w, 3) for w, _ in tabs))
                       for (kind, c, _, _), tabs in tab_sets)
    return parts, out_joints


def _shift(point, kind, d):
    from shapely.geometry import Point

    return Point(point.x + d, point.y) if kind == "x" else Point(point.x, point.y + d)


# ------------------------------------------------------------------- moving parts


def carriage_region(slider, stack, where, bore: float):
    from shapely.geometry import MultiPoint

    pins = [np.asarray(where)] + [np.asarray(where) + np.asarray(o) for o in slider.offsets]
    outer = MultiPoint([tuple(p) for p in pins]).buffer(stack.carriage_r, quad_segs=16).convex_hull
    for p in pins:
        outer = outer.difference(circle(p, bore / 2))
    return outer


def slider_parts(mech, stack):
    """Carriage and collar of every slider, placed at its loose position; a linkage's
    (a sliding cam's) collar is an arm reaching ``arm_mm`` along the track to its pin."""
    from shapely.geometry import LineString

    out = []
    for s in mech.sliders:
        loose = np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u)
        region = carriage_region(s, stack, loose, 2 * stack.rod_r + stack.hole_comp)  # rods press in
        out.append(placed_part(f"slider-{s.index}", "slider", region, stack.carriage_h, 0.0))
        if mech.kind in ("linkage", "cam") and s.arm_mm:  # a sliding cam's arm is a carriage wide
            pin = loose + s.arm_mm * np.asarray(s.u)
            arm = LineString([tuple(loose), tuple(pin)]).buffer(
                stack.link_w / 2 if mech.kind == "linkage" else stack.carriage_r, quad_segs=16).union(region)
            arm = arm.difference(circle(loose, stack.rod_r + stack.hole_comp / 2)).difference(
                circle(pin, stack.pin_r + stack.hole_comp / 2))
            out.append(placed_part(f"arm-{s.index}", "collar", arm, stack.collar_h, -stack.plate_t - stack.collar_h))
        else:
            out.append(placed_part(f"collar-{s.index}", "collar", region, stack.collar_h,
                                    -stack.plate_t - stack.collar_h))
    return out


def coupler_region(a, b, stack, pin_b: float):
    """A coupler from the crank pin at ``a`` to the slider's pin (radius ``pin_b``) at ``b``."""
    from shapely.geometry import LineString

    body = LineString([tuple(a), tuple(b)]).buffer(stack.link_w / 2, quad_segs=16)
    body = body.difference(circle(a, stack.pin_r + stack.clearance / 2 + stack.hole_comp / 2))  # the pin turns
    return body.difference(circle(b, pin_b + stack.clearance / 2))


def linkage_parts(mech, stack, shaft_kind: str):
    """Couplers (at the loose position, θ = 0) and the crank disc."""
    from pipeline.geom.mechanism.check import crank_pins, is_stacked

    stacked = is_stacked(mech)
    out = []
    th0 = np.array([0.0])
    pins = {}
    for s in mech.sliders:
        pin = crank_pins(mech, s, th0)[0]
        pins[s.index] = pin
        loose = np.asarray(s.tight) + (s.stroke_mm + s.arm_mm) * np.asarray(s.u)
        top = stack.level_top(s.layer) if stacked else stack.layer_top(s.layer)
        out.append(placed_part(f"coupler-{s.index}", "coupler",
                                coupler_region(pin, loose, stack, stack.pin_r if s.arm_mm else stack.rod_r),
                                stack.link_t, top - stack.link_t))
    from pipeline.geom.mechanism.check import crank_discs

    z = stack.disc_top(len(mech.sliders)) - stack.disc_t
    discs = crank_discs(mech, stack)
    for k, (shaft, radius) in enumerate(discs):
        if stacked:
            z = stack.level_disc_top(next(s.layer for s in mech.sliders if s.shaft == k)) - stack.disc_t
        disc = circle(shaft, radius, 128)
        for s in mech.sliders:
            if s.shaft == k:
                disc = disc.difference(circle(pins[s.index], stack.pin_r + stack.hole_comp / 2))
        disc = disc.difference(_hub(shaft, shaft_kind, stack.hole_comp))
        out.append(placed_part("crank" if len(discs) == 1 else f"crank-{k + 1}", "crank", disc, stack.disc_t, z))
    return out


def _hub(centre, shaft_kind: str, comp: float = 0.0):
    """The bore that takes the motor: a 5 mm D-shaft (flat at 4.5 mm) or a servo horn
    (a 9 mm recess through, four M2 holes on a 16 mm circle); ``comp``: the printer's hole
    compensation (mm, :mod:`pipeline.fits`)."""
    from shapely.geometry import box
    from shapely.ops import unary_union

    c = np.asarray(centre)
    if shaft_kind == "servo-horn":
        holes = [circle(c + HORN_SCREW_CIRCLE_MM / 2 * np.array([math.cos(a), math.sin(a)]), 1.1 + comp / 2, 24)
                 for a in np.radians([45.0, 135.0, 225.0, 315.0])]
        return unary_union([circle(c, 4.5, 48)] + holes)
    d = D_SHAFT_MM + 0.2 + comp
    bore = circle(c, d / 2, 48)
    flat = box(c[0] - d, c[1] + d / 2 - 0.5 - 0.1, c[0] + d, c[1] + d)
    return bore.difference(flat)


def cam_parts(mech, stack, shaft_kind: str, th, table, bed):
    """One cam plate per shaft, at θ = 0 (slots in the plate's frame turned back); a plate
    larger than the bed is printed as tiles with dovetails, glued: (parts, joints)."""
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    from pipeline.geom.mechanism.cam_plate import cam_slot

    out, joints_all = [], []
    for k, shaft in enumerate(mech.shafts):
        members = [s for s in mech.sliders if s.shaft == k]
        slots, reach = [], 0.0
        for s in members:
            line = cam_slot(mech, s, th, table[s.index][1]) + np.asarray(shaft)[None, :]
            reach = max(reach, float(np.max(np.hypot(*(line - np.asarray(shaft)[None, :]).T))))
            slots.append(LineString([tuple(p) for p in line]).buffer(stack.rod_r + stack.clearance / 2, quad_segs=16))
        disc = circle(shaft, reach + stack.rod_r + stack.clearance + 2 * stack.wall, 192)
        holes = slots + [_hub(shaft, shaft_kind, stack.hole_comp)]
        name = "cam-plate" if len(mech.shafts) == 1 else f"cam-plate-{k + 1}"
        tiles, joints = base_plate_parts(disc, holes, unary_union(holes), bed, stack, name=name, role="cam-plate",
                                         thickness=stack.link_t, z=stack.layer_top(0) - stack.link_t)
        out += tiles
        joints_all += [(name,) + j for j in joints]
    return out, joints_all


def mount_parts(shafts, columns, z_top: float, stack, name: str, motor: bool):
    """A mount under the cranks: a plate around ``shafts`` (the NEMA 17 pattern at the first
    when ``motor``, else a 625 bearing seat at each) and a column up to the base plate's
    underside at each of ``columns``; printed as one part, columns up."""
    from shapely.ops import unary_union

    holes = []
    for k, shaft in enumerate(shafts):
        c = np.asarray(shaft)
        if motor and k == 0:
            holes.append(circle(c, NEMA17_BOSS_MM / 2 + 0.2, 64))
            holes += [circle(c + NEMA17_BOLTS_MM / 2 * np.array([sx, sy]), (M3_CLEAR_MM + stack.hole_comp) / 2, 24)
                      for sx in (-1, 1) for sy in (-1, 1)]
        else:
            holes.append(circle(c, BEARING_OD_MM / 2 + 0.1 + stack.hole_comp / 2, 64))
    plate = mount_region(shafts, columns).difference(unary_union(holes))
    cols = [circle(p, COLUMN_D_MM / 2, 48).difference(circle(p, 1.25, 24)) for p in columns]
    return footed_part(name, "motor-mount", plate, stack.disc_t, cols, -stack.plate_t - z_top,
                       z_top - stack.disc_t + 0.0)


def mount_region(shafts, columns):
    """A mount plate's outline: a motor's square around each shaft and an arm from the
    nearest shaft to each column."""
    from shapely.geometry import MultiPoint, box
    from shapely.ops import unary_union

    regions = [box(c[0] - NEMA17_BODY_MM / 2, c[1] - NEMA17_BODY_MM / 2, c[0] + NEMA17_BODY_MM / 2,
                   c[1] + NEMA17_BODY_MM / 2) for c in (np.asarray(q) for q in shafts)]
    # bars along a spanning tree (Prim's, nearest first) join the shafts' squares into one plate
    joined = [0]
    while len(joined) < len(shafts):
        a, b = min(((i, j) for i in joined for j in range(len(shafts)) if j not in joined),
                   key=lambda ij: np.hypot(*(np.asarray(shafts[ij[0]]) - np.asarray(shafts[ij[1]]))))
        regions.append(MultiPoint([tuple(shafts[a]), tuple(shafts[b])]).buffer(BAR_MM / 2, quad_segs=8).convex_hull)
        joined.append(b)
    for p in columns:
        near = min(shafts, key=lambda q: np.hypot(*(np.asarray(q) - np.asarray(p))))
        regions.append(MultiPoint([tuple(near), tuple(p)]).buffer(COLUMN_D_MM / 2, quad_segs=8).convex_hull)
    return unary_union(regions)


def mount_groups(shafts, clearance: float) -> list:
    """Shaft indices grouped so that the mounts' plates (a motor's square each) that would
    touch become one part: connected components of the squares' overlaps."""
    n, parent = len(shafts), list(range(len(shafts)))

    def find(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            d = np.abs(np.asarray(shafts[i]) - np.asarray(shafts[j]))
            if d.max() < NEMA17_BODY_MM + clearance:
                parent[find(j)] = find(i)
    groups = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values())


def leg_parts(legs, height: float, stack):
    out = []
    for n, p in enumerate(legs, 1):
        region = circle(p, LEG_D_MM / 2, 48).difference(circle(p, 1.25, 24))
        out.append(placed_part(f"leg-{n}", "leg", region, height, -stack.plate_t - height))
    return out
