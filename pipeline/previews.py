"""Stage previews as SVG: one drawing per stage (DESIGN §4 ``previews/*.svg``).

Pure functions from artifacts to SVG bytes; the export stage collects them.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.polyline import cumulative_length, cut_intervals, point_at
from pipeline.svg import PALETTE, STRAND_COLOURS, Frame


def diagram_svg(diagram, title: str) -> bytes:
    """The knot diagram: strands with the under-pass gapped at every crossing,
    crossing labels, cells shaded and numbered (with their inscribed circles dashed).
    """
    allpts = np.vstack([s.points for s in diagram.strands])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    size = float(max(hi - lo))
    stroke = size / 140.0
    gap = 3.5 * stroke
    font = size / 45.0
    frame = Frame((lo, hi), margin=size * 0.08)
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
