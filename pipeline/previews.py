"""Stage previews as SVG: one drawing per stage (DESIGN §4 ``previews/*.svg``).

Pure functions from artifacts to SVG bytes; the export stage collects them.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.polyline import cumulative_length, cut_intervals, point_at
from pipeline.svg import PALETTE, STRAND_COLOURS, Frame


def _frame(point_sets, pad: float, margin: float):
    """A Frame around all the points, padded by ``pad`` mm, margin a fraction of its size."""
    allpts = np.vstack([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in point_sets])
    lo, hi = allpts.min(axis=0) - pad, allpts.max(axis=0) + pad
    size = float(max(hi - lo))
    return Frame((lo, hi), margin=size * margin), size


def diagram_svg(diagram, title: str) -> bytes:
    """The knot diagram: strands with the under-pass gapped at every crossing,
    crossing labels, cells shaded and numbered (with their inscribed circles dashed).
    """
    frame, size = _frame([s.points for s in diagram.strands], 0.0, 0.08)
    stroke = size / 140.0
    gap = 3.5 * stroke
    font = size / 45.0
    for cell in diagram.cells:
        frame.polyline(cell.boundary, "none", 0.0, closed=True, fill=PALETTE[(cell.index - 1) % len(PALETTE)])
        frame.circle(cell.inscribed_centre, cell.inscribed_radius_mm, stroke="#888888", width=stroke * 0.3,
                     dash=f"{stroke:.3f} {stroke:.3f}")
        frame.text(cell.inscribed_centre, f"C{cell.index}", font * 0.85, fill="#555555")
    for k, strand in enumerate(diagram.strands):
        cum = cumulative_length(strand.points)
        gaps = [(c.under_s - gap, c.under_s + gap) for c in diagram.crossings if c.under_strand == k]
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        for piece in cut_intervals(strand.points, cum, gaps):
            frame.polyline(piece, colour, stroke)
        start = strand.points[0]
        frame.circle(start, stroke * 1.6, fill=colour)
        ahead = point_at(strand.points, cum, min(strand.length_mm * 0.5, size * 0.06))
        frame.text(start + (start - ahead) * 0.8, f"{strand.id} start", font * 0.8, fill=colour)
    for c in diagram.crossings:
        at = np.asarray(c.position) + np.array([1.0, 1.0]) * font * 0.7
        frame.circle(at, font * 0.62, fill="#ffffff", stroke="#333333", width=stroke * 0.25)
        frame.text(at, str(c.label), font * 0.75, weight="bold")
    caption = (f"{title} — {len(diagram.crossings)} crossings, {len(diagram.cells)} cells, "
               f"{sum(u.atomic for u in diagram.units)} atomic unit(s); mm, y up")
    return frame.render(f"{title}: diagram", caption, font * 0.9)


def rods_svg(rodset, diagram, title: str) -> bytes:
    """Rods kept (filled), removed (dashed), doubled copies (orange), the traced
    string (grey) and the taut string among the kept rods (blue), in the working frame."""
    frame, size = _frame(list(rodset.strands) + [rodset.placed], rodset.disc_radius_mm, 0.06)
    stroke = size / 200.0
    font = size / 45.0
    for strand in rodset.strands:
        frame.polyline(strand, "#bbbbbb", stroke)
    removed = set(rodset.removed)
    for cell, centre in zip(diagram.cells, rodset.placed):
        if cell.index in removed:
            frame.circle(centre, rodset.rod_radius_mm, stroke="#999999", width=stroke, dash=f"{stroke * 2:.3f}")
    doubled = {cell for cell, _ in rodset.doubled}
    shared = set(rodset.shared)
    for k, path in enumerate(rodset.taut):
        frame.polyline(path.sample(0.5), STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6)
    for rod in rodset.rods:
        colour = ("#c0392b" if rod.id in shared else "#d9822b" if rod.cell in doubled
                  else "#2e6b30" if rod.stationary else "#333333")
        frame.circle(rod.centre, rodset.disc_radius_mm, stroke=colour, width=stroke * 0.4, dash=f"{stroke:.3f}")
        frame.circle(rod.centre, rodset.rod_radius_mm, fill=colour)
        if rod.stationary:
            frame.circle(rod.centre, rodset.rod_radius_mm * 1.25, stroke="#2e6b30", width=stroke * 1.2)
        frame.text(rod.centre, str(rod.id), font * 0.7, fill="#ffffff")
    caption = (f"{title} — {len(diagram.cells)} placed, {len(rodset.rods)} kept, {len(rodset.removed)} cells emptied "
               f"(dashed), {len(rodset.doubled)} doubled (orange), {len(shared)} shared (red), "
               f"{sum(r.stationary for r in rodset.rods)} stationary (green ring); scale {rodset.scale:.2f}")
    return frame.render(f"{title}: rods", caption, font * 0.9)


def curve_svg(curve, rods, title: str) -> bytes:
    """The taut string's exact pieces: segments (strand colour) and arcs (orange),
    with each contact's wrap angle, over the loose curve (grey)."""
    frame, size = _frame(rods.strands, rods.disc_radius_mm, 0.06)
    stroke = size / 200.0
    font = size / 50.0
    for strand in rods.strands:
        frame.polyline(strand, "#cccccc", stroke)
    for rod in rods.rods:
        frame.circle(rod.centre, rods.rod_radius_mm, fill="#444444")
    for k, path in enumerate(curve.paths):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        for piece in path.pieces:
            if hasattr(piece, "sweep"):
                t = piece.start_angle + np.linspace(0.0, piece.sweep, 48)
                pts = np.asarray(piece.centre) + piece.radius * np.stack([np.cos(t), np.sin(t)], axis=1)
                frame.polyline(pts, "#d9822b", stroke * 1.8)
            else:
                frame.polyline([piece.start, piece.end], colour, stroke * 1.4)
    for c in curve.contacts:
        rod = rods.rods[c.rod]
        frame.text(np.asarray(rod.centre) + [0, rods.disc_radius_mm + font], f"{c.wrap_deg:.0f}°", font * 0.7,
                   fill="#8a4d12")
    lengths = ", ".join(f"{a:.0f} → {b:.0f} mm" for a, b in zip(curve.input_length_mm, curve.rope_length_mm))
    caption = f"{title} — taut string: {len(curve.contacts)} contacts, rope length {lengths}"
    return frame.render(f"{title}: curve", caption, font)


def layout_svg(layout, title: str) -> bytes:
    """Loose rods (rings) and tight rods (filled) joined by their tracks (arrows), the
    loose channel centreline (grey), the loose taut string (light) and the tight one,
    the vertical sections (squares) and the cut axis."""
    loose_pts = [r.loose for r in layout.rods] + [r.tight for r in layout.rods]
    frame, size = _frame(list(layout.loose_strands) + [loose_pts], 10.0, 0.06)
    stroke, font = size / 220.0, size / 55.0
    for s in layout.loose_strands:
        frame.polyline(s, "#cccccc", stroke * 3)
    for k, path in enumerate(layout.loose_paths):
        frame.polyline(path.sample(1.0), "#9db3d9", stroke * 1.2)
    for k, path in enumerate(layout.tight_paths):
        frame.polyline(path.sample(0.5), STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6)
    for rod_id, a, b in layout.tracks:
        a, b = np.asarray(a), np.asarray(b)
        frame.polyline([a, b], "#d9822b", stroke * 1.2)
        d = b - a
        if np.hypot(*d) > 1e-6:
            u = d / np.hypot(*d)
            n = np.array([-u[1], u[0]])
            head = b - u * font * 0.8
            frame.polyline([head + n * font * 0.35, b, head - n * font * 0.35], "#d9822b", stroke * 1.2)
    for rod in layout.rods:
        colour = "#2e6b30" if rod.stationary else "#333333"
        frame.circle(rod.loose, 3.0, stroke=colour, width=stroke)
        frame.circle(rod.tight, 3.0, fill=colour)
        frame.text(np.asarray(rod.tight) + [0, 5.5], str(rod.id), font * 0.7, fill=colour)
    for sec in layout.vertical_sections:
        p = np.asarray(sec["position"])
        half = layout.channel_mm / 2
        frame.polyline([p + [-half, -half], p + [half, -half], p + [half, half], p + [-half, half]], "#6b2e6b",
                       stroke, closed=True)
    if layout.occlusion:
        theta = np.radians(layout.occlusion["axis_deg"])
        c = np.mean(np.vstack(layout.loose_strands), axis=0)
        u = np.array([np.cos(theta), np.sin(theta)])
        frame.polyline([c - u * size * 0.45, c + u * size * 0.45], "#6b2e6b", stroke * 0.8, dash=f"{font:.3f}")
    caption = (f"{title} — layout ({layout.arrangement}): loose ×{layout.loose_scale:.2f}, "
               f"{len(layout.tracks)} tracks, rope {layout.loose_length_mm:.0f} → {layout.tight_length_mm:.0f} mm, "
               f"pull {layout.pull_length_mm:.0f} mm; {len(layout.vertical_sections)} vertical sections (squares), "
               f"cut axis dashed")
    return frame.render(f"{title}: layout", caption, font)


def pull_svg(layout, title: str) -> bytes:
    """The pull schedule: rope length against the motion parameter, group finish times marked."""
    ts = np.array([t for t, _ in layout.schedule])
    ls = np.array([length for _, length in layout.schedule])
    width, height = 160.0, 90.0
    lo, hi = float(ls.min()), float(ls.max())
    span = max(hi - lo, 1e-6)
    pts = np.stack([ts * width, (ls - lo) / span * height], axis=1)
    frame = Frame(((0.0, 0.0), (width, height)), margin=24.0)
    frame.polyline([(0, 0), (width, 0), (width, height), (0, height)], "#999999", 0.3, closed=True)
    frame.polyline(pts, "#1f3b73", 0.8)
    for t, members in layout.groups:
        frame.polyline([(t * width, 0), (t * width, height)], "#d9822b", 0.4, dash="2 2")
        frame.text((t * width, -5), f"group done t={t:.2f}", 3.0, fill="#8a4d12")
    frame.text((-2, height), f"{hi:.0f} mm", 3.2, anchor="end")
    frame.text((-2, 0), f"{lo:.0f} mm", 3.2, anchor="end")
    frame.text((width / 2, -10), "motion parameter t (0 = loose, 1 = tight)", 3.4)
    caption = f"{title} — pull schedule: rope length falls monotonically; pull {layout.pull_length_mm:.0f} mm"
    return frame.render(f"{title}: pull schedule", caption, 3.6)


def occlusion_svg(layout, title: str) -> bytes:
    """Occlusion removal (thesis Fig 4.14): every vertical element (sections as squares,
    rods as circles) projected onto the cut axis, its interval drawn on a ruler below the
    layout, and the cut through the elements' centres in axis order."""
    occ = layout.occlusion
    if not occ or not occ.get("placements"):
        frame, size = _frame(list(layout.loose_strands), 10.0, 0.06)
        for s in layout.loose_strands:
            frame.polyline(s, "#cccccc", size / 220.0 * 3)
        return frame.render(f"{title}: occlusion", f"{title} — {layout.arrangement}: no vertical elements",
                            size / 55.0)
    theta = np.radians(occ["axis_deg"])
    u = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-u[1], u[0]])
    pts = np.vstack(list(layout.loose_strands))
    below = float(np.min(pts @ n)) - 25.0  # the ruler runs parallel to the axis, under the layout
    placements = occ["placements"]
    ruler = [np.asarray(p["interval"]) for p in placements]
    lo, hi = min(r[0] for r in ruler), max(r[1] for r in ruler)
    ends = [u * lo + n * below, u * hi + n * below]
    frame, size = _frame(list(layout.loose_strands) + [ends], 10.0, 0.06)
    stroke, font = size / 220.0, size / 60.0
    for s in layout.loose_strands:
        frame.polyline(s, "#dddddd", stroke * 3)
    frame.polyline(ends, "#333333", stroke)
    order = sorted(placements, key=lambda p: p["interval"][0])
    frame.polyline([p["position"] for p in order], "#6b2e6b", stroke * 1.2, dash=f"{font * 0.6:.3f}")
    for k, p in enumerate(placements):
        pos, (a, b) = np.asarray(p["position"]), p["interval"]
        colour = "#9b2d20" if p["key"].startswith("rod") else "#1f3b73"
        if p["key"].startswith("rod"):
            frame.circle(pos, (b - a) / 2 - 0.6, stroke=colour, width=stroke)
        else:
            h = (b - a) / 2 - 0.6
            frame.polyline([pos + (-u - n) * h, pos + (u - n) * h, pos + (u + n) * h, pos + (-u + n) * h], colour,
                           stroke, closed=True)
        level = below - 4.0 - (k % 3) * 3.0  # stagger the bars so neighbours stay readable
        frame.polyline([u * a + n * level, u * b + n * level], colour, stroke * 2.5)
        frame.polyline([pos, u * ((a + b) / 2) + n * level], colour, stroke * 0.4, dash=f"{stroke * 3:.3f}")
    caption = (f"{title} — occlusion removal ({layout.arrangement}): {len(placements)} vertical elements on a "
               f"{occ['axis_deg']:.0f}° axis, stretch {occ['stretch']:.2f}, slack {occ['slack_mm'] or 0:.2f} mm, "
               f"block ≥ {occ['block_length_mm']:.0f} mm; sections blue, rods red, the cut dashed")
    return frame.render(f"{title}: occlusion", caption, font)
