"""The stage previews can be read (issue #14): a scale bar on every drawing, legends
that name exactly what is drawn, captions from the drawing's data, labels that do not
overlap, dimensions on the fixture plans, and plain portable SVG.

The drawings come from the export stage's bytes (what the build writes), through the
test session's shared stage cache (see conftest).
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import stage_values
from pipeline.svg_labels import LabelPlacer, boxes_overlap, text_box

SVG = "{http://www.w3.org/2000/svg}"
KNOT_NAMES = ("overhand", "figure-eight", "cloverleaf", "sounding-line", "shoelace", "double-coin-tilted")
# SMIL animation elements are skipped by the sheet (the PDF shows the start) and played by browsers
PORTABLE = {"svg", "title", "rect", "path", "circle", "text", "g", "line", "polyline", "polygon", "animate",
            "animateTransform"}


@pytest.fixture(scope="module")
def previews(tmp_path_factory):
    """knot → {preview name: parsed root}, from each knot's export stage."""
    root = tmp_path_factory.mktemp("previews")
    out = {}
    for name in KNOT_NAMES:
        encoded = stage_values(root / name, name, "export")[1]["export"]
        out[name] = {rel.split("/")[1][:-4]: ET.fromstring(data) for rel, data in encoded.files
                     if rel.startswith("previews/")}
    return out


def _all(previews):
    return [(k, name, root) for k, drawings in sorted(previews.items()) for name, root in sorted(drawings.items())]


def _drawn_and_legend(root):
    """(data-key values of drawn elements, data-legend values), legend swatches excluded."""
    drawn, legend = set(), set()

    def walk(node, in_legend):
        if node.get("data-legend"):
            legend.add(node.get("data-legend"))
            in_legend = True
        if node.get("data-key") and not in_legend:
            drawn.add(node.get("data-key"))
        for child in node:
            walk(child, in_legend)

    walk(root, False)
    return drawn, legend


def _label_boxes(root):
    """(text, (x0, y0, x1, y1)) of every placed label, estimated as the placer does."""
    boxes = []
    for node in root.iter():
        if node.get("class") != "label":
            continue
        if node.tag == SVG + "text":
            size = float(node.get("font-size"))
            w, h = text_box(node.text or "", size)
            x, cy = float(node.get("x")), float(node.get("y")) - size * 0.35
            x0 = {"start": x, "end": x - w}.get(node.get("text-anchor"), x - w / 2)
            boxes.append((node.text, (x0, cy - h / 2, x0 + w, cy + h / 2)))
        else:
            shape, text = node[0], node[1].text
            if shape.tag == SVG + "circle":
                cx, cy, r = (float(shape.get(a)) for a in ("cx", "cy", "r"))
                boxes.append((text, (cx - r, cy - r, cx + r, cy + r)))
            else:
                x, y, w, h = (float(shape.get(a)) for a in ("x", "y", "width", "height"))
                boxes.append((text, (x, y, x + w, y + h)))
    return boxes


def test_every_legend_entry_is_drawn_and_every_drawn_kind_is_in_the_legend(previews):
    for knot, name, root in _all(previews):
        drawn, legend = _drawn_and_legend(root)
        assert drawn, (knot, name)
        assert legend == drawn, (knot, name, "legend without drawing:", legend - drawn, "drawn, no legend:",
                                 drawn - legend)


def test_every_drawing_has_a_round_scale_bar(previews):
    for knot, name, root in _all(previews):
        bars = [g for g in root.iter(SVG + "g") if g.get("data-scale-bar")]
        if name == "pull":  # a chart: its rope-length axis is ticked in mm instead
            assert not bars and any(g.get("data-axis") == "mm" for g in root.iter(SVG + "g")), knot
            continue
        assert len(bars) == 1, (knot, name)
        length = float(bars[0].get("data-scale-bar"))
        mantissa = length / 10 ** math.floor(math.log10(length))
        assert round(mantissa, 6) in (1.0, 2.0, 5.0), (knot, name, length)
        assert length <= 0.2 * float(root.get("viewBox").split()[2]), (knot, name, length)
        assert f"{length:g} mm" in "".join(t.text or "" for t in bars[0].iter(SVG + "text"))


def test_labels_do_not_overlap(previews):
    for knot, name, root in _all(previews):
        boxes = _label_boxes(root)
        for (ta, a), (tb, b) in itertools.combinations(boxes, 2):
            assert not boxes_overlap(a, b, 1e-3), (knot, name, ta, tb, a, b)


def test_svgs_stay_plain_for_the_sheet(previews):
    for knot, name, root in _all(previews):
        tags = {node.tag.removeprefix(SVG) for node in root.iter()}
        assert tags <= PORTABLE, (knot, name, tags - PORTABLE)
        assert root.find(SVG + "style") is None


def _caption(root) -> str:
    return " ".join(t.text for t in root.iter(SVG + "text") if t.get("fill") == "#444444")


def test_captions_say_what_is_drawn(previews):
    rods = _caption(previews["overhand"]["rods"])
    assert "3 cells, 5 rods: 2 single" in rods and "3 copies of split rods" in rods and "placed" not in rods
    layout = _caption(previews["cloverleaf"]["layout"])
    assert "squares" not in layout and "cut axis" not in layout
    pull = _caption(previews["overhand"]["pull"])
    assert "no rod moves" in pull and "pull is zero" in pull and "falls" not in pull
    assert "falls monotonically" in _caption(previews["shoelace"]["pull"])
    _, legend = _drawn_and_legend(previews["figure-eight"]["arrangement"])
    assert "rod" not in legend and {"bolt", "key", "air", "hole"} <= legend
    _, legend = _drawn_and_legend(previews["shoelace"]["arrangement"])
    assert {"rod", "dovetail", "tile-joint", "cut-outer"} <= legend


def test_fixture_plans_carry_their_key_dimensions(previews):
    for knot in ("overhand", "figure-eight", "shoelace"):
        root = previews[knot]["arrangement"]
        labels = [t for t, _ in _label_boxes(root)]
        caption = _caption(root)
        x, y = caption.split("fixture, ")[1].split(" mm")[0].split(" × ")[:2]
        values = [float(t) for t in labels if t.replace(".", "").isdigit()]
        for size in (float(x), float(y)):  # the caption rounds to whole mm
            assert any(abs(v - size) <= 0.5 for v in values), (knot, size, labels)
        assert any(t.startswith("channel ") for t in labels), knot
        assert sum(t.replace(".", "").isdigit() for t in labels) >= 4, knot  # the spacing chain
    for knot in ("cloverleaf", "shoelace", "double-coin-tilted"):
        labels = [t for t, _ in _label_boxes(previews[knot]["drive"])]
        assert sum(": track " in t for t in labels) >= 4, knot
    assert "heights ×" in _caption(previews["shoelace"]["arrangement"])  # a wide block's elevation is scaled


def test_placer_is_greedy_in_order_and_keeps_labels_apart():
    placer = LabelPlacer((0.0, 0.0, 100.0, 100.0))
    first, _ = placer.place((50.0, 50.0), 10.0, 4.0)
    assert first == pytest.approx((50.0, 48.0))  # straight above the anchor, touching it
    boxes = [placer.boxes[0]]
    for _ in range(12):
        placer.place((50.0, 50.0), 10.0, 4.0)
        boxes.append(placer.boxes[-1])
    for a, b in itertools.combinations(boxes, 2):
        assert not boxes_overlap(a, b)
    again = LabelPlacer((0.0, 0.0, 100.0, 100.0))
    centres = [c for _ in range(13) for c in again.place((50.0, 50.0), 10.0, 4.0)[0]]
    assert centres == pytest.approx([c for b in boxes for c in ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)])


def test_scale_bar_length_is_round():
    from pipeline.svg import nice_length

    assert [nice_length(e) for e in (40.0, 99.0, 110.6, 260.0, 483.0)] == [5.0, 10.0, 20.0, 50.0, 50.0]


def test_a_caption_wraps_alike_on_either_side_of_an_integer_line_width():
    """Previews size their font to the drawing (font = size / 55 for a plan wider than
    tall), so the characters per line come out at 100 to the last bit; one ulp either
    way must not wrap a word earlier."""
    from pipeline.svg import Frame

    caption = " ".join(["a" * 10] + ["b" * 9] * 30)  # its first line is 100 characters long
    pages = set()
    for size in (110.0, 137.5, 261.3):
        font = size / 55.0
        for f in (np.nextafter(font, 0.0), font, np.nextafter(font, 10.0)):
            frame = Frame(((0.0, 0.0), (size, size / 2)), margin=size * 0.06)
            lines = [t.text for t in ET.fromstring(frame.render("t", caption, float(f), scale=False))
                     .iter("{http://www.w3.org/2000/svg}text") if t.text and set(t.text) <= set("ab ")]
            pages.add((size, tuple(lines)))
        assert len({p for p in pages if p[0] == size}) == 1, size
        assert len(lines[0]) == 100  # wrapped at 100 characters, not 99
