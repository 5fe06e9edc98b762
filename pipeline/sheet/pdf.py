"""The assembly sheet ``<knot>-assembly.pdf`` (DESIGN §4), laid out with reportlab.

**Deterministic and vector.** The document is written in reportlab's invariant mode (no
creation date, a fixed document ID), with the DejaVu Sans fonts shipped in
``pipeline/sheet/fonts/`` embedded as subsets (no system font is looked up, so another
machine gives the same bytes); the stage previews go in as vectors (:mod:`pipeline.sheet.svgdraw`),
their texts set in DejaVu Sans; the part pictures are vector
projections of the STL bytes (:mod:`pipeline.sheet.thumbs`).

**Sections** (each a heading that the tests find with ``pdftotext``): the knot, the
layout, the arrangement fixture (or the threading plan), the drive, parts, plates,
bought hardware, and the numbered steps from printing to a tied knot.
"""

from __future__ import annotations

import io
from pathlib import Path

FONT_DIR = Path(__file__).resolve().parent / "fonts"
FONT, FONT_BOLD = "DejaVuSans", "DejaVuSans-Bold"
PAGE_MARGIN_PT = 36.0
SECTIONS = ("1 The knot", "2 The layout", "3 The arrangement fixture", "4 The drive", "5 Parts to print",
            "6 Build plates", "7 Bought hardware", "8 Steps: from printing to a tied knot")
_REGISTERED: list = []


def register_fonts() -> None:
    """Register the shipped fonts with reportlab (every text of the sheet and its figures
    is set in them, so no system font is looked up)."""
    if _REGISTERED:
        return
    from reportlab.lib.fonts import addMapping
    from reportlab.pdfbase import pdfmetrics
    from reportlab.pdfbase.ttfonts import TTFont

    pdfmetrics.registerFont(TTFont(FONT, str(FONT_DIR / "DejaVuSans.ttf")))
    pdfmetrics.registerFont(TTFont(FONT_BOLD, str(FONT_DIR / "DejaVuSans-Bold.ttf")))
    addMapping(FONT, 0, 0, FONT)
    addMapping(FONT, 1, 0, FONT_BOLD)
    addMapping(FONT, 0, 1, FONT)
    addMapping(FONT, 1, 1, FONT_BOLD)
    from reportlab import rl_config

    from reportlab.graphics import shapes

    # a canvas's and a drawing's first font, else an unembedded Helvetica enters every page
    rl_config.canvas_basefontname = rl_config.defaultGraphicsFontName = FONT
    # binary (Flate) streams, not ASCII85 on top: reportlab's A85 encoder is pure Python
    # without its C accelerator, and a print shop's PDF reader takes binary streams
    rl_config.useA85 = 0
    shapes.STATE_DEFAULTS["fontName"] = FONT
    _REGISTERED.append(True)


def styles() -> dict:
    from reportlab.lib.styles import ParagraphStyle

    base = ParagraphStyle("body", fontName=FONT, fontSize=9, leading=12)
    return {"body": base,
            "small": ParagraphStyle("small", parent=base, fontSize=7.5, leading=9.5),
            "cell": ParagraphStyle("cell", parent=base, fontSize=7.5, leading=9),
            "h1": ParagraphStyle("h1", parent=base, fontName=FONT_BOLD, fontSize=15, leading=19, spaceBefore=4,
                                 spaceAfter=6),
            "h2": ParagraphStyle("h2", parent=base, fontName=FONT_BOLD, fontSize=11, leading=14, spaceBefore=8,
                                 spaceAfter=4),
            "title": ParagraphStyle("title", parent=base, fontName=FONT_BOLD, fontSize=22, leading=27,
                                    spaceAfter=10),
            "caption": ParagraphStyle("caption", parent=base, fontSize=7.5, leading=9.5, textColor="#444444")}


def esc(text) -> str:
    """Text made safe for a reportlab Paragraph (its mini-markup is XML)."""
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def svg_figure(data: bytes, max_w: float, max_h: float):
    """A stage preview (SVG bytes) as a vector flowable scaled to fit ``max_w`` × ``max_h`` pt
    (:mod:`pipeline.sheet.svgdraw`)."""
    from pipeline.sheet.svgdraw import svg_drawing

    register_fonts()
    drawing = svg_drawing(data, FONT, FONT_BOLD)
    if drawing.width <= 0 or drawing.height <= 0:
        raise ValueError("a preview SVG could not be read")
    s = min(max_w / drawing.width, max_h / drawing.height)
    drawing.scale(s, s)
    drawing.width, drawing.height = drawing.width * s, drawing.height * s
    return drawing


def table(rows, widths, st, header=True, font_size=7.5):
    """A ruled table of Paragraph cells (strings are escaped; flowables go in as they are)."""
    from reportlab.lib import colors
    from reportlab.platypus import Paragraph, Table, TableStyle

    cells = [[c if not isinstance(c, (str, int, float)) else Paragraph(esc(c).replace("\n", "<br/>"), st["cell"])
              for c in row] for row in rows]
    t = Table(cells, colWidths=widths, repeatRows=1 if header else 0)
    style = [("GRID", (0, 0), (-1, -1), 0.3, colors.HexColor("#999999")),
             ("VALIGN", (0, 0), (-1, -1), "MIDDLE"),
             ("FONTNAME", (0, 0), (-1, -1), FONT), ("FONTSIZE", (0, 0), (-1, -1), font_size),
             ("LEFTPADDING", (0, 0), (-1, -1), 3), ("RIGHTPADDING", (0, 0), (-1, -1), 3)]
    if header:
        style.append(("BACKGROUND", (0, 0), (-1, 0), colors.HexColor("#e6ebf0")))
    t.setStyle(TableStyle(style))
    return t


def line_chart(series, x_label, y_label, width, height, x_range=None):
    """A plain line chart Drawing: ``series`` is ((name, colour hex, [(x, y), ...]), ...).
    Axes with round ticks, a legend below; every number is rounded to 0.01 pt."""
    from reportlab.graphics.shapes import Drawing, Line, PolyLine, String
    from reportlab.lib import colors

    pts = [p for _, _, s in series for p in s]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    x0, x1 = x_range or (min(xs), max(xs))
    y0, y1 = min(ys), max(ys)
    if y1 - y0 < 1e-9:
        y0, y1 = y0 - 1.0, y1 + 1.0
    left, bottom, right, top = 44.0, 40.0 + 11.0 * ((len(series) + 2) // 3), 8.0, 8.0
    pw, ph = width - left - right, height - bottom - top

    def to(x, y):
        return round(left + (x - x0) / (x1 - x0) * pw, 2), round(bottom + (y - y0) / (y1 - y0) * ph, 2)

    d = Drawing(width, height)
    grey = colors.HexColor("#888888")
    d.add(Line(left, bottom, left + pw, bottom, strokeColor=grey, strokeWidth=0.6))
    d.add(Line(left, bottom, left, bottom + ph, strokeColor=grey, strokeWidth=0.6))
    for v in _ticks(x0, x1):
        x, _ = to(v, y0)
        d.add(Line(x, bottom, x, bottom - 3, strokeColor=grey, strokeWidth=0.5))
        d.add(String(x, bottom - 11, f"{v:g}", fontName=FONT, fontSize=6.5, textAnchor="middle"))
    for v in _ticks(y0, y1):
        _, y = to(x0, v)
        d.add(Line(left - 3, y, left, y, strokeColor=grey, strokeWidth=0.5))
        d.add(String(left - 5, y - 2, f"{v:g}", fontName=FONT, fontSize=6.5, textAnchor="end"))
    d.add(String(left + pw / 2, bottom - 22, x_label, fontName=FONT, fontSize=7, textAnchor="middle"))
    d.add(String(4, bottom + ph + 1, y_label, fontName=FONT, fontSize=7))
    for k, (name, colour, s) in enumerate(series):
        flat = [c for p in s for c in to(*p)]
        d.add(PolyLine(flat, strokeColor=colors.HexColor(colour), strokeWidth=1.0))
        lx, ly = left + (k % 3) * pw / 3, bottom - 34 - 11 * (k // 3)
        d.add(Line(lx, ly + 2.5, lx + 14, ly + 2.5, strokeColor=colors.HexColor(colour), strokeWidth=1.5))
        d.add(String(lx + 18, ly, name, fontName=FONT, fontSize=6.5))
    return d


def _ticks(lo, hi, n=6):
    """Round tick values (1, 2 or 5 × 10^k apart) between lo and hi."""
    import math

    span = hi - lo
    raw = span / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw * (1 - 1e-9))
    first = math.ceil(lo / step - 1e-9) * step
    out, v = [], first
    while v <= hi + 1e-9 * max(1.0, abs(hi)):
        out.append(round(v, 10) + 0.0)
        v += step
    return out


def document(title: str, author: str, story) -> bytes:
    """The PDF bytes of ``story`` (a list of flowables) on A4, invariant, with page numbers."""
    from reportlab.lib.pagesizes import A4
    from reportlab.platypus import SimpleDocTemplate

    buf = io.BytesIO()

    def footer(canvas, doc):
        canvas.saveState()
        canvas.setFont(FONT, 7)
        canvas.setFillColorRGB(0.35, 0.35, 0.35)
        canvas.drawString(PAGE_MARGIN_PT, 20, f"{title} — assembly sheet")
        canvas.drawRightString(A4[0] - PAGE_MARGIN_PT, 20, f"page {doc.page}")
        canvas.restoreState()

    doc = SimpleDocTemplate(buf, pagesize=A4, invariant=1, title=f"{title}: assembly sheet", author=author,
                            creator=author, subject="knot-tying fixture", leftMargin=PAGE_MARGIN_PT,
                            rightMargin=PAGE_MARGIN_PT, topMargin=PAGE_MARGIN_PT, bottomMargin=PAGE_MARGIN_PT,
                            initialFontName=FONT, initialFontSize=9)
    doc.build(story, onFirstPage=footer, onLaterPages=footer)
    return buf.getvalue()


def frame_size():
    """(width, height) pt of the text frame on an A4 page."""
    from reportlab.lib.pagesizes import A4

    return A4[0] - 2 * PAGE_MARGIN_PT, A4[1] - 2 * PAGE_MARGIN_PT
