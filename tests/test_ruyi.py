"""tools/ruyi.py, the Ruyi knot composed from the cloverleaf (issue #15): its drawing loads,
has 64 crossings in four cloverleaf units, and every unit's own code is the cloverleaf's."""

from __future__ import annotations

import shutil
import sys

import numpy as np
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


@pytest.fixture(scope="module")
def ruyi_rods(composed):
    from pipeline.rods import rods

    _, spec, d = composed
    return rods(d, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)


def test_unit_four_is_the_host_of_the_three_copies(composed):
    """The host is the 16 crossings no copy holds: unit 4 (a chain or the cloverleaf has none)."""
    from pipeline.compound import host_labels

    _, spec, d = composed
    host = host_labels(d)
    copies = set().union(*(set(u.labels) for u in d.units if u.atomic))
    assert len(host) == 16 and host.isdisjoint(copies) and host | copies == {c.label for c in d.crossings}
    clover = load_knot("cloverleaf", KNOTS)
    assert host_labels(diagram(clover.drawing(), clover.tolerance)) == set()


def test_the_host_goes_last_and_its_rods_with_it(composed, ruyi_rods):
    """Each copy's rods stand in cells of that copy's crossings only and go with it; the
    rest go with the host (index 3), which tightens last, after the deepest copy."""
    from pipeline.layout.motion import tightening_groups
    from pipeline.layout.tight import WorkingFrame
    from pipeline.layout.units import rod_units, unit_scalings

    _, spec, d = composed
    atomic = [u for u in d.units if u.atomic]
    units = unit_scalings(d, ruyi_rods, WorkingFrame(ruyi_rods), [np.asarray(s) for s in ruyi_rods.strands])
    rod_unit = rod_units(d, ruyi_rods, units)
    assert set(rod_unit.values()) == {0, 1, 2, 3}
    for r in ruyi_rods.rods:
        cell = set(d.cells[r.cell - 1].crossings)
        n = rod_unit[r.id]
        assert (cell <= set(atomic[n].labels)) if n < 3 else not any(cell <= set(u.labels) for u in atomic)
    groups = tightening_groups(d, ruyi_rods, set(), rod_unit, sorted(rod_unit))
    assert [t for t, _ in groups] == [1 / 3, 2 / 3, 1.0]
    assert {rod_unit[i] for i in groups[-1][1]} == {3} and 3 not in {rod_unit[i] for _, g in groups[:-1] for i in g}


def test_one_centre_scales_the_whole_knot_uniformly(ruyi_rods):
    """The host knot's loose scaling: every point and rod about the tight rods' centroid."""
    from pipeline.geom.deform import displacements
    from pipeline.layout.units import one_centre

    tight = {r.id: np.asarray(r.centre) for r in ruyi_rods.rods}
    strands = [np.asarray(s) for s in ruyi_rods.strands]
    units, rod_unit = one_centre(tight, strands)
    c = np.mean(list(tight.values()), axis=0)
    lam = 1.8
    scaled = [type(u)(u.strand, u.s0, u.s1, u.centre, lam) for u in units]
    moved = strands[0] + displacements(strands[0], scaled)
    assert np.allclose(moved, c + lam * (strands[0] - c), atol=1e-9)
    assert set(rod_unit.values()) == {0}


def test_cloverleaf_units_are_one_scaling_about_one_centre():
    """A knot without a host keeps its scalings: one unit, the whole strand."""
    from pipeline.layout.tight import WorkingFrame
    from pipeline.layout.units import rod_units, unit_scalings
    from pipeline.rods import rods

    spec = load_knot("cloverleaf", KNOTS)
    d = diagram(spec.drawing(), spec.tolerance)
    rs = rods(d, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
    units = unit_scalings(d, rs, WorkingFrame(rs), [np.asarray(s) for s in rs.strands])
    assert len(units) == 1 and set(rod_units(d, rs, units).values()) == {0}


def test_the_library_file_is_what_the_generator_writes(composed):
    """knots/ruyi.yaml is `python tools/ruyi.py`, byte for byte."""
    assert (KNOTS / "ruyi.yaml").read_text(encoding="utf-8") == composed[0]
