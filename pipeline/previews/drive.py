"""``previews/drive.svg``: the mechanism in plan, animated, and its motion chart.

The plan shows the base plate's outline and tile joints, the slots, the stationary
rods, the shafts with their crank circles and the couplers at the start. The rods move
along their slots through the input's range (SMIL ``<animate>``, no script: any
browser plays it; a still renderer shows the start). Below, every slider's distance
from its tight position against the input angle, the group finish angles marked.
"""

from __future__ import annotations

import numpy as np

from pipeline.svg import STRAND_COLOURS, Frame, num
from pipeline.svg_notes import dimension

ANIMATION_SECONDS = 8.0
FIXED_KINDS = (("leg", "leg"), ("mount column", "motor mount column"), ("guide", "guide"),
               ("lead screw", "lead screw"), ("stand", "stand under a guide"),
               ("powered rod", "powered rod's motor bracket"))  # drive.fixed names → legend text


def _fixed_key(name: str) -> str:
    """The legend key of a fixed part by its name's leading words (``leg 2`` → ``fixed-leg``)."""
    for prefix, _ in FIXED_KINDS:
        if name.startswith(prefix):
            return "fixed-" + prefix.replace(" ", "-")
    return "fixed-other"


def _define(frame, colour) -> None:
    """Every legend entry the drive plan may use (only drawn ones are written)."""
    frame.define("plate", "base plate", ("rect", "#f2f2f2", "#888888"))
    frame.define("tile-joint", "plate tile joint", ("line", "#bbbbbb", 0.15, True))
    frame.define("stationary", "stationary rod", ("disc", "#555555", "#555555"))
    frame.define("track", "track (slot)", ("band", "#999999"))
    frame.define("tight", "rod's tight end", ("ring", colour, True))
    frame.define("rod", "moving rod, at the start", ("disc", colour, colour))
    frame.define("shaft", "shaft", ("disc", "#1f3b73", "#1f3b73"))
    frame.define("crank", "crank circle", ("ring", "#1f3b73", True))
    for prefix, text in FIXED_KINDS:
        frame.define("fixed-" + prefix.replace(" ", "-"), text, ("ring", "#7a7a7a", False))
    frame.define("fixed-other", "fixed part", ("ring", "#7a7a7a", False))
    frame.define("dimension", "dimension, mm", ("arrow", "#555555"))
    frame.define("cam-plate", "cam plate and its slots, moving", ("line", "#1f3b73", 0.3, False))
    frame.define("cam-sweep", "cam plate's sweep", ("line", "#9fb3d9", 0.3, True))


def _moving_rod(frame, start, path, r, colour):
    """A rod drawn at ``start`` (page units) that moves through ``path`` (SMIL)."""
    xs, ys = ";".join(num(p[0]) for p in path), ";".join(num(p[1]) for p in path)
    frame.items.append(
        f'<circle cx="{num(start[0])}" cy="{num(start[1])}" r="{num(r)}" fill="{colour}" data-key="rod">'
        f'<animate attributeName="cx" values="{xs}" dur="{num(ANIMATION_SECONDS)}s" repeatCount="indefinite"/>'
        f'<animate attributeName="cy" values="{ys}" dur="{num(ANIMATION_SECONDS)}s" repeatCount="indefinite"/>'
        f'</circle>')


def _plan(frame, drive, stroke, font) -> None:
    """The base plate, its tile joints, stationary rods, tracks, shafts and fixed parts (mm)."""
    mech = drive.mech
    outline = np.asarray(drive.plate_outline)
    xs, ys = outline[:, 0], outline[:, 1]
    frame.polyline(outline, "#888888", stroke, closed=True, fill="#f2f2f2", key="plate")
    for kind, c, *_ in (j[1:] for j in drive.joints if j[0] == "base-plate"):
        ends = [(c, ys.min()), (c, ys.max())] if kind == "x" else [(xs.min(), c), (xs.max(), c)]
        frame.polyline(ends, "#bbbbbb", stroke, dash=f"{num(font * 0.4)}", key="tile-joint")
    r = drive.stack.rod_r
    for _, p in drive.stationary:
        frame.circle(p, r, fill="#555555", key="stationary")
        frame.avoid_disc(p, r)
    for k, s in enumerate(mech.sliders):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        tight = np.asarray(s.tight)
        loose = tight + s.stroke_mm * np.asarray(s.u)
        frame.polyline([tight, loose], "#d0d0d0", 2 * r + drive.stack.clearance, key="track")
        frame.circle(tight, r, stroke=colour, width=stroke, dash=f"{num(stroke * 3)}", key="tight")
        for off in ((0.0, 0.0),) + tuple(s.offsets):  # a shared slider carries more than one rod
            o = np.asarray(off)
            path = [frame.xy(tight + o + row[k + 1] * np.asarray(s.u)) for row in drive.kinematics]
            _moving_rod(frame, frame.xy(loose + o), path, r, colour)
            frame.drawn.add("rod")
            frame.avoid_disc(loose + o, r)
    for k, shaft in enumerate(mech.shafts):
        frame.circle(shaft, 2.5, fill="#1f3b73", key="shaft")
        reach = max((s.crank_mm for s in mech.sliders if s.shaft == k), default=0.0)
        if reach:
            frame.circle(shaft, reach, stroke="#1f3b73", width=stroke * 0.6, dash=f"{num(stroke * 4)}", key="crank")
    for name, p, radius in drive.fixed:
        frame.circle(p, radius, stroke="#7a7a7a", width=stroke * 0.8, key=_fixed_key(name))
    if mech.slide:
        _sliding_plate(frame, drive, stroke, font)


def _sliding_plate(frame, drive, stroke, font) -> None:
    """A sliding cam (:mod:`pipeline.geom.mechanism.slide`): the plate's sweep, and the plate with
    its pin slots and guide slots at the start, moving through its travel (SMIL); the
    pinion's pitch circle."""
    from pipeline.geom.mechanism import check as ck
    from pipeline.geom.mechanism import slide as sl

    mech, st = drive.mech, drive.stack
    th = ck.thetas(mech)
    table = ck.motion_table(mech, th)
    rects = sl.plate_rects(mech, st, th, table)
    sweep = sl.sweep_polygon(mech, rects)
    for g in getattr(sweep, "geoms", [sweep]):
        frame.polyline(np.asarray(g.exterior.coords), "#9fb3d9", stroke, closed=True, dash=f"{num(font * 0.4)}",
                       key="cam-sweep")
    start = len(frame.items)
    plate = sl.plate_polygon(rects, mech.slide)
    frame.polyline(np.asarray(plate.exterior.coords), "#1f3b73", stroke, closed=True, key="cam-plate")
    for s in mech.sliders:
        frame.polyline(sl.slot_line(mech, s, th, table[s.index][1])[::4], "#1f3b73", stroke * 0.8)
    for name, p, _ in drive.fixed:
        if name.startswith("guide"):
            frame.polyline(sl.guide_paths(mech, p), "#1f3b73", stroke * 0.8)
    rows = np.array([row[0] for row in drive.kinematics])
    offsets = sl.plate_offset(mech, rows)
    origin = np.asarray(frame.xy((0.0, 0.0)))
    moves = ";".join(f"{num(q[0] - origin[0])} {num(q[1] - origin[1])}" for q in (frame.xy(o) for o in offsets))
    body = "".join(frame.items[start:])
    del frame.items[start:]
    frame.items.append(f'<g>{body}<animateTransform attributeName="transform" type="translate" values="{moves}" '
                       f'dur="{num(ANIMATION_SECONDS)}s" repeatCount="indefinite"/></g>')
    frame.circle(mech.shafts[0], sl.pitch_radius(), stroke="#1f3b73", width=stroke * 0.6, dash=f"{num(stroke * 4)}",
                 key="crank")
    for s in mech.sliders:
        if s.arm_mm:
            loose = np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u)
            frame.polyline([loose, loose + s.arm_mm * np.asarray(s.u)], "#d9822b", stroke * 2)


def _sweep_points(drive):
    from pipeline.geom.mechanism import check as ck
    from pipeline.geom.mechanism import slide as sl

    th = ck.thetas(drive.mech)
    sweep = sl.sweep_polygon(drive.mech, sl.plate_rects(drive.mech, drive.stack, th, ck.motion_table(drive.mech, th)))
    return np.vstack([np.asarray(g.exterior.coords) for g in getattr(sweep, "geoms", [sweep])])


def _plan_notes(frame, drive, font) -> None:
    """Plate size, shaft spacing (each shaft to the one before), track lengths and rod
    names, as placed labels."""
    mech = drive.mech
    outline = np.asarray(drive.plate_outline)
    (x0, y0), (x1, y1) = outline.min(axis=0), outline.max(axis=0)
    size = font * 0.7
    dimension(frame, (x0, y1), (x1, y1), font * 1.6, f"{x1 - x0:.1f}", size)
    dimension(frame, (x1, y0), (x1, y1), -font * 1.6, f"{y1 - y0:.1f}", size)
    for a, b in zip(mech.shafts, mech.shafts[1:]):
        dimension(frame, a, b, 0.0, f"{float(np.hypot(*(np.asarray(b) - np.asarray(a)))):.1f}", size)
    r = drive.stack.rod_r
    for sid, p in drive.stationary:
        frame.label(p, f"{sid}", font * 0.7, fill="#555555", clear=r)
    for k, s in enumerate(mech.sliders):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        loose = np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u)
        name = "rods " + ", ".join(map(str, s.rods)) if len(s.rods) > 1 else f"rod {s.rods[0]}"
        frame.label(loose, f"{name}: track {s.stroke_mm:.1f}", font * 0.7, fill=colour, clear=r, halo=True)


def _chart(frame, drive, top, chart_h, stroke, font) -> float:
    """Each slider's distance from tight (share of its track) against the input; returns
    the input's end value."""
    mech = drive.mech
    outline = np.asarray(drive.plate_outline)
    x0, span = float(outline[:, 0].min()), float(np.ptp(outline[:, 0]))
    frame.polyline([(x0, top - chart_h), (x0 + span, top - chart_h), (x0 + span, top), (x0, top)], "#999999",
                   stroke * 0.6, closed=True)
    th = np.array([row[0] for row in drive.kinematics])
    end = float(th[-1]) if len(th) else 1.0
    for k, s in enumerate(mech.sliders):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        pts = [(x0 + row[0] / end * span, top - chart_h + row[k + 1] / max(s.stroke_mm, 1e-9) * chart_h)
               for row in drive.kinematics]
        frame.polyline(pts, colour, stroke)
    unit = "mm" if mech.kind == "tilted" else "°"
    frame.text((x0, top - chart_h - font * 0.8), f"0 {unit}", font * 0.7, anchor="start")
    frame.text((x0 + span, top - chart_h - font * 0.8), f"{end:.0f} {unit}", font * 0.7, anchor="end")
    frame.text((x0 - font * 0.4, top), "loose", font * 0.7, anchor="end")
    frame.text((x0 - font * 0.4, top - chart_h), "tight", font * 0.7, anchor="end")
    what = f"lowering 0–{end:.0f} mm" if mech.kind == "tilted" else f"input angle 0–{end:.0f}°"
    frame.text((x0 + span / 2, top - chart_h - font * 1.8), f"{what} (each rod's distance from tight, as a share "
               "of its track)", font * 0.8)
    return end


def drive_svg(drive, title: str) -> bytes:
    """The plan (animated), dimensioned, with its legend, and the motion chart (mm)."""
    mech = drive.mech
    outline = np.asarray(drive.plate_outline)
    if mech.slide:  # the cam plate's sweep reaches past the base plate
        outline = np.vstack([outline, _sweep_points(drive)])
    xs, ys = outline[:, 0], outline[:, 1]
    chart_h, gap = 60.0, 25.0
    width = float(xs.max() - xs.min())
    stroke = max(width, 100.0) / 400.0
    font = max(width, 100.0) / 70.0
    bottom = float(ys.min()) - gap - chart_h
    frame = Frame(((float(xs.min()) - font * 3, bottom - font * 3),
                   (float(xs.max()) + font * 4, float(ys.max()) + font * 3)), margin=20.0)
    _define(frame, STRAND_COLOURS[0])
    _plan(frame, drive, stroke, font)
    _chart(frame, drive, float(ys.min()) - gap, chart_h, stroke, font)
    _plan_notes(frame, drive, font)
    guides = sum(name.startswith("guide") for name, _, _ in drive.fixed)
    if mech.kind == "tilted":
        caption = (f"{title} — tilted rods: {len(mech.sliders)} rods lean over {mech.lean_mm:.0f} mm (steepest "
                   f"{drive.report.pressure_deg:.1f}°) after {mech.straight_mm:.0f} mm straight; the carrier "
                   f"lowers {mech.input_deg:.0f} mm on a lead screw and {guides} guides; pull "
                   f"{drive.pull_length_mm:.0f} mm")
    else:
        caption = (f"{title} — drive: {drive.mechanism}, {len(mech.sliders)} sliders, {len(mech.shafts)} shaft(s); "
                   f"input {mech.input_deg:g}°, worst pressure angle {drive.report.pressure_deg:.1f}°, "
                   f"pull {drive.pull_length_mm:.0f} mm; motor {drive.torque_nm:.2f} N·m")
    return frame.render(f"{title}: drive", caption, font)
