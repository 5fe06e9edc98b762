"""The stage previews (SVG bytes from :mod:`pipeline.svg`) as reportlab Drawings, for the
assembly sheet.

The previews use a small, fixed part of SVG, written by :mod:`pipeline.svg` and its
template: one ``<svg>`` with a size in mm and a viewBox, and inside it ``<g>``,
``<rect>``, ``<circle>``, ``<path>`` (M, L and Z only), ``<line>``, ``<polyline>``,
``<polygon>`` and ``<text>`` (a single run,
``text-anchor`` and ``font-weight``), painted by ``fill``, ``stroke``, ``stroke-width``,
``stroke-dasharray``, ``stroke-linecap``, ``stroke-linejoin`` and the two opacities;
``<title>`` and the animations draw nothing (the PDF shows their start, as the
attributes say). That part is drawn here directly, with
SVG's defaults (fill black, no stroke, a group's paint inherited), where svglib, a
general SVG reader, spent most of the sheet stage parsing styles (0.75 s of the
cloverleaf's 1.9 s). Anything outside that part raises ``ValueError``, so a preview
that grows a new kind of element fails the build instead of drawing wrongly.

Every text is set in the sheet's embedded DejaVu Sans (bold where ``font-weight`` is
bold), whatever family the SVG names, so no system font is looked up.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

NS = "{http://www.w3.org/2000/svg}"
MM_PT = 72.0 / 25.4
PAINT = ("fill", "stroke", "stroke-width", "stroke-dasharray", "stroke-linecap", "stroke-linejoin",
         "fill-opacity", "stroke-opacity", "font-size", "font-weight", "text-anchor", "font-family")
SVG_DEFAULTS = {"fill": "#000000", "stroke": "none", "stroke-width": "1", "stroke-dasharray": "none",
                "stroke-linecap": "butt", "stroke-linejoin": "miter", "fill-opacity": "1", "stroke-opacity": "1",
                "font-size": "16", "font-weight": "normal", "text-anchor": "start"}
SILENT = ("title", "animate", "animateTransform", "desc", "metadata")  # a PDF shows an animation's start
CAPS = {"butt": 0, "round": 1, "square": 2}
JOINS = {"miter": 0, "round": 1, "bevel": 2}
ANCHORS = ("start", "middle", "end")
_PATH_TOKEN = re.compile(r"[MLZz]|-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def svg_drawing(data: bytes, font: str, font_bold: str):
    """A preview's SVG bytes as a reportlab Drawing of its size (pt), y up.

    ``font`` and ``font_bold``: registered reportlab font names for the texts.
    Raises ValueError on SVG outside the previews' part (module docstring).
    """
    from reportlab.graphics.shapes import Drawing, Group

    root = ET.fromstring(data)
    if root.tag != NS + "svg":
        raise ValueError(f"a preview is not an SVG document (root <{root.tag}>)")
    vb = [float(v) for v in root.get("viewBox", "").replace(",", " ").split()]
    if len(vb) != 4 or vb[2] <= 0 or vb[3] <= 0:
        raise ValueError("a preview SVG has no usable viewBox")
    width, height = (_length_pt(root.get(k), vb[2 + i]) for i, k in enumerate(("width", "height")))
    sx, sy = width / vb[2], height / vb[3]
    top = Group(transform=(sx, 0, 0, -sy, -vb[0] * sx, height + vb[1] * sy))
    paint = dict(SVG_DEFAULTS)
    paint.update({k: root.get(k) for k in PAINT if root.get(k) is not None})
    for child in root:
        _draw(child, paint, top, font, font_bold)
    drawing = Drawing(width, height)
    drawing.add(top)
    return drawing


def _length_pt(text, fallback: float) -> float:
    if text is None:
        return fallback
    m = re.fullmatch(r"\s*([-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)\s*(mm|pt|px)?\s*", text)
    if not m:
        raise ValueError(f"a preview SVG has a size the sheet cannot read: {text!r}")
    return float(m.group(1)) * {"mm": MM_PT, "pt": 1.0, "px": 0.75, None: 0.75}[m.group(2)]


def _draw(el, inherited, group, font, font_bold) -> None:
    from reportlab.graphics.shapes import Circle, Group, Rect

    tag = el.tag[len(NS):] if el.tag.startswith(NS) else el.tag
    if tag in SILENT:
        return
    if el.get("transform") is not None or el.get("style") is not None:
        raise ValueError(f"a preview SVG's <{tag}> has a transform or a style attribute, which the sheet does not draw")
    paint = dict(inherited)
    paint.update({k: el.get(k) for k in PAINT if el.get(k) is not None})
    if tag == "g":
        sub = Group()
        for child in el:
            _draw(child, paint, sub, font, font_bold)
        if sub.contents:
            group.add(sub)
        return
    if tag == "rect":
        shape = Rect(_f(el, "x", 0.0), _f(el, "y", 0.0), _f(el, "width"), _f(el, "height"))
    elif tag == "circle":
        shape = Circle(_f(el, "cx", 0.0), _f(el, "cy", 0.0), _f(el, "r"))
    elif tag == "path":
        shape = _path(el.get("d", ""))
    elif tag == "line":
        shape = _polyline([_f(el, k, 0.0) for k in ("x1", "y1", "x2", "y2")], closed=False)
        paint["fill"] = "none"  # a line has no inside
    elif tag in ("polyline", "polygon"):
        xy = [float(v) for v in el.get("points", "").replace(",", " ").split()]
        if len(xy) % 2:
            raise ValueError(f"a preview SVG's <{tag}> has an odd number of coordinates")
        shape = _polyline(xy, closed=tag == "polygon")
    elif tag == "text":
        group.add(_text(el, paint, font, font_bold))
        return
    else:
        raise ValueError(f"a preview SVG has a <{tag}> element, which the sheet does not draw")
    _paint(shape, paint)
    group.add(shape)


def _f(el, name, default=None) -> float:
    value = el.get(name)
    if value is None:
        if default is None:
            raise ValueError(f"a preview SVG's <{el.tag[len(NS):]}> lacks {name}")
        return default
    return float(value)


def _path(d: str):
    from reportlab.graphics.shapes import Path

    if not re.fullmatch(r"[MLZz0-9eE.+\-\s,]*", d):
        raise ValueError(f"a preview SVG has a path command the sheet does not draw: {d[:40]!r}")
    path = Path()
    tokens = _PATH_TOKEN.findall(d)
    k, command = 0, None
    while k < len(tokens):
        t = tokens[k]
        if t in "MLZz":
            command = t.upper()
            k += 1
            if command == "Z":
                path.closePath()
            continue
        if command not in ("M", "L") or k + 1 >= len(tokens):
            raise ValueError(f"a preview SVG has a path the sheet cannot read near {t!r}")
        x, y = float(tokens[k]), float(tokens[k + 1])
        (path.moveTo if command == "M" else path.lineTo)(x, y)
        command = "L" if command == "M" else command  # further pairs after M are lines
        k += 2
    return path


def _polyline(xy, closed: bool):
    """A Path through the points of the flat list ``xy`` (x0, y0, x1, y1, ...)."""
    from reportlab.graphics.shapes import Path

    path = Path()
    for i in range(0, len(xy), 2):
        (path.lineTo if i else path.moveTo)(xy[i], xy[i + 1])
    if closed and xy:
        path.closePath()
    return path


def _colour(value, opacity):
    from reportlab.lib import colors

    if value is None or value == "none":
        return None
    if not re.fullmatch(r"#[0-9a-fA-F]{6}", value):
        raise ValueError(f"a preview SVG has a colour the sheet cannot read: {value!r}")
    c = colors.HexColor(value)
    return c if float(opacity) >= 1.0 else colors.Color(c.red, c.green, c.blue, alpha=float(opacity))


def _paint(shape, paint) -> None:
    shape.fillColor = _colour(paint["fill"], paint["fill-opacity"])
    shape.strokeColor = _colour(paint["stroke"], paint["stroke-opacity"])
    shape.strokeWidth = float(paint["stroke-width"])
    shape.strokeLineCap = CAPS[paint["stroke-linecap"]]
    shape.strokeLineJoin = JOINS[paint["stroke-linejoin"]]
    dash = paint["stroke-dasharray"]
    shape.strokeDashArray = None if dash == "none" else [float(v) for v in dash.replace(",", " ").split()]


def _text(el, paint, font, font_bold):
    from reportlab.graphics.shapes import Group, String

    if len(el):
        raise ValueError("a preview SVG's <text> has child elements, which the sheet does not draw")
    anchor = paint["text-anchor"]
    if anchor not in ANCHORS:
        raise ValueError(f"a preview SVG has text-anchor {paint['text-anchor']!r}, which the sheet does not draw")
    bold = paint["font-weight"] in ("bold", "bolder", "600", "700", "800", "900")
    s = String(0, 0, el.text or "", fontName=font_bold if bold else font, fontSize=float(paint["font-size"]),
               textAnchor=anchor, fillColor=_colour(paint["fill"], paint["fill-opacity"]))
    # the drawing is y-down; a text is set upright at its anchor point
    return Group(s, transform=(1, 0, 0, -1, _f(el, "x", 0.0), _f(el, "y", 0.0)))
