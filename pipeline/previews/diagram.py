"""``previews/diagram.svg``: the knot diagram (the diagram stage's drawing)."""

from __future__ import annotations

import numpy as np

from pipeline.geom.polyline import cumulative_length, cut_intervals, point_at
from pipeline.svg import PALETTE, STRAND_COLOURS
from pipeline.svg_notes import define_strands, frame_around


def diagram_svg(diagram, title: str) -> bytes:
    """The knot diagram: strands with the under-pass gapped at every crossing,
    crossing labels, cells shaded and numbered (with their inscribed circles dashed)."""
    frame, size = frame_around([s.points for s in diagram.strands], 0.0, 0.08)
    stroke = size / 140.0
    gap = 3.5 * stroke
    font = size / 45.0
    frame.define("cell", "cell Cn", ("rect", PALETTE[0], "none"))
    frame.define("inscribed", "its inscribed circle", ("ring", "#888888", True))
    define_strands(frame, [s.id for s in diagram.strands], "strand (gap: the under-pass)")
    frame.define("start", "strand start", ("disc", STRAND_COLOURS[0], STRAND_COLOURS[0]))
    frame.define("crossing", "crossing label", ("disc", "#ffffff", "#333333"))
    for cell in diagram.cells:
        frame.polyline(cell.boundary, "none", 0.0, closed=True, fill=PALETTE[(cell.index - 1) % len(PALETTE)],
                       key="cell")
        frame.circle(cell.inscribed_centre, cell.inscribed_radius_mm, stroke="#888888", width=stroke * 0.3,
                     dash=f"{stroke:.3f} {stroke:.3f}", key="inscribed")
    for k, strand in enumerate(diagram.strands):
        cum = cumulative_length(strand.points)
        gaps = [(c.under_s - gap, c.under_s + gap) for c in diagram.crossings if c.under_strand == k]
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        for piece in cut_intervals(strand.points, cum, gaps):
            frame.polyline(piece, colour, stroke, key=f"strand-{k}")
        frame.circle(strand.points[0], stroke * 1.6, fill=colour, key="start")
        frame.avoid_disc(strand.points[0], stroke * 1.6)
    for c in diagram.crossings:
        frame.marker(c.position, str(c.label), font * 0.62, fill="#ffffff", ink="#000000", ring="#333333",
                     width=stroke * 0.25, clear=stroke * 1.5, key="crossing", size=font * 0.75)
    for cell in diagram.cells:
        frame.label(cell.inscribed_centre, f"C{cell.index}", font * 0.85, fill="#555555")
    for k, strand in enumerate(diagram.strands):
        cum = cumulative_length(strand.points)
        start = np.asarray(strand.points[0])
        ahead = point_at(strand.points, cum, min(strand.length_mm * 0.5, size * 0.06))
        frame.label(start, f"{strand.id} start", font * 0.8, fill=STRAND_COLOURS[k % len(STRAND_COLOURS)],
                    clear=stroke * 2, prefer=start - ahead)
    caption = (f"{title} — {len(diagram.crossings)} crossings, {len(diagram.cells)} cells, "
               f"{sum(u.atomic for u in diagram.units)} atomic unit(s); mm, y up")
    return frame.render(f"{title}: diagram", caption, font * 0.9)
