"""The sheet's SVG reader (pipeline.sheet.svgdraw): the previews' part of SVG drawn as
reportlab shapes, SVG's defaults and inheritance, and a clear refusal of the rest."""

from __future__ import annotations

import pytest

from pipeline.sheet.svgdraw import MM_PT, svg_drawing

HEAD = ('<svg xmlns="http://www.w3.org/2000/svg" width="{w}mm" height="{h}mm" viewBox="0 0 {w} {h}" '
        'font-family="DejaVu Sans, Arial, sans-serif">')


def doc(body: str, w: float = 100.0, h: float = 50.0) -> bytes:
    return (HEAD.format(w=w, h=h) + "<title>t</title>" + body + "</svg>").encode()


def shapes_of(drawing):
    (top,) = drawing.contents
    return top, list(top.contents)


def test_size_in_mm_becomes_points_and_y_turns_up():
    d = svg_drawing(doc("<rect x='10' y='5' width='20' height='8' fill='#ff0000'/>"), "F", "FB")
    assert d.width == pytest.approx(100 * MM_PT) and d.height == pytest.approx(50 * MM_PT)
    top, (rect,) = shapes_of(d)
    # a user unit is 1 mm; y = 0 (the top in SVG) lands on the drawing's top edge
    a, b, c, dd, e, f = top.transform
    assert (a, b, c) == (pytest.approx(MM_PT), 0, 0) and dd == pytest.approx(-MM_PT)
    assert e == 0 and f == pytest.approx(50 * MM_PT)
    assert (rect.x, rect.y, rect.width, rect.height) == (10, 5, 20, 8)
    assert rect.fillColor.hexval() == "0xff0000" and rect.strokeColor is None  # SVG: no stroke by default


def test_defaults_and_group_inheritance():
    body = ("<g fill='none' stroke='#0000ff' stroke-width='0.5'><circle cx='1' cy='2' r='3'/>"
            "<circle cx='4' cy='5' r='6' fill='#00ff00' stroke-dasharray='1.5 0.5'/></g>"
            "<circle cx='0' cy='0' r='1'/>")
    _, (group, plain) = shapes_of(svg_drawing(doc(body), "F", "FB"))
    first, second = group.contents
    assert first.fillColor is None and first.strokeColor.hexval() == "0x0000ff" and first.strokeWidth == 0.5
    assert second.fillColor.hexval() == "0x00ff00" and second.strokeDashArray == [1.5, 0.5]
    assert (second.cx, second.cy, second.r) == (4, 5, 6)
    assert plain.fillColor.hexval() == "0x000000" and plain.strokeColor is None  # black fill, no stroke


def test_paths_lines_and_polygons():
    body = ("<path d='M1 2 L3 4 L5 6 Z M7 8 L9 10' stroke='#000000' stroke-linecap='round' "
            "stroke-linejoin='round' fill='none'/>"
            "<line x1='0' y1='0' x2='3' y2='4' stroke='#000000'/>"
            "<polygon points='0,0 1,0 1,1' fill='#123456' fill-opacity='0.5'/>")
    _, (path, line, poly) = shapes_of(svg_drawing(doc(body), "F", "FB"))
    assert path.points == [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    assert path.operators == [0, 1, 1, 3, 0, 1]  # moveTo, lineTo, lineTo, closePath, moveTo, lineTo
    assert path.strokeLineCap == 1 and path.strokeLineJoin == 1 and path.fillColor is None
    assert line.points == [0, 0, 3, 4] and line.fillColor is None
    assert poly.operators[-1] == 3 and poly.fillColor.alpha == pytest.approx(0.5)


def test_text_is_set_upright_in_the_sheet_fonts():
    body = ("<text x='10' y='20' font-size='4' text-anchor='middle' font-weight='bold' fill='#333333'>a &amp; b</text>"
            "<text x='1' y='2'>plain</text>")
    _, (bold, plain) = shapes_of(svg_drawing(doc(body), "Regular", "Bold"))
    (s,) = bold.contents
    assert bold.transform == (1, 0, 0, -1, 10, 20)  # upright again inside the y-down drawing
    assert s.text == "a & b" and s.fontName == "Bold" and s.fontSize == 4 and s.textAnchor == "middle"
    (p,) = plain.contents
    assert p.fontName == "Regular" and p.textAnchor == "start" and p.fontSize == 16


@pytest.mark.parametrize("body, what", [
    ("<ellipse cx='1' cy='1' rx='1' ry='2'/>", "<ellipse>"),
    ("<path d='M0 0 C1 1 2 2 3 3'/>", "path command"),
    ("<rect x='0' y='0' width='1' height='1' transform='rotate(3)'/>", "transform"),
    ("<rect x='0' y='0' width='1' height='1' style='fill:red'/>", "style"),
    ("<rect x='0' y='0' width='1' height='1' fill='red'/>", "colour"),
    ("<text x='0' y='0'>a<tspan>b</tspan></text>", "child elements"),
    ("<circle cx='1' cy='1'/>", "lacks r"),
])
def test_what_the_previews_never_use_is_refused(body, what):
    with pytest.raises(ValueError, match=what):
        svg_drawing(doc(body), "F", "FB")


def test_animations_draw_their_start():
    body = ("<circle cx='3' cy='4' r='1' fill='#000000'><animate attributeName='cx' values='3;9' dur='8s'/>"
            "</circle>")
    _, (c,) = shapes_of(svg_drawing(doc(body), "F", "FB"))
    assert (c.cx, c.cy) == (3, 4)
