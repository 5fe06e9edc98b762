"""Stage ``drive``: the tightening fixture's hardware (thesis §4.3.2–§4.3.4, DESIGN §1).

Takes the layout's tracks, groups and taut string, and gives the mechanism that moves
every slider from its loose to its tight position from one motor, with its printed
parts and bought hardware. ``fixture.drive`` picks the mechanism; ``auto`` tries, in
order of simplicity, and keeps the first that passes every check:

1. **passive** — sliders pulled by the string to the closed ends of their slots (the
   end stops). Certified only when, at every step of the layout's motion, the string's
   pull along each track (capstan tension at its contacts, from ``end_tension_n``)
   beats the slider's friction (``slider_friction_mu``) by ``PASSIVE_MARGIN``, and the
   layout has one tightening group (passive sliders keep no order).
2. **linkage** — a crank–slider per slider, all ending at their folded dead centres at
   the end of the input; on one shaft (:mod:`pipeline.geom.mechanism.synthesis`), or each on its
   own shaft and level, the shafts belted 1:1 (:mod:`pipeline.drive.stacking`); one
   group only.
3. **cam** — a slotted plate per shaft, with dwells for the earlier groups; shafts
   turned together by a timing belt when one plate cannot hold every slot.

Every candidate is simulated by :func:`pipeline.geom.mechanism.check.kinematic_report`. The one
kept is then followed by the taut string at its own schedule (the rope never
lengthens, the signed Gauss code holds; :mod:`pipeline.drive.forces`),
which also gives the pull length against the input angle and the motor's torque.

Returns a :class:`~pipeline.artifacts.Drive`; ``mechanism == "none"`` when the layout
has no moving rods (the string's ends are pulled) or no mechanism passes (the reasons
say why, and the build says so).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from pipeline.artifacts import Drive, DriveCheck
from pipeline.drive import mounts, parts as pp, powered, prisms
from pipeline.drive.forces import follow, passive_certificate, torque
from pipeline.drive.hardware import hardware as bought
from pipeline.drive.mounts import SCREEN_DEG
from pipeline.geom.mechanism import check as ck, slide, synthesis as sy, tilted as tilted_model

MAX_LAYER_ORDERS = 120
PLATE_MARGINS_MM = (15.0, 12.0, 10.0)  # the plate's margin around rods, shafts, columns and legs


def drive(layout, arrangement, rods, diagram, material, fixture, tolerance, printer, candidates) -> Drive:
    """The drive of one candidate (module docstring).

    Parameters
    ----------
    layout : Layout
        Tracks (loose → tight), groups, shared sliders, loose taut string.
    arrangement : Arrangement
        Its rods must stand ``rods_straight_above_mm`` straight; its variant says
        whether an arrangement block sits over the rods.
    rods : RodSet
        The disc radius the taut string is followed with.
    diagram : Diagram
        For the cell test (the signed Gauss code certificate).
    material, fixture, tolerance, printer : parameter groups
        ``fixture.drive``, ``drive_shaft``, ``base_thickness_mm``, ``slider_carriage_mm``,
        ``slider_height_mm``, ``crank_pin_diameter_mm``, ``end_tension_n``,
        ``slider_friction_mu``, ``rod_height_mm``; ``printer.bed_mm``.
    candidates : tuple of Candidate
        The layout's candidate (its variant and channel) names the mechanisms to try, in
        order (:mod:`pipeline.candidates`).
    """
    if fixture.tightening == "none" or not layout.tracks:
        return Drive.none("no moving rods: the string's ends are pulled (no tightening hardware)")
    stack = ck.stack_of(fixture, tolerance, printer)
    sliders = sy.sliders_of(layout)
    stationary = {r.id: tuple(r.tight) for r in layout.rods if all(r.id not in s.rods for s in sliders)}
    bed = sorted(float(b) for b in printer.bed_mm[:2])
    kinds = next((c.drives for c in candidates if c.arrangement == (layout.variant, float(layout.channel_mm))), None)
    if kinds is None:  # the layout plans only listed candidates: a bug, said as one
        raise RuntimeError(f"the layout's {layout.variant} {layout.channel_mm:g} mm is not among the candidates")
    reasons, memo = [], {}
    for kind in kinds:
        mech, note, extra = _try(kind, sliders, stack, stationary, bed, layout, rods, diagram, material, fixture,
                                 memo, arrangement)
        if mech is None:
            reasons.append((kind, False, note))
            continue
        report, fixed, schedule, forces = extra
        fixed, why = _with_powered_rods(mech, stack, stationary, fixed, layout, bed)
        if why:
            reasons.append((kind, False, f"{note}, but {why}"))
            continue
        try:
            return _assemble(mech, report, fixed, schedule, forces, reasons + [(kind, True, note)], stack,
                             stationary, layout, arrangement, fixture, material, bed)
        except ValueError as exc:  # its parts cannot be made (no tiling of the plate)
            reasons.append((kind, False, f"{note}, but {exc}"))
    return Drive.none("no mechanism passes: " + "; ".join(f"{k}: {n}" for k, _, n in reasons), reasons=reasons)


def _with_powered_rods(mech, stack, stationary, fixed, layout, bed):
    """``fixed`` with the powered rods' motor brackets (:mod:`pipeline.drive.powered`),
    and why they do not fit (None when they do): re-checked against every moving part."""
    seats, _ = powered.seats(layout, stationary)
    if not seats or mech.kind == "tilted":
        return fixed, None
    fixed = tuple(fixed) + tuple(powered.fixed_items(seats))
    why = powered.clash(fixed, mech, stack)
    if why is None:
        report = ck.kinematic_report(mech, stack, stationary, fixed=fixed, bed=bed, screen=True)
        why = report["failures"][0] if report["failures"] else None
    return fixed, why


def _try(kind, sliders, stack, stationary, bed, layout, rods, diagram, material, fixture, memo, arrangement=None):
    """(mechanism, note, (report, fixed, schedule, forces)) for the first candidate of
    ``kind`` that passes, or (None, why not, None)."""
    from pipeline.errors import KnotError

    if kind == "tilted":
        from pipeline.drive import tilted

        mech, why = tilted.design(sliders, stack, arrangement, material)
        if mech is None:
            return None, why, None
        fixed = tilted.fixed_parts(mech, stack, stationary)
        if fixed is None:
            return None, "no room for the lead screw and the guides clear of the rods", None
        report = tilted_model.report(mech, stack, fixed)  # the certificate verify re-runs
        if report["failures"]:
            return None, report["failures"][0], None
        try:
            schedule, forces = follow(mech, layout, rods, diagram, material)
        except KnotError as exc:
            return None, exc.what, None
        note = (f"least axis gap {report['clearance_mm'] + 2 * stack.rod_r:.2f} mm (Theorem 2), steepest lean "
                f"{report['pressure_deg']:.1f}°")
        return mech, note, (report, fixed, schedule, forces)
    if kind == "passive":
        if len({s.finish_t for s in sliders}) > 1:
            return None, f"{len({s.finish_t for s in sliders})} tightening groups need an order passive sliders cannot keep", None
        mech = sy.passive_candidate(sliders)
        report = ck.kinematic_report(mech, stack, stationary)
        if report["failures"]:
            return None, report["failures"][0], None
        try:
            schedule, forces = follow(mech, layout, rods, diagram, material, memo)
        except KnotError as exc:
            return None, exc.what, None
        ok, why = passive_certificate(mech, forces, fixture, stack)
        if not ok:
            return None, why, None
        return mech, why, (report, (), schedule, forces)
    if kind == "linkage":
        candidates = sy.linkage_candidates(sliders, stack.arm_mm)
        from pipeline.drive.stacking import stacked_linkage

        stacked, why_not = stacked_linkage(sliders, stack)
        candidates = candidates + ([stacked] if stacked is not None else [])
        if not candidates:
            groups = len({s.finish_t for s in sliders})
            if groups > 1:
                return None, f"{groups} tightening groups: a crank–slider cannot dwell", None
            one = ("tracks run at each other" if sy.opposite_pairs(sliders)
                   else "no shaft position keeps every pressure angle within 50°")
            return None, f"one shaft: {one}; a shaft per slider: {why_not}", None
    else:  # turning plates first; a plate that slides when every turning one fails
        candidates = itertools.chain(sy.cam_candidates(sliders, layout.unit_centres), slide.candidates(sliders, stack))
    last = "no candidate"
    for mech in candidates:
        if kind == "linkage" and not ck.is_stacked(mech):
            mech, report = _layer_order(mech, stack, stationary)
        elif kind == "linkage":
            report = ck.kinematic_report(mech, stack, stationary, screen=True)
        else:
            report = ck.kinematic_report(mech, stack, stationary, bed=bed, screen=True)
        if report["failures"]:
            last = report["failures"][0]
            continue
        fixed = mounts.fixed_parts(mech, stack, stationary, layout)
        if fixed is None:
            last = "no place for the motor mount's columns clear of the moving parts"
            continue
        report = ck.kinematic_report(mech, stack, stationary, fixed=fixed, bed=bed, screen=True)
        if report["failures"]:
            last = report["failures"][0]
            continue
        try:
            schedule, forces = follow(mech, layout, rods, diagram, material, memo)
        except KnotError as exc:
            last = exc.what
            continue
        note = (f"worst pressure angle {report['pressure_deg']:.1f}°, end error {report['end_error_mm']:.4f} mm, "
                f"least clearance {report['clearance_mm']:.2f} mm")
        return mech, note, (report, fixed, schedule, forces)
    return None, last, None


def _layer_order(mech, stack, stationary):
    """The coupler layers: the first order (by the shaft's angle to each slider, then
    permutations) in which nothing touches; the last report when none is clear."""
    from dataclasses import replace

    shaft = np.mean(np.asarray(mech.shafts), axis=0)
    by_angle = sorted(mech.sliders, key=lambda s: math.atan2(s.tight[1] - shaft[1], s.tight[0] - shaft[0]))
    orders = itertools.islice(itertools.permutations(range(len(by_angle))), MAX_LAYER_ORDERS)
    best = None
    for order in orders:
        layer = {s.index: order[k] for k, s in enumerate(by_angle)}
        m = replace(mech, sliders=tuple(replace(s, layer=layer[s.index]) for s in mech.sliders))
        report = ck.kinematic_report(m, stack, stationary, step_deg=SCREEN_DEG)
        if not report["failures"]:
            report = ck.kinematic_report(m, stack, stationary)
            if not report["failures"]:
                return m, report
        if best is None or report["clearance_mm"] > best[1]["clearance_mm"]:
            best = (m, report)
    return best


def _assemble(mech, report, fixed, schedule, forces, reasons, stack, stationary, layout, arrangement, fixture,
              material, bed):
    if mech.kind == "tilted":
        return _assemble_tilted(mech, report, fixed, schedule, forces, reasons, stack, stationary, arrangement,
                                fixture, bed)
    from shapely.ops import unary_union

    seats = powered.seats_in(fixed)
    parts, notes = powered.parts(seats, stack), powered.notes(seats) + powered.seats(layout, stationary)[1]
    holes = _plate_holes(mech, stack, stationary, fixed, seats)
    keep_out = unary_union(holes)
    points = [np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u) for s in mech.sliders]
    points += [np.asarray(s.tight) for s in mech.sliders] + [np.asarray(p) for p in stationary.values()]
    points += [np.asarray(p) for _, p, _ in fixed] + [np.asarray(o) for o in mech.shafts]
    seat = None
    if arrangement.variant == "six-piece":  # the block's spacers stand on the plate, clear of the carriages
        from pipeline.drive import seat as st_

        carriages = [pp.carriage_region(s, stack, np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u), 0.0)
                     for s in mech.sliders]
        within = pp.plate_region(points, PLATE_MARGINS_MM[-1])
        squares = st_.spacers(arrangement, unary_union([keep_out] + carriages), stack.wall, within)
        seat_h = st_.seat_height(arrangement, stack.carriage_h, stack.clearance)
        seat = (squares, seat_h, st_.drop_clearance(arrangement, seat_h, stack.carriage_h))
        report = dict(report, seat_mm=seat_h, seat_drop_clearance_mm=seat[2])

    for margin in PLATE_MARGINS_MM:  # the widest margin whose plate can be tiled
        outline = pp.plate_region(points, margin)
        try:
            plate_parts, joints = pp.base_plate_parts(outline, holes, keep_out, bed, stack)
            break
        except ValueError:
            if margin == PLATE_MARGINS_MM[-1]:
                raise
    parts += plate_parts + pp.slider_parts(mech, stack)
    more, joints, mount_top, how = _mechanism_parts(mech, stack, fixture, fixed, bed, joints)
    parts, notes = parts + more, notes + how
    if mech.kind != "passive":
        for n, (group, cols) in enumerate(mounts.mount_parts_groups(mech, fixed, stack)):
            name = "motor-mount" if n == 0 else f"shaft-mount-{n + 1}"
            parts.append(pp.mount_parts([mech.shafts[k] for k in group], cols, mount_top, stack, name, motor=n == 0))
    legs = [p for name, p, _ in fixed if name.startswith("leg")]
    if not legs:  # passive: legs at the plate's corners
        corners = np.asarray(outline.minimum_rotated_rectangle.exterior.coords)[:4]
        centre = np.asarray(outline.centroid.coords[0])
        legs = [tuple(c + (centre - c) / np.hypot(*(centre - c)) * 25.0) for c in corners]
    parts += pp.leg_parts(legs, -stack.plate_t - mounts.table_z(mech, stack, mount_top), stack)

    height = float(fixture.rod_height_mm)
    rod_len = _rod_lengths(mech, stack, stationary, seats, height)
    need = float(arrangement.rods_straight_above_mm or 0.0)
    if arrangement.variant == "six-piece" and need > height:
        notes.append(f"the six-piece fixture needs {need:.1f} mm of straight rod; rod_height_mm is {height:g} mm")
    pull = schedule[0][1] - schedule[-1][1]
    tq, at = torque(mech, forces, stack, fixture) if mech.kind != "passive" else (0.0, 0.0)
    hardware = bought(mech, rod_len, stack, fixture, tq, schedule, fixed, mount_top - stack.disc_t) + \
        powered.hardware(seats, stack)
    kin_rows = []
    for theta in np.arange(0.0, (mech.input_deg or 180.0) + 1e-9, 10.0):
        row = [round(float(theta), 3)]
        for s in mech.sliders:
            row.append(round(float(sy.slider_s_at(mech, s, np.array([theta]))[0]), 4))
        kin_rows.append(tuple(row))
    seat_notes = _seat_notes(seat, arrangement, float(fixture.rod_height_mm)) if seat is not None else []
    if seat is not None:
        parts += _spacer_parts(seat, stack)
        for r in rod_len:  # the rods stand straight up to the seat, the block and the top halves' lift
            rod_len[r] = max(rod_len[r], rod_len[r] - height + _straight_needed(seat, arrangement))
    return Drive(mechanism=mech.kind, reasons=tuple(reasons), mech=mech, stack=stack, report=DriveCheck.of(report),
                 fixed=tuple(fixed), schedule=tuple(schedule), pull_length_mm=float(pull), torque_nm=float(tq),
                 torque_at_deg=float(at), parts=tuple(parts), joints=tuple(joints), hardware=tuple(hardware),
                 kinematics=tuple(kin_rows), rod_length_mm=tuple(sorted(rod_len.items())), seat_notes=tuple(seat_notes),
                 stationary=tuple(sorted(stationary.items())), plate_outline=tuple(map(tuple, np.asarray(
                     outline.exterior.coords).round(4).tolist())), notes=tuple(notes + seat_notes))


def _plate_holes(mech, stack, stationary, fixed, seats) -> list:
    """The base plate's holes: a slot per track, a press fit per stationary rod (a
    bearing's seat and its bracket's screws for a powered one), an M3 hole per column
    and leg, and room for a sliding cam's motor shaft."""
    holes = [r for _, r in pp.slot_regions(mech, stack)]
    spun = {r for r, _ in seats}
    holes += [prisms.circle(p, stack.rod_r + stack.hole_comp / 2, 128) for r, p in stationary.items() if r not in spun]
    holes += [prisms.circle(p, (pp.M3_CLEAR_MM + stack.hole_comp) / 2, 24) for name, p, _ in fixed
              if not name.startswith((powered.FIXED_PREFIX, slide.STAND_PREFIX))]
    holes += powered.plate_holes(seats, stack)
    if mech.slide:  # the motor's shaft reaches up past the pinion
        holes += [prisms.circle(mech.shafts[0], pp.D_SHAFT_MM / 2 + 1.5, 32)]
    return holes


def _rod_lengths(mech, stack, stationary, seats, height: float) -> dict:
    """Rod id → length (mm): ``height`` above the plate, through carriage and plate, down
    to its layer: a linkage's (a sliding cam's) rod ends in its arm under the plate, a
    cam's rides in the cam slot; a stationary rod ends at the plate's underside, a
    powered one in its motor's coupler."""
    rod_len = {}
    for s in mech.sliders:
        if mech.kind in ("linkage", "cam") and s.arm_mm:
            bottom = -stack.plate_t - stack.collar_h
        elif mech.kind == "linkage":  # no arm: the rod's end is the coupler's pin
            top = stack.level_top(s.layer) if ck.is_stacked(mech) else stack.layer_top(s.layer)
            bottom = top - stack.link_t
        else:
            bottom = stack.layer_top(0) - stack.link_t
        for r in s.rods:
            rod_len[r] = height + (0.0 - bottom)
    spun = {r for r, _ in seats}
    for r in stationary:
        rod_len[r] = height + stack.plate_t + (powered.COUPLER_MM[1] / 2 if r in spun else 0.0)
    return rod_len


def _mechanism_parts(mech, stack, fixture, fixed, bed, plate_joints):
    """What moves the sliders, printed: couplers and cranks, or cam plates (a sliding
    one with its pinion and guide columns); with every tile joint (plate, kind, at, tabs)
    and the mount's top (z mm), under the lowest moving layer, and notes on assembly."""
    th = ck.thetas(mech)
    table = ck.motion_table(mech, th)
    parts, notes, joints = [], [], tuple(("base-plate",) + j for j in plate_joints)
    mount_top = mounts.mount_top(mech, stack)
    if mech.kind == "linkage":
        parts += pp.linkage_parts(mech, stack, fixture.drive_shaft)
    elif mech.slide:
        from pipeline.drive import slide_parts as sp

        cams, cam_joints = sp.plate_parts(mech, stack, fixed, th, table, bed)
        parts += cams + [sp.pinion_part(mech, stack, fixture.drive_shaft)] + \
            sp.guide_parts(fixed, stack, mounts.table_z(mech, stack, mount_top))
        joints += tuple(cam_joints)
        notes += sp.assembly_notes(mech, stack, fixed, len(cams))
    elif mech.kind == "cam":
        cams, cam_joints = pp.cam_parts(mech, stack, fixture.drive_shaft, th, table, bed)
        parts += cams
        joints += tuple(cam_joints)
    return parts, joints, mount_top, notes


def _assemble_tilted(mech, report, fixed, schedule, forces, reasons, stack, stationary, arrangement, fixture, bed):
    """The tilted fixture's Drive (:mod:`pipeline.drive.tilted`)."""
    from pipeline.drive import tilted

    parts, joints, outline, hardware, rod_len, notes, seat_notes, seat = tilted.parts_and_hardware(
        mech, stack, stationary, fixed, bed, PLATE_MARGINS_MM, arrangement)
    report = dict(report, **seat)
    tension = float(fixture.end_tension_n)
    pull = schedule[0][1] - schedule[-1][1]
    hardware = tuple(hardware) + (("weight (or constant-force spring)", 2, f"{tension / 9.81 * 1000:.0f} g "
                                   f"({tension:g} N) on each string end; pull length {pull:.1f} mm in all"),)
    notes = list(notes) + list(seat_notes)
    rows = []
    for d in np.linspace(0.0, mech.input_deg, 19):
        rows.append(tuple([round(float(d), 3)] + [round(float(sy.slider_s_at(mech, s, np.array([d]))[0]), 4)
                                                   for s in mech.sliders]))
    return Drive(mechanism="tilted", reasons=tuple(reasons), mech=mech, stack=stack, report=DriveCheck.of(report),
                 fixed=tuple(fixed), schedule=tuple(schedule), pull_length_mm=float(pull), torque_nm=0.0,
                 torque_at_deg=0.0, parts=tuple(parts), joints=tuple(joints), hardware=hardware,
                 kinematics=tuple(rows), rod_length_mm=tuple(sorted(rod_len.items())),
                 stationary=tuple(sorted(stationary.items())), plate_outline=tuple(map(tuple, np.asarray(
                     outline.exterior.coords).round(4).tolist())), notes=tuple(notes), seat_notes=tuple(seat_notes))


def _straight_needed(seat, arrangement) -> float:
    """How far above the plate the rods must stand straight under a seated block."""
    return seat[1] + float(arrangement.block_mm[2]) + float(arrangement.rods_straight_above_mm)


def _spacer_parts(seat, stack):
    squares, height, _ = seat
    return [prisms.placed_part(f"spacer-{k + 1}", "spacer", q, height, 0.0) for k, q in enumerate(squares)]


def _seat_notes(seat, arrangement, rod_height):
    squares, height, clear = seat
    need = _straight_needed(seat, arrangement)
    out = [f"the six-piece block sits on {len(squares)} spacers {height:.1f} mm tall; take them out first, then the "
           f"bottom halves drop {float(arrangement.free_below_mm) - 1.0:.1f} mm and end {clear:.1f} mm above the "
           "carriages"]
    if need > rod_height:
        out.append(f"the rods must stand straight {need:.1f} mm above the plate (rod_height_mm is {rod_height:g}): "
                   "the rods listed are that much longer")
    return out
