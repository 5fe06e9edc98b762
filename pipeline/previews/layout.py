"""Previews of the layout stage: the layout plan, the pull schedule and the occlusion
removal (DESIGN §4 ``previews/*.svg``). Pure: artifact in, SVG bytes out; legends and
captions are built from what is drawn (see :mod:`pipeline.previews`)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.svg import STRAND_COLOURS, Frame, nice_length, num
from pipeline.svg_notes import arrowhead, define_strands, frame_around

TRACK, SECTION, ROD_MARK = "#d9822b", "#6b2e6b", 3.0  # ROD_MARK: drawn rod radius, mm


def layout_svg(layout, title: str) -> bytes:
    """Loose rods (rings) and tight rods (filled) joined by their tracks (arrows), the
    loose channel centreline (grey), the loose taut string (light) and the tight one;
    where the layout has them, the vertical sections (squares) and the cut axis (dashed)."""
    loose_pts = [r.loose for r in layout.rods] + [r.tight for r in layout.rods]
    frame, size = frame_around(list(layout.loose_strands) + [loose_pts], 10.0, 0.06)
    stroke, font = size / 220.0, size / 55.0
    frame.define("channel", "loose channel centreline", ("line", "#cccccc", 0.5, None))
    frame.define("loose-taut", "loose taut string", ("line", "#9db3d9", 0.2, None))
    define_strands(frame, [chr(ord("a") + k) for k in range(len(layout.tight_paths))], "tight string")
    frame.define("track", "track, loose → tight", ("arrow", TRACK))
    frame.define("rod-loose", "rod, loose", ("ring", "#333333", False))
    frame.define("rod-tight", "rod, tight", ("disc", "#333333", "#333333"))
    frame.define("rod-stationary", "stationary rod", ("disc", "#2e6b30", "#2e6b30"))
    frame.define("section", "vertical section", ("rect", "none", SECTION))
    frame.define("cut-axis", "cut axis", ("line", SECTION, 0.15, True))
    for s in layout.loose_strands:
        frame.polyline(s, "#cccccc", stroke * 3, key="channel")
    for path in layout.loose_paths:
        frame.polyline(path.sample(1.0), "#9db3d9", stroke * 1.2, key="loose-taut")
    for k, path in enumerate(layout.tight_paths):
        frame.polyline(path.sample(0.5), STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6, key=f"strand-{k}")
    for _, a, b in layout.tracks:
        a, b = np.asarray(a), np.asarray(b)
        if np.hypot(*(b - a)) > 1e-6:
            frame.polyline([a, b], TRACK, stroke * 1.2, key="track")
            arrowhead(frame, b, b - a, font * 0.8, TRACK)
    for rod in layout.rods:
        key = "rod-stationary" if rod.stationary else "rod-tight"
        colour = "#2e6b30" if rod.stationary else "#333333"
        if not rod.stationary:
            frame.circle(rod.loose, ROD_MARK, stroke=colour, width=stroke, key="rod-loose")
        frame.circle(rod.tight, ROD_MARK, fill=colour, key=key)
        frame.avoid_disc(rod.tight, ROD_MARK)
        frame.avoid_disc(rod.loose, ROD_MARK)
    for rod in layout.rods:
        frame.label(rod.tight, str(rod.id), font * 0.7, fill="#2e6b30" if rod.stationary else "#333333",
                    clear=ROD_MARK * 0.3, halo=True)
    half = layout.channel_mm / 2
    for sec in layout.vertical_sections:
        p = np.asarray(sec["position"])
        frame.polyline([p + [-half, -half], p + [half, -half], p + [half, half], p + [-half, half]], SECTION,
                       stroke, closed=True, key="section")
    if layout.occlusion is not None:
        theta = np.radians(layout.occlusion.axis_deg)
        c = np.mean(np.vstack(layout.loose_strands), axis=0)
        u = np.array([np.cos(theta), np.sin(theta)])
        frame.polyline([c - u * size * 0.45, c + u * size * 0.45], SECTION, stroke * 0.8, dash=f"{font:.3f}",
                       key="cut-axis")
    moving = sum(not r.stationary for r in layout.rods)
    extras = []
    if layout.vertical_sections:
        extras.append(f"{len(layout.vertical_sections)} vertical sections (squares)")
    if layout.occlusion is not None:
        extras.append(f"cut axis at {layout.occlusion.axis_deg:.0f}° (dashed)")
    caption = (f"{title} — layout ({layout.variant}): loose ×{layout.loose_scale:.2f}, {len(layout.rods)} rods "
               f"({moving} move, {len(layout.rods) - moving} stationary), {len(layout.tracks)} tracks, rope "
               f"{layout.loose_length_mm:.0f} → {layout.tight_length_mm:.0f} mm, pull {layout.pull_length_mm:.0f} mm"
               + ("; " + ", ".join(extras) if extras else ""))
    return frame.render(f"{title}: layout", caption, font)


def _ticks(lo: float, hi: float):
    """Round tick values (1/2/5 × 10^k) covering [lo, hi] and the padded range they span."""
    step = nice_length(max(hi - lo, 1e-9), 0.3)
    a, b = np.floor(lo / step) * step, np.ceil(hi / step) * step
    if b - a < step * 1.5:
        a, b = a - step, b + step
    return [float(a + k * step) for k in range(int(round((b - a) / step)) + 1)], float(a), float(b)


def _pull_caption(title, layout, ls) -> str:
    """What the pull plot shows, said from the same schedule."""
    first, last, pull = float(ls[0]), float(ls[-1]), layout.pull_length_mm
    if abs(first - last) < 0.5 and not layout.tracks:
        return (f"{title} — pull schedule: no rod moves (no tracks), so the loose and tight layouts coincide and "
                f"the pull is zero; the rope length stays {first:.0f} mm")
    how = "monotonically" if bool(np.all(np.diff(ls) <= 1e-6)) else "not monotonically"
    text = (f"{title} — pull schedule: rope length falls {how} from {first:.0f} to {last:.0f} mm as the rods move "
            f"from loose (t = 0) to tight (t = 1); pull {pull:.0f} mm")
    if layout.groups:
        text += "; dashed: where each group of rods has finished"
    return text


def pull_svg(layout, title: str) -> bytes:
    """The pull schedule: rope length (mm, ticked axis) against the motion parameter,
    group finish times marked. The mm axis stands in for a scale bar (``data-axis``)."""
    ts = np.array([t for t, _ in layout.schedule])
    ls = np.array([length for _, length in layout.schedule])
    width, height = 160.0, 90.0
    ticks, lo, hi = _ticks(float(ls.min()), float(ls.max()))
    pts = np.stack([ts * width, (ls - lo) / (hi - lo) * height], axis=1)
    frame = Frame(((-18.0, -16.0), (width + 6.0, height + 4.0)), margin=8.0)
    frame.define("rope", "rope length", ("line", "#1f3b73", 0.25, None))
    frame.define("group", "group of rods done", ("line", TRACK, 0.15, True))
    frame.polyline([(0, 0), (width, 0), (width, height), (0, height)], "#999999", 0.3, closed=True)
    axis = []
    for v in ticks:
        y = (v - lo) / (hi - lo) * height
        frame.polyline([(-1.5, y), (0, y)], "#555555", 0.3)
        frame.polyline([(0, y), (width, y)], "#e4e4e4", 0.2)
        frame.text((-2.5, y), f"{v:.0f} mm", 3.0, anchor="end", fill="#333333")
        axis.append(v)
    frame.items.insert(0, f'<g data-axis="mm" data-ticks="{" ".join(num(v) for v in axis)}"/>')
    for t in (0.0, 0.25, 0.5, 0.75, 1.0):
        frame.polyline([(t * width, 0), (t * width, -1.5)], "#555555", 0.3)
        frame.text((t * width, -4.0), f"{t:g}", 3.0, fill="#333333")
    frame.polyline(pts, "#1f3b73", 0.8, key="rope")
    for t, _ in layout.groups:
        frame.polyline([(t * width, 0), (t * width, height)], TRACK, 0.4, dash="2 2", key="group")
        frame.label((t * width, height), f"done t={t:.2f}", 3.0, fill="#8a4d12", clear=0.5)
    frame.text((width / 2, -10.5), "motion parameter t (0 = loose, 1 = tight)", 3.4)
    return frame.render(f"{title}: pull schedule", _pull_caption(title, layout, ls), 3.6, scale=False)


def occlusion_svg(layout, title: str) -> bytes:
    """Occlusion removal (thesis Fig 4.14): every vertical element (sections as squares,
    rods as circles) projected onto the cut axis, its interval drawn on a ruler below the
    layout, and the cut through the elements' centres in axis order."""
    occ = layout.occlusion
    if occ is None or not occ.placements:
        frame, size = frame_around(list(layout.loose_strands), 10.0, 0.06)
        frame.define("channel", "loose channel centreline", ("line", "#cccccc", 0.5, None))
        for s in layout.loose_strands:
            frame.polyline(s, "#cccccc", size / 220.0 * 3, key="channel")
        return frame.render(f"{title}: occlusion", f"{title} — {layout.variant}: no vertical elements",
                            size / 55.0)
    theta = np.radians(occ.axis_deg)
    u = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-u[1], u[0]])
    pts = np.vstack(list(layout.loose_strands))
    below = float(np.min(pts @ n)) - 25.0  # the ruler runs parallel to the axis, under the layout
    placements = occ.placements
    ruler = [np.asarray(p.interval) for p in placements]
    lo, hi = min(r[0] for r in ruler), max(r[1] for r in ruler)
    ends = [u * lo + n * below, u * hi + n * below]
    frame, size = frame_around(list(layout.loose_strands) + [ends], 10.0, 0.06)
    stroke, font = size / 220.0, size / 60.0
    frame.define("channel", "loose channel centreline", ("line", "#dddddd", 0.5, None))
    frame.define("section", "vertical section, its interval", ("rect", "none", "#1f3b73"))
    frame.define("rod", "rod, its interval", ("ring", "#9b2d20", False))
    frame.define("ruler", "the cut axis (ruler)", ("line", "#333333", 0.12, None))
    frame.define("cut", "the cut, in axis order", ("line", SECTION, 0.15, True))
    for s in layout.loose_strands:
        frame.polyline(s, "#dddddd", stroke * 3, key="channel")
    frame.polyline(ends, "#333333", stroke, key="ruler")
    order = sorted(placements, key=lambda p: p.interval[0])
    frame.polyline([p.position for p in order], SECTION, stroke * 1.2, dash=f"{font * 0.6:.3f}", key="cut")
    for k, p in enumerate(placements):
        pos, (a, b) = np.asarray(p.position), p.interval
        is_rod = p.key.startswith("rod")
        colour = "#9b2d20" if is_rod else "#1f3b73"
        if is_rod:
            frame.circle(pos, (b - a) / 2 - 0.6, stroke=colour, width=stroke, key="rod")
        else:
            h = (b - a) / 2 - 0.6
            frame.polyline([pos + (-u - n) * h, pos + (u - n) * h, pos + (u + n) * h, pos + (-u + n) * h], colour,
                           stroke, closed=True, key="section")
        level = below - 4.0 - (k % 3) * 3.0  # stagger the bars so neighbours stay readable
        frame.polyline([u * a + n * level, u * b + n * level], colour, stroke * 2.5)
        frame.polyline([pos, u * ((a + b) / 2) + n * level], colour, stroke * 0.4, dash=f"{stroke * 3:.3f}")
    rods = sum(p.key.startswith("rod") for p in placements)
    kinds = ", ".join(w for w, m in ((f"{len(placements) - rods} sections blue", len(placements) - rods),
                                     (f"{rods} rods red", rods)) if m)
    caption = (f"{title} — occlusion removal ({layout.variant}): {len(placements)} vertical elements on a "
               f"{occ.axis_deg:.0f}° axis ({kinds}), stretch {occ.stretch:.2f}, slack "
               f"{occ.slack_mm if math.isfinite(occ.slack_mm) else 0:.2f} mm, block ≥ {occ.block_length_mm:.0f} mm; "
               f"the cut dashed")
    return frame.render(f"{title}: occlusion", caption, font)
