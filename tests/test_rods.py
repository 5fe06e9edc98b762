"""Stage ``rods``: RodPlacement certificates on every library knot, and closed forms."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
import shapely

from conftest import KNOTS, LIBRARY
from pipeline.geom.taut.strings import taut_strings
from pipeline.diagram import diagram
from pipeline.geom.taut.certify import certified_curves
from pipeline.loader import load_knot
from pipeline.params import Printer
from pipeline.rods import rods


def _build(root, name):
    """(spec, diagram, rod set) through the stage table and the session's shared cache."""
    from conftest import stage_values

    spec, values = stage_values(root, name, "rods", keep=("diagram",))
    return spec, values["diagram"], values["rods"]


@pytest.fixture(scope="module", params=LIBRARY)
def built(request, tmp_path_factory):
    return _build(tmp_path_factory.mktemp("rods"), request.param)


def _cell_polygon(rs, cell):
    c = np.asarray(rs.scale_centre)
    return shapely.Polygon((np.asarray(cell.boundary) - c) * rs.scale + c)


def test_scale_is_the_smallest_that_fits_every_cell(built):
    spec, d, rs = built
    disc = spec.fixture["rod_diameter_mm"] / 2 + spec.material["string_diameter_mm"] / 2 + spec.tolerance.clearance_mm
    assert math.isclose(rs.disc_radius_mm, disc)
    assert math.isclose(rs.min_scale, max(disc / c.inscribed_radius_mm for c in d.cells))
    assert rs.scale >= max(1.0, rs.min_scale)
    for cell in d.cells:
        assert cell.inscribed_radius_mm * rs.scale >= disc


def test_one_rod_placed_per_cell_at_its_inscribed_centre(built):
    _, d, rs = built
    assert len(rs.placed) == len(d.cells)
    for cell, centre in zip(d.cells, rs.placed):
        lines = shapely.MultiLineString([s for s in rs.strands])
        assert lines.distance(shapely.Point(centre)) >= rs.disc_radius_mm * (1 - 1e-9)
        assert _cell_polygon(rs, cell).contains(shapely.Point(centre))


def test_rods_stand_in_their_cells_and_discs_are_disjoint(built):
    _, d, rs = built
    for rod in rs.rods:
        assert _cell_polygon(rs, d.cells[rod.cell - 1]).contains(shapely.Point(rod.centre))
    for a, b in itertools.combinations(rs.rods, 2):
        assert math.dist(a.centre, b.centre) >= 2 * rs.disc_radius_mm - 1e-9


def test_doubled_copies_are_far_enough_apart(built):
    spec, _, rs = built
    need = 2 * rs.rod_radius_mm + spec.tolerance.clearance_mm
    for cell, n in rs.doubled:
        copies = [r for r in rs.rods if r.cell == cell]
        assert len(copies) == n >= 2
        for a, b in itertools.combinations(copies, 2):
            assert math.dist(a.centre, b.centre) >= need


def test_every_rod_is_touched_and_unshared_rods_carry_one_pass(built):
    _, _, rs = built
    for rod in rs.rods:
        assert rod.contacts, f"rod {rod.id} is not touched: it should have been removed"
        if rod.id not in rs.shared:
            assert len(rod.contacts) == 1


def test_taut_curve_keeps_the_code_and_every_cell(built):
    spec, d, rs = built
    expected = len(d.crossings) - len(d.strands) + 1
    paths = taut_strings(rs.strands, [r.centre for r in rs.rods], rs.disc_radius_mm)
    assert certified_curves(paths, d.signed_code(), expected, spec.material["string_diameter_mm"] ** 2)
    for p, q in zip(paths, rs.taut):
        assert math.isclose(p.length, q.length, rel_tol=1e-12)


def test_taut_string_is_shorter_than_the_trace(built):
    _, _, rs = built
    for traced, taut in zip(rs.traced_length_mm, rs.taut_length_mm):
        assert taut < traced


def test_removal_is_accounted_for(built):
    _, d, rs = built
    kept_cells = {r.cell for r in rs.rods}
    assert kept_cells | set(rs.removed) == {c.index for c in d.cells}
    assert not kept_cells & set(rs.removed)


@pytest.mark.parametrize("name", [n for n in ("overhand", "figure-eight", "square-knot") if n in LIBRARY])
def test_no_kept_rod_is_superfluous(name, tmp_path):
    """Minimality: removing any one kept rod breaks the cell test or piles passes on a rod."""
    spec, d, rs = _build(tmp_path, name)
    expected = len(d.crossings) - len(d.strands) + 1
    base_shared = len(rs.shared)
    for rod in rs.rods:
        rest = [r.centre for r in rs.rods if r.id != rod.id]
        paths = taut_strings(rs.strands, rest, rs.disc_radius_mm)
        shared = sum(n > 1 for n in np.bincount([c.disc for p in paths for c in p.contacts], minlength=len(rest)))
        ok = certified_curves(paths, d.signed_code(), expected, spec.material["string_diameter_mm"] ** 2)
        assert ok is None or shared > base_shared, f"rod {rod.id} of {name} could go"


def test_length_constraints_make_rods_stationary(tmp_path):
    """Bows (a constraint inside one knot unit) hold their rods still; a spacing between
    knot units (the sounding line) is met by moving whole units, so it pins no rod."""
    for name, expect in (("cloverleaf", True), ("sounding-line", False)):
        if name not in LIBRARY:
            continue
        _, _, rs = _build(tmp_path / name, name)
        assert any(r.stationary for r in rs.rods) is expect, name


def test_thin_rods_need_no_scaling_and_huge_rods_do_not_fit_four_beds():
    """A knot larger than the bed is no error (its fixtures print as tiles) up to four beds
    a side (rods.MAX_BEDS_A_SIDE); beyond that the rods stage refuses it."""
    spec = load_knot("overhand", KNOTS)
    d = diagram(spec.drawing(), spec.tolerance)
    thin = rods(d, spec.drawing(), spec.material, dataclasses.replace(spec.fixture, rod_diameter_mm=2.0), spec.tolerance,
                spec.printer)
    assert thin.scale == pytest.approx(1.001)
    from pipeline.errors import KnotError

    huge = dataclasses.replace(spec.fixture, rod_diameter_mm=30.0)
    over_one_bed = rods(d, spec.drawing(), spec.material, huge, spec.tolerance, Printer(bed_mm=(100.0, 100.0, 100.0)))
    size = np.ptp(np.vstack([np.asarray(s) for s in over_one_bed.strands]), axis=0) + 30.0
    assert max(size) > 100.0  # larger than that bed, and built
    with pytest.raises(KnotError, match=r"larger than 4 × 4 tiles of the 25 × 25 mm bed"):
        rods(d, spec.drawing(), spec.material, huge, spec.tolerance, Printer(bed_mm=(25.0, 25.0, 100.0)))


def test_removal_trials_flip_only_the_rods_they_change(tmp_path, monkeypatch):
    """A removal trial's cell test flips only the shared rods whose passes the removal moved
    (pipeline.rods._changed_rods), and its taut solve starts from the rods' last paths
    (pipeline.rods._warm_anchors): on a chain of six overhands (beyond the exhaustive
    search's 64 orders, where the trials fail 11 times) the rods, contacts and taut paths
    are to the bit those of cold solves searched with every flip, and fewer orders are tried."""
    import sys

    from conftest import REPO
    import pipeline.rods as rods_mod
    import pipeline.geom.taut.certify as certify

    sys.path.insert(0, str(REPO / "tools"))
    import chain
    import knotgen

    (tmp_path / "defaults.yaml").write_bytes((REPO / "knots" / "defaults.yaml").read_bytes())
    (tmp_path / "chain-6.yaml").write_text(knotgen.knot_yaml(chain.chain_knot(6), "tools/chain.py 6"))
    spec = load_knot("chain-6", tmp_path)
    d = diagram(spec.drawing(), spec.tolerance)
    checks = []
    real = certify.check_signed_code
    monkeypatch.setattr(certify, "check_signed_code", lambda *a, **k: checks.append(1) or real(*a, **k))

    def run():
        checks.clear()
        rs = rods(d, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
        return (rs.removed, rs.doubled, rs.shared, [(r.cell, r.centre, r.contacts) for r in rs.rods],
                rs.taut_length_mm, [p.to_dict() for p in rs.taut]), len(checks)

    local, local_checks = run()
    monkeypatch.setattr(rods_mod, "_changed_rods", lambda *a: None)
    monkeypatch.setattr(rods_mod, "_warm_anchors", lambda *a: None)   # and every trial solved cold
    every, every_checks = run()
    assert local == every
    assert local_checks < every_checks


def test_changed_rods_are_those_whose_passes_moved():
    from types import SimpleNamespace as NS

    from pipeline.geom.taut.certify import OrderMemo
    from pipeline.rods import _changed_rods

    def path(*arcs):   # arcs: (disc, rod id, start angle), on unit circles at (rod id, 0)
        pieces = [NS(centre=(float(r), 0.0), radius=1.0, start_angle=a, sweep=1.0) for _, r, a in arcs]
        return NS(pieces=pieces, contacts=[NS(disc=d, piece=n) for n, (d, _, _) in enumerate(arcs)])

    before = [path((0, 10, 0.0), (1, 11, 0.5), (2, 12, 1.0)), path((1, 11, 2.0), (2, 12, 2.5))]
    after = [path((0, 10, 0.1), (1, 12, 1.0)), path((1, 12, 2.5))]                    # rod 11 gone
    memo = OrderMemo()
    memo.order = {1: ((0, 1), (1, 0)), 2: ((0, 2), (1, 1))}
    memo.hint = dict(memo.order)
    assert _changed_rods([10, 11, 12], before, memo, [10, 12], after) == {0}           # rod 10's arc moved
    memo.hint = {1: ((0, 1), (1, 0)), 2: ((1, 1), (0, 2))}                             # rod 12 certified flipped
    assert _changed_rods([10, 11, 12], before, memo, [10, 12], after) == {0, 1}
    memo.hint = None
    assert _changed_rods([10, 11, 12], before, memo, [10, 12], after) is None


def test_warm_anchors_keep_the_contacts_on_rods_still_there():
    from types import SimpleNamespace as NS

    from pipeline.rods import _warm_anchors

    def path(*contacts):   # (disc, side, sweep)
        pieces = [NS(sweep=w) for _, _, w in contacts]
        return NS(pieces=pieces, contacts=[NS(disc=d, side=s, piece=n) for n, (d, s, _) in enumerate(contacts)])

    paths = [path((0, "ccw", 1.0), (1, "cw", -0.5), (2, "ccw", 2.0)), path((2, "cw", -1.5))]
    # rods 4, 7, 9 before; rod 7 removed: 4 → disc 0, 9 → disc 1
    assert _warm_anchors([4, 7, 9], paths, (4, 9)) == [((0, 1, 1.0), (1, 1, 2.0)), ((1, -1, -1.5),)]
