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

ANIMATION_SECONDS = 8.0


def _moving_rod(frame, start, path, r, colour):
    """A rod drawn at ``start`` (page units) that moves through ``path`` (SMIL)."""
    xs, ys = ";".join(num(p[0]) for p in path), ";".join(num(p[1]) for p in path)
    frame.items.append(
        f'<circle cx="{num(start[0])}" cy="{num(start[1])}" r="{num(r)}" fill="{colour}">'
        f'<animate attributeName="cx" values="{xs}" dur="{num(ANIMATION_SECONDS)}s" repeatCount="indefinite"/>'
        f'<animate attributeName="cy" values="{ys}" dur="{num(ANIMATION_SECONDS)}s" repeatCount="indefinite"/>'
        f'</circle>')


def drive_svg(drive, title: str) -> bytes:
    mech = drive.mech
    outline = np.asarray(drive.plate_outline)
    xs, ys = outline[:, 0], outline[:, 1]
    chart_h, gap = 60.0, 25.0
    width = float(xs.max() - xs.min())
    bottom = float(ys.min()) - gap - chart_h
    frame = Frame(((float(xs.min()), bottom - 10.0), (float(xs.max()), float(ys.max()))), margin=20.0)
    stroke = max(width, 100.0) / 400.0
    font = max(width, 100.0) / 70.0
    frame.polyline(outline, "#888888", stroke, closed=True, fill="#f2f2f2")
    for kind, c, *_ in (j[1:] for j in drive.joints if j[0] == "base-plate"):
        if kind == "x":
            frame.polyline([(c, ys.min()), (c, ys.max())], "#bbbbbb", stroke, dash=f"{num(font * 0.4)}")
        else:
            frame.polyline([(xs.min(), c), (xs.max(), c)], "#bbbbbb", stroke, dash=f"{num(font * 0.4)}")
    r = drive.stack.rod_r
    for sid, p in drive.stationary:
        frame.circle(p, r, fill="#555555")
        frame.text((p[0], p[1] + 2.2 * r), f"{sid}", font * 0.7, fill="#555555")
    th = np.array([row[0] for row in drive.kinematics])
    for k, s in enumerate(mech.sliders):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        tight = np.asarray(s.tight)
        loose = tight + s.stroke_mm * np.asarray(s.u)
        frame.polyline([tight, loose], "#d0d0d0", 2 * r + drive.stack.clearance)
        frame.circle(tight, r, stroke=colour, width=stroke, dash=f"{num(stroke * 3)}")
        for off in ((0.0, 0.0),) + tuple(s.offsets):  # a shared slider carries more than one rod
            o = np.asarray(off)
            path = [frame.xy(tight + o + row[k + 1] * np.asarray(s.u)) for row in drive.kinematics]
            _moving_rod(frame, frame.xy(loose + o), path, r, colour)
        label = "rods " + ", ".join(map(str, s.rods)) if len(s.rods) > 1 else f"rod {s.rods[0]}"
        frame.text((loose[0], loose[1] + 2.4 * r), label, font * 0.7, fill=colour)
    for k, shaft in enumerate(mech.shafts):
        frame.circle(shaft, 2.5, fill="#1f3b73")
        reach = max((s.crank_mm for s in mech.sliders if s.shaft == k), default=0.0)
        if reach:
            frame.circle(shaft, reach, stroke="#1f3b73", width=stroke * 0.6, dash=f"{num(stroke * 4)}")
    for _, p, radius in drive.fixed:
        frame.circle(p, radius, stroke="#7a7a7a", width=stroke * 0.8)
    # the motion chart under the plan
    x0, span = float(xs.min()), width
    top = float(ys.min()) - gap
    frame.polyline([(x0, top - chart_h), (x0 + span, top - chart_h), (x0 + span, top), (x0, top)], "#999999",
                   stroke * 0.6, closed=True)
    end = float(th[-1]) if len(th) else 1.0
    for k, s in enumerate(mech.sliders):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        pts = [(x0 + row[0] / end * span, top - chart_h + row[k + 1] / max(s.stroke_mm, 1e-9) * chart_h)
               for row in drive.kinematics]
        frame.polyline(pts, colour, stroke)
    what = f"lowering 0–{end:.0f} mm" if mech.kind == "tilted" else f"input angle 0–{end:.0f}°"
    frame.text((x0 + span / 2, top - chart_h - font * 1.2), f"{what} (each rod's distance from tight, as a share of "
               "its track)", font * 0.8)
    if mech.kind == "tilted":
        caption = (f"{title} — tilted rods: {len(mech.sliders)} rods lean over {mech.lean_mm:.0f} mm (steepest "
                   f"{drive.report.get('pressure_deg', 0):.1f}°) after {mech.straight_mm:.0f} mm straight; the carrier "
                   f"lowers {mech.input_deg:.0f} mm on a lead screw (centre) and four guides; pull "
                   f"{drive.pull_length_mm:.0f} mm")
    else:
        caption = (f"{title} — drive: {drive.mechanism}, {len(mech.sliders)} sliders, {len(mech.shafts)} shaft(s); "
                   f"input {mech.input_deg:g}°, worst pressure angle {drive.report.get('pressure_deg', 0):.1f}°, "
                   f"pull {drive.pull_length_mm:.0f} mm; motor {drive.torque_nm:.2f} N·m")
    return frame.render(f"{title}: drive", caption, font)
