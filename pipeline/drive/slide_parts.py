"""The sliding cam's printed parts (:mod:`pipeline.geom.mechanism.slide`), in print pose, mm.

* **cam plate** — the plate's rectangles at θ = 0 with the pin slots and the guide
  slots cut through and a rack along the pinion's edge; tiled in the plate's own axes
  (its travel along the print's y), so every tile joint runs parallel to the travel
  between two clusters of slots and never crosses one.
* **rack** — straight-sided teeth (the involute rack) of module ``PINION_MODULE_MM`` and
  20° flanks on the plate's edge: addendum one module out of the pitch line, dedendum
  1.25 modules in, each flank thinned by ``BACKLASH_MM``.
* **pinion** — an involute spur gear of ``PINION_TEETH`` teeth on the motor's shaft,
  in the plate's band; at θ = 0 a tooth points into the rack's space there.
* **guide column** — a column from the base plate's underside through a guide slot,
  with a flange the plate rests on (printed flange down), or on a stand down to the
  table where the motor's mount leaves room: the base plate's legs stand outside the
  plate's sweep, the stands carry it between them.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.artifacts import Part
from pipeline.drive import parts as pp
from pipeline.drive import prisms
from pipeline.geom.mechanism import slide as sl
from pipeline.geom.grid import snap_region


def _back(part: Part, m) -> Part:
    """``part`` (placed in the plate's frame) with its assembly transform turned back to
    the world frame."""
    from dataclasses import replace

    e1, e2 = sl.frame_of(m)
    rot = np.eye(4)
    rot[:2, 0], rot[:2, 1] = e1, e2  # plate frame → world: columns are the plate's axes in the world
    move = rot @ np.asarray(part.assembly_transform, dtype=np.float64)
    return replace(part, assembly_transform=tuple(tuple(round(float(x), 9) for x in row) for row in move))


def rack_teeth(edge: float, side: int, b0: float, b1: float):
    """The rack's teeth along the line e1 = ``edge`` (plate frame, x = e1), from e2 =
    ``b0`` to ``b1``: (band cut from the plate, teeth added), shapely regions. A tooth
    space is centred on e2 = 0 mod the pitch (the pinion is placed to suit)."""
    from shapely.geometry import Polygon, box
    from shapely.ops import unary_union

    mod = sl.PINION_MODULE_MM
    pitch = math.pi * mod
    ha, hf = mod, 1.25 * mod
    tan_a = math.tan(math.radians(sl.PRESSURE_ANGLE_GEAR_DEG))
    half = pitch / 4.0 - sl.BACKLASH_MM / 2.0  # half a tooth at the pitch line

    def width(h):  # half-width at height h outward from the pitch line
        return half - h * tan_a

    teeth = []
    first = math.ceil((b0 + pitch) / pitch - 0.5)
    k = first
    while (k + 0.5) * pitch + pitch <= b1:
        c = (k + 0.5) * pitch  # tooth centres half a pitch off the spaces at multiples of the pitch
        pts = [(edge - side * hf, c - width(-hf)), (edge + side * ha, c - width(ha)),
               (edge + side * ha, c + width(ha)), (edge - side * hf, c + width(-hf))]
        teeth.append(Polygon(pts).buffer(0))
        k += 1
    lo, hi = sorted((edge, edge - side * hf))
    band = box(lo, b0, hi, b1)
    return band, unary_union(teeth)


def plate_parts(mech, stack, fixed, th, table, bed):
    """The cam plate's tiles (module docstring): (parts, joints as (plate, kind, position
    mm in the plate's frame, tab centres))."""
    from shapely.ops import unary_union

    rects = sl.plate_rects(mech, stack, th, table)
    outline = sl.plate_outline(rects)  # made in the plate's axes: the rack's edge is the outline's exactly
    rect, side = sl.rack_rect(mech, rects)
    band, teeth = rack_teeth(rect[1] if side > 0 else rect[0], side, rect[2] + 2.0, rect[3] - 2.0)
    outline = snap_region(outline.difference(band).union(snap_region(teeth)))
    slots = [sl.to_plate(r, mech.slide) for _, r in sl.slot_regions(mech, stack, th, table)]
    guides = [sl.to_plate(sl.guide_slot(mech, p, stack), mech.slide) for name, p, _ in fixed
              if name.startswith("guide")]
    holes = slots + guides
    keep_out = unary_union(holes + [band.buffer(sl.PINION_MODULE_MM * 2)])
    z = stack.layer_top(0) - stack.link_t
    tiles, joints = pp.base_plate_parts(outline, holes, keep_out, bed, stack, name="cam-plate", role="cam-plate",
                                        thickness=stack.link_t, z=z)
    return [_back(t, mech.slide) for t in tiles], [("cam-plate",) + j for j in joints]


def involute_gear(teeth: int, module: float, pressure_deg: float, samples: int = 8):
    """An involute spur gear's outline about the origin (plate-frame mm), a tooth centred
    on +x: the flank ρ(φ) from the base (or root) circle to the tip, radial below the
    base circle."""
    from shapely.geometry import Polygon

    r = module * teeth / 2.0
    rb = r * math.cos(math.radians(pressure_deg))
    ra, rf = r + module, r - 1.25 * module
    alpha = math.radians(pressure_deg)

    def inv(a):
        return math.tan(a) - a

    half = math.pi / (2 * teeth) + inv(alpha)  # polar half-angle of the tooth at the base circle
    radii = np.linspace(max(rb, rf), ra, samples)
    flank = [(float(rho), half - inv(math.acos(min(1.0, rb / rho)))) for rho in radii]
    pts = []
    step = 2 * math.pi / teeth
    for k in range(teeth):
        c = k * step
        tooth = [(rf, c - half)] + [(rho, c - a) for rho, a in flank] + [(rho, c + a) for rho, a in flank[::-1]] + \
            [(rf, c + half)]
        pts += [(rho * math.cos(a), rho * math.sin(a)) for rho, a in tooth]
    return Polygon(pts).buffer(0)


def pinion_part(mech, stack, shaft_kind: str) -> Part:
    """The pinion on the motor's shaft, a tooth pointing at the rack's space at θ = 0."""
    from shapely import affinity

    rects = sl.plate_rects(mech, stack, *_fine(mech))
    _, side = sl.rack_rect(mech, rects)
    e1, _ = sl.frame_of(mech.slide)
    towards = -side * e1
    gear = involute_gear(sl.PINION_TEETH, sl.PINION_MODULE_MM, sl.PRESSURE_ANGLE_GEAR_DEG)
    gear = affinity.rotate(gear, math.degrees(math.atan2(towards[1], towards[0])), origin=(0.0, 0.0))
    centre = np.asarray(mech.shafts[0])
    gear = affinity.translate(gear, centre[0], centre[1]).difference(pp._hub(centre, shaft_kind, stack.hole_comp))
    return prisms.placed_part("pinion", "pinion", gear, stack.link_t, stack.layer_top(0) - stack.link_t)


def _fine(mech):
    from pipeline.geom.mechanism import check as ck

    th = ck.thetas(mech)
    return th, ck.motion_table(mech, th)


def guide_parts(fixed, stack, table_z: float):
    """Guide columns: a column from the base plate's underside through its guide slot, and
    under it what the plate rests on: a flange, printed under the column (flange down),
    or, where a stand stands under the guide (``stand under guide k`` in ``fixed``), a
    stand down to the table (``table_z``) that also carries the base plate mid-span;
    each with a pilot hole for the M3 screw from above."""


    plate_bottom = stack.layer_top(0) - stack.link_t
    height = -stack.plate_t - plate_bottom
    stands = {name.split()[-1] for name, _, _ in fixed if name.startswith(sl.STAND_PREFIX)}
    out = []
    for name, p, _ in fixed:
        if not name.startswith("guide"):
            continue
        c, n = np.asarray(p), name.split()[-1]
        pilot = prisms.circle(c, 1.25, 24)
        column = prisms.circle(c, sl.GUIDE_R_MM, 48).difference(pilot)
        if n in stands:
            out.append(prisms.placed_part(f"guide-{n}", "guide", column, height, plate_bottom))
            stand = prisms.circle(c, pp.LEG_D_MM / 2, 48).difference(pilot)
            out.append(prisms.placed_part(f"guide-stand-{n}", "leg", stand, plate_bottom - table_z, table_z))
            continue
        flange = prisms.circle(c, sl.GUIDE_FLANGE_R_MM, 64).difference(pilot)
        t = sl.GUIDE_FLANGE_T_MM
        out.append(prisms.footed_part(f"guide-{n}", "guide", flange, t, [column], height, plate_bottom - t))
    return out


def assembly_notes(mech, stack, fixed, tiles: int) -> list:
    """How the sliding cam goes together and runs (the sheet's drive section)."""
    travel = float(sl.travel_mm(mech, np.array([mech.input_deg]))[0])
    guides = sum(1 for name, _, _ in fixed if name.startswith("guide"))
    stands = sum(1 for name, _, _ in fixed if name.startswith(sl.STAND_PREFIX))
    rests = "their flanges" if not stands else (f"{stands} stands to the table" if stands == guides else
                                                  f"{stands} stands to the table and {guides - stands} flanges")
    sense = "counter-clockwise" if mech.sense >= 0 else "clockwise"
    armed = [s.index for s in mech.sliders if s.arm_mm]
    bare = [s.index for s in mech.sliders if not s.arm_mm]
    out = [f"the cam plate ({tiles} tile{'s' if tiles != 1 else ''}, glued at the dovetails) hangs under the base "
           f"plate on {guides} guide columns and rests on {rests}; the motor's {sl.PINION_TEETH}-tooth pinion "
           f"(module {sl.PINION_MODULE_MM:g}) meshes the rack on its edge and, turning {mech.input_deg:g}° "
           f"({mech.input_deg / 360.0:.2f} turns) {sense} seen from above, slides it {travel:.1f} mm"]
    if armed:
        out.append("press the cam pins into the arms of sliders " + ", ".join(map(str, armed))
                   + (f"; the rods of sliders {', '.join(map(str, bare))} ride in their slots themselves" if bare
                      else ""))
    out.append("with every slider at its loose end, set the plate where each pin drops into the start of its "
               "slot, then mesh the pinion; grease the flanges and the slots")
    return out
