"""Annotations of the previews: scale bar, legend rows, dimension lines, arrowheads (mm).

Plain SVG only (path, circle, rect, text, g with presentation attributes), so that
the assembly PDF draws them as vectors (:mod:`pipeline.sheet.svgdraw`); arrowheads are
drawn triangles, not markers.
"""

from __future__ import annotations

import numpy as np

from pipeline.svg import ROW, STRAND_COLOURS, Frame, escape, nice_length, num
from pipeline.svg_labels import TEXT_EM

INK = "#333333"
DIM_COLOUR = "#555555"


def frame_around(point_sets, pad: float, margin: float):
    """A Frame around all the points (mm), padded by ``pad`` mm, margin a fraction of its size."""
    allpts = np.vstack([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in point_sets])
    lo, hi = allpts.min(axis=0) - pad, allpts.max(axis=0) + pad
    size = float(max(hi - lo))
    return Frame((lo, hi), margin=size * margin), size


def define_strands(frame, ids, what: str) -> None:
    """Legend entries ``strand-k`` for strands ``ids`` drawn in their colours."""
    for k, sid in enumerate(ids):
        frame.define(f"strand-{k}", f"{what} {sid}" if len(ids) > 1 else what,
                     ("line", STRAND_COLOURS[k % len(STRAND_COLOURS)], 0.25, None))


def arrowhead(frame, tip, direction, length, colour, key=None) -> None:
    """A filled triangle with its point at ``tip`` (mm), pointing along ``direction``."""
    d = np.asarray(direction, dtype=np.float64)
    u = d / max(float(np.hypot(*d)), 1e-12)
    n = np.array([-u[1], u[0]])
    tip = np.asarray(tip, dtype=np.float64)
    back = tip - u * length
    frame.polyline([tip, back + n * length * 0.35, back - n * length * 0.35], "none", 0.0, closed=True,
                   fill=colour, key=key)


def dimension(frame, a, b, offset: float, text: str, size: float, *, colour=DIM_COLOUR) -> None:
    """A dimension line between points ``a`` and ``b`` (mm), ``offset`` mm to the left of
    a → b, with extension lines, drawn arrowheads and its value as a placed label."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    d = b - a
    length = float(np.hypot(*d))
    if length < 1e-6:
        return
    u = d / length
    n = np.array([-u[1], u[0]])
    side = 1.0 if offset >= 0 else -1.0
    pa, pb = a + n * offset, b + n * offset
    width = size * 0.07
    gap = size * 0.3
    for p, q in ((a, pa), (b, pb)):
        if abs(offset) > gap:
            frame.polyline([p + n * side * gap, q + n * side * gap * 0.8], colour, width * 0.8, key="dimension")
    head = size * 0.6
    if length >= 3 * head:
        frame.polyline([pa, pb], colour, width, key="dimension")
        arrowhead(frame, pa, -u, head, colour)
        arrowhead(frame, pb, u, head, colour)
    else:  # too short for arrows inside: they point in from outside
        frame.polyline([pa - u * head * 2, pb + u * head * 2], colour, width, key="dimension")
        arrowhead(frame, pa, u, head, colour)
        arrowhead(frame, pb, -u, head, colour)
    mid = (pa + pb) / 2
    frame.label(mid, text, size, fill=colour, clear=size * 0.15, prefer=n * side)


def _swatch(frame, x, y, kind, font) -> list:
    """SVG of a legend swatch 2.4 × font wide, centred on height ``y`` (page units)."""
    w = font * 2.4
    s = font * 0.85
    name, *args = kind
    if name in ("line", "band"):
        colour, width, dash = (args + [0.15, None])[:3] if name == "line" else (args[0], 0.15, None)
        out = []
        if name == "band":
            out.append(f'<path d="M{num(x + s * 0.3)} {num(y)} L{num(x + w - s * 0.3)} {num(y)}" stroke="{colour}" '
                       f'stroke-width="{num(s * 0.8)}" stroke-opacity="0.3" stroke-linecap="round" fill="none"/>')
        da = f' stroke-dasharray="{num(s * 0.35)} {num(s * 0.2)}"' if dash else ""
        out.append(f'<path d="M{num(x)} {num(y)} L{num(x + w)} {num(y)}" stroke="{colour}" '
                   f'stroke-width="{num(s * width)}" fill="none"{da}/>')
        return out
    if name == "disc":
        fill, stroke = args
        return [f'<circle cx="{num(x + w / 2)}" cy="{num(y)}" r="{num(s * 0.4)}" fill="{fill}" stroke="{stroke}" '
                f'stroke-width="{num(s * 0.08)}"/>']
    if name == "ring":
        colour, dash = args
        da = f' stroke-dasharray="{num(s * 0.2)} {num(s * 0.13)}"' if dash else ""
        return [f'<circle cx="{num(x + w / 2)}" cy="{num(y)}" r="{num(s * 0.4)}" fill="none" stroke="{colour}" '
                f'stroke-width="{num(s * 0.12)}"{da}/>']
    if name == "rect":
        fill, stroke = args
        return [f'<rect x="{num(x + w * 0.2)}" y="{num(y - s * 0.35)}" width="{num(w * 0.6)}" height="{num(s * 0.7)}" '
                f'fill="{fill}" stroke="{stroke}" stroke-width="{num(s * 0.08)}"/>']
    if name == "text":
        colour, sample = args
        return [f'<text x="{num(x + w / 2)}" y="{num(y + s * 0.35)}" font-size="{num(s * 0.85)}" text-anchor="middle" '
                f'fill="{colour}">{escape(sample)}</text>']
    if name == "arrow":
        (colour,) = args
        tip, back, half = x + w, x + w - s * 0.7, s * 0.28
        return [f'<path d="M{num(x)} {num(y)} L{num(back)} {num(y)}" stroke="{colour}" stroke-width="{num(s * 0.15)}" '
                f'fill="none"/>',
                f'<path d="M{num(tip)} {num(y)} L{num(back)} {num(y - half)} L{num(back)} {num(y + half)} Z" '
                f'fill="{colour}" stroke="none"/>']
    raise ValueError(f"unknown swatch {name!r}")


def _scale_bar(frame, x, y, font):
    """The scale bar group at (x, y) (page units) and its width: a 1/2/5 × 10^k mm bar,
    two halves, labelled."""
    length = nice_length(frame.width - 2 * frame.margin)
    h = font * 0.45
    size = font * 0.85
    out = [f'<g data-scale-bar="{num(length)}">',
           f'<rect x="{num(x)}" y="{num(y - h / 2)}" width="{num(length / 2)}" height="{num(h)}" fill="{INK}" '
           f'stroke="{INK}" stroke-width="{num(h * 0.15)}"/>',
           f'<rect x="{num(x + length / 2)}" y="{num(y - h / 2)}" width="{num(length / 2)}" height="{num(h)}" '
           f'fill="#ffffff" stroke="{INK}" stroke-width="{num(h * 0.15)}"/>',
           f'<text x="{num(x + length + size * 0.5)}" y="{num(y + size * 0.35)}" font-size="{num(size)}" '
           f'fill="{INK}">{num(length)} mm</text>', "</g>"]
    text = f"{num(length)} mm"
    return out, length + size * 0.5 + len(text) * size * TEXT_EM


def legend_items(frame, font: float, scale: bool):
    """The footer's SVG elements (scale bar, then the drawn legend entries, in rows
    that wrap at the page width) and the number of rows used."""
    size = font * 0.85
    x0, right = frame.margin, frame.width - frame.margin
    row, x = 0, x0
    out: list = []

    def y_of(r):
        return frame.height + (r + 0.2) * font * ROW

    if scale:
        bar, span = _scale_bar(frame, x, y_of(0), font)
        out += bar
        x += span + font * 1.5
    for key, text, swatch in frame.entries:
        if key not in frame.drawn:
            continue
        span = font * 2.4 + size * 0.5 + len(text) * size * TEXT_EM
        if x > x0 and x + span > right:
            row, x = row + 1, x0
        y = y_of(row)
        out.append(f'<g data-legend="{key}">')
        out += _swatch(frame, x, y, swatch, font)
        out.append(f'<text x="{num(x + font * 2.4 + size * 0.5)}" y="{num(y + size * 0.35)}" font-size="{num(size)}" '
                   f'fill="{INK}">{escape(text)}</text>')
        out.append("</g>")
        x += span + font * 1.5
    used = row + 1 if (out or scale) else 0
    return out, used
