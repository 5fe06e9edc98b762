"""The tilted-rod tightening fixture (thesis §4.2, Theorem 2; ``fixture.tightening: tilted``).

Every rod is one bent steel rod standing in a **carrier plate** under the **deck** (the
base plate, with a slot along each track). From its socket it rises straight at its
loose position — far enough for the six-piece arrangement fixture and the lift of its
top halves (``free_below_mm`` + block height + ``rods_straight_above_mm``) — then leans
to its tight position over ``lean_mm``, then stands straight again for ``TOP_MM``.

Pulling the string's ends alone gives no force to lift the string onto the leans (along
the straight sections the rope length does not change), so the carrier is lowered
instead, by a hand knob on an M8 lead screw, on four guide rods: the string stays on the
deck while the rods slide down through their slots, and where the deck crosses a rod
moves along its track from loose to tight — all rods in step, the layout's linear
motion with the lowering as its parameter (one group).

The rods' axes and the certificate (DESIGN §5: axes apart by Theorem 2, each rod inside
its slot at every 0.5 mm of lowering, the guides and the screw clear of the rods) are
the motion model's, :mod:`pipeline.geom.mechanism.tilted`, which verify runs again.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.mechanism import synthesis as sy
from pipeline.geom.mechanism.tilted import CARRIER_T_MM, GAP_MM, MAX_LEAN_DEG, TOP_MM, rod_axes

GUIDE_D_MM = 8.0
SCREW_D_MM = 8.0


def design(sliders, stack, arrangement, material):
    """The tilted mechanism for ``sliders`` (one group), or (None, why)."""
    if len({s.finish_t for s in sliders}) > 1:
        return None, f"{len({s.finish_t for s in sliders})} tightening groups: tilted rods move all in step"
    if arrangement.variant == "six-piece":  # the block on its seat, then its top halves' lift
        from pipeline.drive.seat import seat_height

        straight = seat_height(arrangement, 0.0, stack.clearance) + float(arrangement.block_mm[2]) \
            + float(arrangement.rods_straight_above_mm)
    else:
        straight = float(material.string_diameter_mm) * 2
    longest = max(s.stroke_mm for s in sliders)
    lean = longest / math.tan(math.radians(MAX_LEAN_DEG))
    mech = sy.Mechanism("tilted", (), straight + lean, 0, tuple(sliders), straight_mm=straight, lean_mm=lean)
    return mech, ""


def fixed_parts(mech, stack, stationary):
    """The lead screw (nearest the middle) and four guides (nearest the corners): grid
    points clear of every rod's footprint; None when there is no room."""
    from shapely.geometry import LineString, MultiPoint, Point
    from shapely.ops import unary_union

    axes = rod_axes(mech, stack)
    prints = unary_union([LineString(axis[:, :2]) if np.ptp(axis[:, :2], axis=0).max() > 0 else Point(axis[0, :2])
                          for axis in axes.values()] + [Point(p) for p in stationary.values()])
    pts = [tuple(a[0, :2]) for a in axes.values()] + [tuple(a[-1, :2]) for a in axes.values()]
    hull = MultiPoint(pts).convex_hull
    region = hull.buffer(25.0)
    x0, y0, x1, y1 = region.bounds
    grid = [np.array((x, y)) for x in np.arange(x0, x1, 2.5) for y in np.arange(y0, y1, 2.5)
            if region.contains(Point(x, y))]

    def free(r):
        return [p for p in grid if prints.distance(Point(p)) >= r + stack.rod_r + stack.clearance + 2.0]

    screw_ok = free(SCREW_D_MM / 2 + 6.0)  # room for the nut trap around the screw
    if not screw_ok:
        return None
    centre = np.asarray(hull.centroid.coords[0])
    screw = min(screw_ok, key=lambda p: np.hypot(*(p - centre)))
    guides_ok = [p for p in free(GUIDE_D_MM / 2 + 3.0) if np.hypot(*(p - screw)) > 20.0]
    corners = np.asarray(hull.minimum_rotated_rectangle.exterior.coords)[:4]
    out = [("lead screw", tuple(map(float, screw)), SCREW_D_MM / 2)]
    for n, c in enumerate(corners):
        if not guides_ok:
            return None
        g = min(guides_ok, key=lambda p: np.hypot(*(p - c)))
        out.append((f"guide {n + 1}", tuple(map(float, g)), GUIDE_D_MM / 2))
        guides_ok = [p for p in guides_ok if np.hypot(*(p - g)) > 30.0]
    return tuple(out)


FOOT_H_MM = 15.0
FOOT_D_MM = 24.0
KNOB_D_MM = 40.0
KNOB_H_MM = 12.0
NUT_FLATS_MM = 13.0  # M8


def _hexagon(c, flats):
    from shapely.geometry import Polygon

    r = flats / 2 / math.cos(math.pi / 6) + 0.15
    return Polygon([(c[0] + r * math.cos(a), c[1] + r * math.sin(a)) for a in np.radians(np.arange(0, 360, 60))])


def parts_and_hardware(mech, stack, stationary, fixed, bed, plate_margins, arrangement=None):
    """(parts, joints, outline, hardware, rod lengths, notes) of the tilted fixture: the deck
    (the base plate: slots, press-fit holes for the guides, a clearance hole for the screw),
    the carrier (rod sockets, guide bushings, the screw's nut trap), the knob and the feet."""
    from shapely.geometry import MultiPoint
    from shapely.ops import unary_union

    from pipeline.drive import parts as pp, prisms

    screw = next(p for n, p, _ in fixed if n == "lead screw")
    guides = [p for n, p, _ in fixed if n.startswith("guide")]
    slots = [r for _, r in pp.slot_regions(mech, stack)]
    comp = stack.hole_comp / 2  # every bought part's hole: pipeline.fits
    deck_holes = slots + [prisms.circle(p, stack.rod_r + comp, 128) for p in stationary.values()]
    deck_holes += [prisms.circle(p, GUIDE_D_MM / 2 + comp, 64) for p in guides]
    deck_holes += [prisms.circle(screw, SCREW_D_MM / 2 + 0.3 + comp, 48)]
    keep = unary_union(deck_holes)
    axes = rod_axes(mech, stack)
    pts = [a[0, :2] for a in axes.values()] + [a[-1, :2] for a in axes.values()]
    pts += [np.asarray(p) for p in stationary.values()] + [np.asarray(p) for p in guides] + [np.asarray(screw)]
    parts = []
    for margin in plate_margins:
        outline = pp.plate_region(pts, margin)
        try:
            deck, joints = pp.base_plate_parts(outline, deck_holes, keep, bed, stack, name="deck", role="base-plate")
            break
        except ValueError:
            if margin == plate_margins[-1]:
                raise
    parts += deck
    joints = tuple(("deck",) + j for j in joints)
    seat_notes, seat_report = (), {}
    if arrangement is not None and arrangement.variant == "six-piece":
        from pipeline.drive import seat as st_

        squares = st_.spacers(arrangement, keep, stack.wall, outline.buffer(-1.0))
        seat_h = st_.seat_height(arrangement, 0.0, stack.clearance)
        parts += [prisms.placed_part(f"spacer-{k + 1}", "spacer", q, seat_h, 0.0) for k, q in enumerate(squares)]
        clear = st_.drop_clearance(arrangement, seat_h, 0.0)
        seat_report = {"seat_mm": seat_h, "seat_drop_clearance_mm": clear}
        seat_notes = (f"the six-piece block sits on 4 spacers {seat_h:.1f} mm tall on the deck; take them out first, "
                      f"then the bottom halves drop {float(arrangement.free_below_mm) - 1.0:.1f} mm and end "
                      f"{clear:.1f} mm above the deck",)
    # the carrier: sockets at the loose positions (the rods' straight feet), bushings, nut trap
    sockets = [a[0, :2] for a in axes.values()]
    c_pts = sockets + [np.asarray(p) for p in guides] + [np.asarray(screw)]
    c_out = MultiPoint([tuple(p) for p in c_pts]).convex_hull.buffer(12.0, quad_segs=8)
    c_holes = [prisms.circle(p, stack.rod_r + comp, 128) for p in sockets]
    c_holes += [prisms.circle(p, GUIDE_D_MM / 2 + 0.25 + comp, 64) for p in guides] + [_hexagon(screw, NUT_FLATS_MM)]
    z_carrier = -stack.plate_t - GAP_MM - CARRIER_T_MM
    carrier, c_joints = pp.base_plate_parts(c_out, c_holes, unary_union(c_holes), bed, stack, name="carrier",
                                            role="carrier", thickness=CARRIER_T_MM, z=z_carrier)
    parts += carrier
    joints += tuple(("carrier",) + j for j in c_joints)
    low = z_carrier - mech.input_deg  # the carrier's bottom at the end
    knob_z = low - GAP_MM - KNOB_H_MM
    knob = prisms.circle(screw, KNOB_D_MM / 2, 96).difference(_hexagon(screw, NUT_FLATS_MM))
    parts.append(prisms.placed_part("knob", "knob", knob, KNOB_H_MM, knob_z))
    table = knob_z - 10.0
    for n, g in enumerate(guides, 1):
        foot = prisms.circle(g, FOOT_D_MM / 2, 64).difference(prisms.circle(g, GUIDE_D_MM / 2 + comp, 64))
        parts.append(prisms.placed_part(f"foot-{n}", "leg", foot, FOOT_H_MM, table))
    # hardware
    guide_len = -stack.plate_t - table + stack.plate_t
    screw_len = -table + 10.0
    hw, rod_len = [], {}
    for rod, a in sorted(axes.items()):
        straight, lean = a[1, 2] - a[0, 2], float(np.linalg.norm(a[2] - a[1]))
        angle = math.degrees(math.atan2(np.hypot(*(a[2, :2] - a[1, :2])), a[2, 2] - a[1, 2]))
        total = straight + lean + TOP_MM
        rod_len[rod] = total
        hw.append((f"bent steel rod (rod {rod})", 1, f"⌀{2 * stack.rod_r:g} mm: {straight:.1f} mm straight, bent "
                   f"{angle:.1f}° for {lean:.1f} mm, bent back {angle:.1f}° for {TOP_MM:g} mm ({total:.1f} mm in all)"))
    for r in stationary:
        rod_len[r] = float(mech.straight_mm + mech.lean_mm + TOP_MM)
        hw.append((f"steel rod (stationary rod {r})", 1, f"⌀{2 * stack.rod_r:g} mm × {rod_len[r]:.0f} mm"))
    hw.append(("guide rod", len(guides), f"⌀{GUIDE_D_MM:g} mm steel × {math.ceil(guide_len / 5) * 5:g} mm"))
    hw.append(("M8 threaded rod", 1, f"{math.ceil(screw_len / 5) * 5:g} mm (the lead screw, 1.25 mm a turn)"))
    hw.append(("M8 nut", 4, "two lock the screw in the deck, one in the carrier's trap, one in the knob"))
    turns = mech.input_deg / 1.25
    notes = (f"lower the carrier {mech.input_deg:.1f} mm ({turns:.0f} turns of the knob) while the ends are pulled: "
             f"the first {mech.straight_mm:.1f} mm take the straight sections through the deck, the last "
             f"{mech.lean_mm:.1f} mm the leans, which move every rod's crossing from loose to tight",)
    return parts, joints, outline, hw, rod_len, notes, seat_notes, seat_report
