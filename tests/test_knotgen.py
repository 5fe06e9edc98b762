"""Tests of the authoring tools tools/knotgen.py and tools/chain.py (no build)."""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tools"))

import chain  # noqa: E402
import knotgen  # noqa: E402

from pipeline.diagram import diagram  # noqa: E402
from pipeline.loader import load_knot  # noqa: E402


def trefoil_controls(cut: float = 0.9, samples: int = 30) -> list:
    """The overhand: the trefoil x = sin t + 2 sin 2t, y = cos t − 2 cos 2t cut open at t = π, its tails
    led out to the lower left and right (units of 14 mm)."""
    ts = np.linspace(3 * math.pi - cut, math.pi + cut, samples + 1)
    knot = [(math.sin(t) + 2 * math.sin(2 * t), math.cos(t) - 2 * math.cos(2 * t)) for t in ts]
    return [(14 * x, 14 * y) for x, y in [(-2.6, -3.6)] + knot + [(2.6, -3.6)]]


def overhand(signs: str = "+-+-+-") -> dict:
    return {"name": "overhand-test", "title": "Overhand (test)", "size_mm": 80, "mm_per_px": 0.2,
            "strands": [{"id": "a", "controls": trefoil_controls(), "signs": signs}], "derivation": "test"}


def library(tmp_path: Path) -> Path:
    knots = tmp_path / "knots"
    knots.mkdir()
    shutil.copyfile(REPO / "knots" / "defaults.yaml", knots / "defaults.yaml")
    return knots


def test_trefoil_gives_three_crossings_and_the_overhand_code():
    """Hand-checked: walking the open trefoil meets its crossings in the order 1 2 3 1 2 3."""
    _, drawing = knotgen.drawing_of(overhand())
    assert len(drawing.crossings) == 3
    assert knotgen.gauss_codes(drawing, ["+-+-+-"]) == ["1+ 2- 3+ 1- 2+ 3-"]
    assert min(drawing.angles_deg) > 45


def test_generated_overhand_loads_and_matches_its_drawing(tmp_path):
    knots = library(tmp_path)
    (knots / "overhand-test.yaml").write_text(knotgen.knot_yaml(overhand(), "test"), encoding="utf-8")
    knot = load_knot("overhand-test", knots)
    d = diagram(knot, knot.tolerance)
    assert len(d.crossings) == 3 and len(d.cells) == 3
    steps = np.hypot(*np.diff(np.array(knot.strands[0].points_px) * knot.mm_per_px, axis=0).T)
    assert 0.95 <= steps.min() and steps.max() <= 1.8  # the library's trace spacing (mm)


def test_same_description_same_bytes():
    assert knotgen.knot_yaml(overhand(), "test") == knotgen.knot_yaml(overhand(), "test")


def test_signs_must_give_each_crossing_one_over_and_one_under():
    _, drawing = knotgen.drawing_of(overhand())
    with pytest.raises(knotgen.DrawingError, match="on both of its passes"):
        knotgen.gauss_codes(drawing, ["++-+-+"])
    with pytest.raises(knotgen.DrawingError, match="passes 6 crossings"):
        knotgen.gauss_codes(drawing, ["+-+-"])


def test_refuses_a_crossing_on_a_vertex():
    a = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 0.0]])
    b = np.array([[30.0, -30.0], [30.0, 30.0]])
    with pytest.raises(knotgen.DrawingError, match="not a regular projection"):
        knotgen.check_drawing([a, b])


def test_refuses_a_tangency_and_a_shallow_crossing():
    x = np.linspace(-60.0, 60.0, 81)
    line = np.column_stack([x, np.zeros_like(x)])
    touching = np.column_stack([x, x ** 2 / 60.0 + 1.0])  # grazes the line without crossing it
    with pytest.raises(knotgen.DrawingError, match="tangency or near miss"):
        knotgen.check_drawing([line, touching])
    dipping = np.column_stack([x, x ** 2 / 60.0 - 1.0])  # crosses it twice at about 8°
    with pytest.raises(knotgen.DrawingError, match="nearly a tangency"):
        knotgen.check_drawing([line, dipping])


def test_points_landing_on_a_crossing_are_slid_off_it():
    """The trefoil's symmetry puts a sample on a crossing from both passes; the result keeps 4 vertex gaps."""
    _, drawing = knotgen.drawing_of(overhand())
    for pts, lst in zip(drawing.points_mm, drawing.passes):
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        for s, _ in lst:
            assert np.min(np.abs(cum - s)) >= knotgen.NUDGE_MARGIN_MM - 1e-9


@pytest.mark.parametrize("n", [1, 2, 4])
def test_chain_has_three_crossings_a_unit_and_loads(tmp_path, n):
    knots = library(tmp_path)
    text = knotgen.knot_yaml(chain.chain_knot(n), f"tools/chain.py {n}")
    (knots / f"chain-{n}.yaml").write_text(text, encoding="utf-8")
    knot = load_knot(f"chain-{n}", knots)
    d = diagram(knot, knot.tolerance)
    assert len(d.crossings) == 3 * n
    code = " ".join(f"{3 * k + 1}+ {3 * k + 2}- {3 * k + 3}+ {3 * k + 1}- {3 * k + 2}+ {3 * k + 3}-" for k in range(n))
    assert " ".join(v.token for v in knot.strands[0].gauss) == code
    assert text == knotgen.knot_yaml(chain.chain_knot(n), f"tools/chain.py {n}")


def test_chain_rows_turn_back():
    """Twelve units make a row of ten and a returning row of two, with no crossing between rows."""
    text = knotgen.knot_yaml(chain.chain_knot(12), "tools/chain.py 12")
    assert "bed_mm:" in text  # wider than the default bed
    assert text.count("\n    gauss:") == 1 and "36-" in text and "37" not in text.split("gauss:")[1]


@pytest.mark.parametrize("path", sorted((REPO / "tools" / "knots").glob("*.py")), ids=lambda p: p.stem)
def test_library_files_are_what_their_descriptions_generate(path):
    """knots/<name>.yaml is `python tools/knotgen.py <name>`, byte for byte."""
    name = path.stem.replace("_", "-")
    text = knotgen.knot_yaml(knotgen.load_description(name), f"tools/knots/{path.name}")
    assert (REPO / "knots" / f"{name}.yaml").read_text(encoding="utf-8") == text


def trefoil_in_space(lift: float = 1.0) -> list:
    """The open trefoil of :func:`trefoil_controls` with its height z = −lift · 14 sin 3t: the standard
    trefoil knot in space, whose projection alternates over and under."""
    ts = np.linspace(3 * math.pi - 0.9, math.pi + 0.9, 31)
    knot = [(14 * (math.sin(t) + 2 * math.sin(2 * t)), 14 * (math.cos(t) - 2 * math.cos(2 * t)),
             -lift * 14 * math.sin(3 * t)) for t in ts]
    return [(-2.6 * 14, -3.6 * 14, 0.0)] + knot + [(2.6 * 14, -3.6 * 14, 0.0)]


def spatial_overhand(controls, signs=None) -> dict:
    strand = {"id": "a", "controls": controls}
    if signs is not None:
        strand["signs"] = signs
    return {"name": "overhand-test", "title": "Overhand (test)", "size_mm": 80, "mm_per_px": 0.2,
            "strands": [strand], "derivation": "test"}


def test_heights_in_space_give_the_trefoil_its_alternating_code():
    """z = −sin 3t is over at t where it is high: the three crossings alternate, and the mirror
    image (z negated) has every sign flipped; the drawing is the plane one's."""
    _, drawing = knotgen.drawing_of(spatial_overhand(trefoil_in_space()))
    assert knotgen.strand_signs(spatial_overhand(trefoil_in_space()), drawing) == ["-+-+-+"]
    _, mirror = knotgen.drawing_of(spatial_overhand(trefoil_in_space(-1.0)))
    assert knotgen.strand_signs(spatial_overhand(trefoil_in_space(-1.0)), mirror) == ["+-+-+-"]
    assert len(drawing.crossings) == 3
    for zs, lst in zip(drawing.heights_mm, drawing.passes):
        assert len(zs) == len(lst) and min(abs(z) for z in zs) > 5  # |14 sin 3t| at the crossings


def test_heights_refuse_a_crossing_left_to_chance_and_disagreeing_signs():
    flat = spatial_overhand(trefoil_in_space(0.05))  # 0.7 mm of height at most: under MIN_LIFT_MM
    _, drawing = knotgen.drawing_of(flat)
    with pytest.raises(knotgen.DrawingError, match="apart in height"):
        knotgen.strand_signs(flat, drawing)
    wrong = spatial_overhand(trefoil_in_space(), signs="+-+-+-")
    _, drawing = knotgen.drawing_of(wrong)
    with pytest.raises(knotgen.DrawingError, match="disagree with its heights"):
        knotgen.strand_signs(wrong, drawing)
    agreeing = spatial_overhand(trefoil_in_space(), signs="-+-+-+")
    assert knotgen.knot_yaml(agreeing, "test").count('gauss: "1- 2+ 3- 1+ 2- 3+"') == 1


def test_a_strand_needs_signs_or_heights():
    knot = overhand()
    del knot["strands"][0]["signs"]
    with pytest.raises(knotgen.DrawingError, match="needs signs"):
        knotgen.knot_yaml(knot, "test")
