"""The sliding cam's certificate (:mod:`pipeline.geom.mechanism.slide`), run by
:func:`pipeline.geom.mechanism.check.kinematic_report` for the drive stage and for verify:
pressure angles, slots apart, arms apart, guides inside their paths, columns and legs
outside the sweep, the pinion in mesh."""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.mechanism import kinematics as kin
from pipeline.geom.mechanism.slide import (GUIDE_R_MM, PINION_MODULE_MM, STAND_PREFIX, frame_of, guide_paths, pitch_radius, plate_polygon,
                                  plate_rects, rack_rect, slot_line, slot_need, slot_regions, sweep_polygon, travel_mm)


def pressure_deg(mech, s, th, sv) -> float:
    """Worst pressure angle of slider ``s`` while it moves (degrees)."""
    moving = th < s.finish_deg
    if not np.any(moving):
        return 0.0
    d = travel_mm(mech, th)
    ds = np.gradient(sv, d)
    tangent = ds[:, None] * np.asarray(s.u)[None, :] - np.asarray(mech.slide)[None, :]
    return float(kin.pressure_angle_deg(kin.normal_of(tangent)[moving], s.u).max())


def plate_report(mech, stack, th, table, fixed=()) -> dict:
    """The sliding plate's own checks: slots apart (``slot_gap_mm``, ``slot_clash``),
    guide columns inside their slots' clear path, the mount's columns and legs outside
    the sweep (``sweep_gap_mm``), and the pinion in mesh over the whole travel
    (``mesh_margin_mm``: least distance from the pinion to the rack's ends, ≥ 0)."""
    from scipy.spatial import cKDTree

    lines = {s.index: slot_line(mech, s, th, table[s.index][1]) for s in mech.sliders}
    best, who = math.inf, None
    sl = list(mech.sliders)
    for i, a in enumerate(sl):
        tree = cKDTree(lines[a.index])
        for b in sl[i + 1:]:
            d = float(tree.query(lines[b.index])[0].min()) - slot_need(a, b, stack)
            if d < best:
                best, who = d, f"of sliders {a.index} and {b.index}"
    rects = plate_rects(mech, stack, th, table)
    out = {"slot_margin_mm": best, "slot_clash": who,
           "plate_mm": (rects[-1][1] - rects[0][0], max(r[3] for r in rects) - min(r[2] for r in rects))}
    from shapely.geometry import LineString, Point

    sweep = sweep_polygon(mech, rects)
    plate = plate_polygon(rects, mech.slide)
    slots = [r for _, r in slot_regions(mech, stack, th, table)]
    sweep_gap, guide_gap = math.inf, math.inf
    for name, p, r in fixed:
        if name.startswith(STAND_PREFIX):
            continue  # under the plate, which rests on it
        if name.startswith("guide"):
            a, b = guide_paths(mech, p)
            path = LineString([tuple(a), tuple(b)])
            inside = plate.exterior.distance(path) - (GUIDE_R_MM + stack.clearance / 2 + stack.wall)
            if not plate.contains(path):
                inside = -1.0
            off = min(sl_.distance(path) for sl_ in slots) - (GUIDE_R_MM + stack.clearance / 2 + stack.wall)
            guide_gap = min(guide_gap, inside, off)
        else:
            sweep_gap = min(sweep_gap, sweep.distance(Point(p)) - r - stack.clearance)
    e1, e2 = frame_of(mech.slide)
    shaft = np.asarray(mech.shafts[0])
    ra = pitch_radius() + PINION_MODULE_MM
    t = float(travel_mm(mech, np.array([mech.input_deg]))[0])
    b = float(shaft @ e2)
    rect, side = rack_rect(mech, rects)
    mesh = min(b - t - ra - rect[2], rect[3] - (b + ra))
    edge = rect[1] if side > 0 else rect[0]
    centre_error = abs(abs(float(shaft @ e1) - edge) - pitch_radius())
    out.update(sweep_gap_mm=sweep_gap, guide_margin_mm=guide_gap, mesh_margin_mm=mesh,
               centre_distance_error_mm=centre_error, travel_mm=t)
    return out


def certificate(mech, stack, th, table, fixed):
    """The sliding plate's failures (:func:`plate_report`) as sentences, and its
    measures for the report."""
    rep = plate_report(mech, stack, th, table, fixed)
    out = []
    if rep["slot_margin_mm"] < 0.0:
        out.append(f"cam slots {rep['slot_clash']} leave {rep['slot_margin_mm']:.2f} mm too little between them")
    if fixed and rep["guide_margin_mm"] < 0.0:
        out.append(f"a guide column's path through the cam plate comes {-rep['guide_margin_mm']:.2f} mm too close "
                   "to a slot or the plate's edge")
    if fixed and rep["sweep_gap_mm"] < 0.0:
        out.append(f"a column or leg stands {-rep['sweep_gap_mm']:.2f} mm inside the cam plate's sweep")
    if rep["mesh_margin_mm"] < 0.0:
        out.append(f"the pinion runs {-rep['mesh_margin_mm']:.2f} mm off the end of the rack")
    if rep["centre_distance_error_mm"] > 1e-6:
        out.append(f"the pinion stands {rep['centre_distance_error_mm']:.4f} mm off its pitch distance from the rack")
    keep = ("slot_margin_mm", "guide_margin_mm", "sweep_gap_mm", "mesh_margin_mm", "travel_mm")
    return out, {"cam_" + k: float(rep[k]) for k in keep if math.isfinite(rep[k])}


def arm_gaps(mech, stack, table):
    """[(gap per step, what)]: every two arms (capsules of the carriage's radius from rod
    to pin) less their widths; pairs of two collars are left to the carriages' check."""
    from pipeline.geom.mechanism.check import _seg_seg

    out, sl = [], list(mech.sliders)
    for k, s in enumerate(sl):
        a = table[s.index][1]
        for o in sl[k + 1:]:
            if s.arm_mm or o.arm_mm:
                b = table[o.index][1]
                gap = _seg_seg(a, a + s.arm_mm * np.asarray(s.u)[None, :], b, b + o.arm_mm * np.asarray(o.u)[None, :])
                out.append((gap - 2 * stack.carriage_r, f"the arms of sliders {s.index} and {o.index}"))
    return out


def arm_outlines(mech, stack, table):
    """The arms as moving outlines (name, (rod path, pin path), radius) for the fixed
    parts' clearance (:func:`pipeline.geom.mechanism.check.moving_outlines`)."""
    out = []
    for s in mech.sliders:
        if s.arm_mm:
            x = table[s.index][1]
            out.append((f"the arm of slider {s.index}", (x, x + s.arm_mm * np.asarray(s.u)[None, :]), stack.carriage_r))
    return out
