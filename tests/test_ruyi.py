"""tools/ruyi.py, the Ruyi knot composed from the cloverleaf (issue #15): its drawing loads,
has 64 crossings in four cloverleaf units, and every unit's own code is the cloverleaf's."""

from __future__ import annotations

import shutil
import sys

import pytest

from conftest import KNOTS, REPO
from pipeline.diagram import diagram
from pipeline.loader import load_knot

sys.path.insert(0, str(REPO / "tools"))

import ruyi  # noqa: E402


def _pattern(tokens):
    """A code up to relabelling: labels renumbered by first meeting, signs kept."""
    label: dict = {}
    return [f"{label.setdefault(t[:-1], len(label) + 1)}{t[-1]}" for t in tokens]


@pytest.fixture(scope="module")
def composed(tmp_path_factory):
    knots = tmp_path_factory.mktemp("ruyi")
    shutil.copy(KNOTS / "defaults.yaml", knots / "defaults.yaml")
    text = ruyi.ruyi_yaml()
    (knots / "ruyi.yaml").write_text(text, encoding="utf-8")
    spec = load_knot("ruyi", knots)
    return text, spec, diagram(spec.drawing(), spec.tolerance)


def test_the_generator_is_deterministic(composed):
    assert composed[0] == ruyi.ruyi_yaml()


def test_four_cloverleaf_units_sixty_four_crossings(composed):
    """The loader accepted the code against the drawing; the diagram finds the three copies
    as atomic units of 16 crossings inside the whole knot's 64."""
    _, spec, d = composed
    assert len(d.crossings) == 64 and len(spec.strands) == 1
    atomic = [u for u in d.units if u.atomic]
    assert len(atomic) == 3 and all(len(u.labels) == 16 for u in atomic)
    assert any(not u.atomic and len(u.labels) == 64 for u in d.units)


def test_every_unit_keeps_the_cloverleaf_code(composed):
    """Each copy's stretch of the code, and unit 4's own visits with the copies taken out,
    are the cloverleaf's signed Gauss code up to relabelling (walked forwards or back)."""
    _, spec, d = composed
    clover = load_knot("cloverleaf", KNOTS).strands[0].gauss
    want = _pattern([v.token for v in clover])
    back = _pattern([v.token for v in reversed(clover)])
    visits = [v.token for v in spec.strands[0].gauss]
    copies = set()
    for u in (u for u in d.units if u.atomic):
        stretch = visits[u.first:u.last + 1]
        assert _pattern(stretch) in (want, back)
        copies |= set(u.labels)
    unit4 = [t for t in visits if int(t[:-1]) not in copies]
    assert _pattern(unit4) == want


def test_constraints_name_each_bow_and_link(composed, tmp_path):
    """Three bows per copy at 200 mm (and, asked, a link into each copy), each between two
    visits of the code, in string order."""
    _, spec, _ = composed
    shutil.copy(KNOTS / "defaults.yaml", tmp_path / "defaults.yaml")
    (tmp_path / "ruyi.yaml").write_text(ruyi.ruyi_yaml(link_mm=150.0), encoding="utf-8")
    linked = load_knot("ruyi", tmp_path)
    order = [v.token for v in spec.strands[0].gauss]
    for knot, links in ((spec, 0), (linked, 3)):
        cs = [c for c in knot.constraints if hasattr(c, "length_mm")]
        assert sorted(c.length_mm for c in cs) == [150.0] * links + [200.0] * 9
        for c in cs:
            assert order.index(c.from_visit) < order.index(c.to_visit)
