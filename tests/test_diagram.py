"""Stage ``diagram``: certificates on every library knot, closed-form cases, invariances."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

from conftest import KNOTS, LIBRARY
from pipeline.artifacts import KnotSpec, StrandSpec, Visit
from pipeline.diagram import diagram, knot_units
from pipeline.geom import planar
from pipeline.loader import load_knot, parse_gauss
from pipeline.params import Tolerance

TOL = Tolerance()


def spec_of(points_by_strand, codes, mm_per_px=1.0, name="t") -> KnotSpec:
    strands = tuple(StrandSpec(chr(ord("a") + i), tuple(map(tuple, pts)), parse_gauss(code, ("g",)))
                    for i, (pts, code) in enumerate(zip(points_by_strand, codes)))
    return KnotSpec(name=name, title=name, derivation="test", file=f"{name}.yaml", mm_per_px=mm_per_px, photo=None,
                    strands=strands, constraints=(), material=None, fixture=None, printer=None, tolerance=None)


@pytest.fixture(scope="module", params=LIBRARY)
def library_knot(request):
    spec = load_knot(request.param, KNOTS)
    return spec, diagram(spec.drawing(), spec.tolerance)


# ------------------------------------------------------------- library certificates


def test_code_is_preserved(library_knot):
    spec, d = library_knot
    for strand_spec, strand in zip(spec.strands, d.strands):
        assert strand.visits == tuple(v.token for v in strand_spec.gauss)
        assert list(strand.visit_s) == sorted(strand.visit_s)
    for c in d.crossings:
        over = d.strands[c.over_strand]
        under = d.strands[c.under_strand]
        assert f"{c.label}+" in over.visits and f"{c.label}-" in under.visits


def test_crossings_lie_on_both_passes(library_knot):
    _, d = library_knot
    for c in d.crossings:
        for k, s in ((c.over_strand, c.over_s), (c.under_strand, c.under_s)):
            from pipeline.geom.polyline import cumulative_length, point_at

            pts = d.strands[k].points
            assert np.allclose(point_at(pts, cumulative_length(pts), s), c.position, atol=1e-9)


def test_cell_count_follows_euler(library_knot):
    spec, d = library_knot
    k, s = len(d.crossings), len(d.strands)
    assert k == len({v.label for st in spec.strands for v in st.gauss})
    assert len(d.cells) == k - s + 1


def test_cells_tile_the_bounded_region(library_knot):
    _, d = library_knot
    polys = [shapely.Polygon(c.boundary) for c in d.cells]
    assert all(p.is_valid and p.area > 0 for p in polys)
    union = shapely.union_all(polys)
    assert math.isclose(union.area, sum(p.area for p in polys), rel_tol=1e-9)
    for a in range(len(polys)):
        for b in range(a + 1, len(polys)):
            assert polys[a].intersection(polys[b]).area < 1e-9


def test_inscribed_circles_are_inscribed(library_knot):
    _, d = library_knot
    lines = shapely.MultiLineString([s.points for s in d.strands])
    for cell in d.cells:
        centre = shapely.Point(cell.inscribed_centre)
        assert shapely.Polygon(cell.boundary).contains(centre)
        assert lines.distance(centre) >= cell.inscribed_radius_mm * (1 - 1e-6)
        assert cell.inscribed_radius_mm > 0


def test_every_cell_is_bounded_by_crossings(library_knot):
    _, d = library_knot
    labels = {c.label for c in d.crossings}
    for cell in d.cells:
        assert cell.crossings and set(cell.crossings) <= labels
    # Every crossing touches 4 faces; the bounded ones among them are cells.
    touches = {c.label: sum(c.label in cell.crossings for cell in d.cells) for c in d.crossings}
    assert all(1 <= n <= 4 for n in touches.values())


def test_units_cover_whole_codes(library_knot):
    _, d = library_knot
    for u in d.units:
        visits = d.strands[u.strand].visits[u.first:u.last + 1]
        labels = [int(t[:-1]) for t in visits]
        assert all(labels.count(x) == 2 for x in labels)


# ------------------------------------------------------------------ closed forms


def curl():
    """(0,0)→(10,0)→(10,10)→(5,-5) in mm (y up): one crossing at (20/3, 0)."""
    pts = np.array([[0, 0], [10, 0], [10, 10], [5, -5]], dtype=float)
    pts[:, 1] *= -1  # to px (y down)
    return pts


def test_closed_form_curl():
    d = diagram(spec_of([curl()], ["1+ 1-"]), TOL)
    (c,) = d.crossings
    assert np.allclose(c.position, (20 / 3, 0.0))
    assert math.isclose(c.angle_deg, math.degrees(math.atan(3.0)), rel_tol=1e-12)
    (cell,) = d.cells
    a, b = 10 - 20 / 3, 10.0
    assert math.isclose(cell.area_mm2, a * b / 2, rel_tol=1e-12)
    r = (a + b - math.hypot(a, b)) / 2  # inscribed radius of a right triangle
    assert math.isclose(cell.inscribed_radius_mm, r, rel_tol=1e-3)
    # over direction (1, 0), under direction (-1, -3)/√10: cross = -3 < 0 → left-handed
    assert c.handedness == -1
    d2 = diagram(spec_of([curl()], ["1- 1+"]), TOL)
    assert d2.crossings[0].handedness == 1


def test_scale_is_applied():
    d = diagram(spec_of([curl()], ["1+ 1-"], mm_per_px=0.5), TOL)
    assert np.allclose(d.crossings[0].position, (10 / 3, 0.0))
    assert math.isclose(d.strands[0].length_mm, 0.5 * (10 + 10 + math.hypot(5, 15)))


@pytest.mark.parametrize("knot,writhe", [("overhand", 3), ("figure-eight", 0), ("double-coin", 0)])
def test_writhe_of_known_diagrams(knot, writhe):
    if knot not in LIBRARY:
        pytest.skip(f"{knot} not in the library")
    spec = load_knot(knot, KNOTS)
    d = diagram(spec.drawing(), spec.tolerance)
    assert abs(sum(c.handedness for c in d.crossings)) == writhe


# ------------------------------------------------------------------- invariances


def _transformed(spec, f):
    strands = tuple(dataclasses.replace(s, points_px=tuple(map(tuple, f(np.array(s.points_px))))) for s in spec.strands)
    return dataclasses.replace(spec, strands=strands)


def test_mirror_flips_handedness_only(library_knot):
    spec, d = library_knot
    mirrored = diagram(_transformed(spec.drawing(), lambda p: p * [-1, 1]), spec.tolerance)
    assert [c.handedness for c in mirrored.crossings] == [-c.handedness for c in d.crossings]
    assert len(mirrored.cells) == len(d.cells)


def test_rigid_motion_keeps_everything(library_knot):
    spec, d = library_knot
    t = math.radians(37.0)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    moved = diagram(_transformed(spec.drawing(), lambda p: p @ rot.T + [13.0, -7.0]), spec.tolerance)
    assert [c.handedness for c in moved.crossings] == [c.handedness for c in d.crossings]
    assert sorted(round(c.area_mm2, 6) for c in moved.cells) == sorted(round(c.area_mm2, 6) for c in d.cells)


def test_relabelling_is_a_bijection(library_knot):
    spec, d = library_knot
    labels = sorted(c.label for c in d.crossings)
    perm = dict(zip(labels, reversed(labels)))
    strands = tuple(dataclasses.replace(s, gauss=tuple(Visit(perm[v.label], v.over) for v in s.gauss))
                    for s in spec.strands)
    d2 = diagram(dataclasses.replace(spec.drawing(), strands=strands), spec.tolerance)
    for c in d.crossings:
        assert np.allclose(d2.crossing(perm[c.label]).position, c.position)


# --------------------------------------------------- crossing finder vs brute force


@pytest.mark.parametrize("seed", range(8))
def test_crossings_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    polylines = [np.cumsum(rng.normal(size=(40, 2)), axis=0) for _ in range(2)]
    table = planar.segment_table(polylines)
    hits = planar.decide_pairs(table, planar.candidate_pairs(table), vertex_gap=0.0, eps=1e-12)
    fast = {(h.i, h.j) for h in hits if h.kind == "cross"}
    segs = [shapely.LineString([a, b]) for a, b in zip(table.starts, table.ends)]
    slow = set()
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            adjacent = table.strand[i] == table.strand[j] and table.index[j] - table.index[i] == 1
            if not adjacent and segs[i].crosses(segs[j]):
                slow.add((i, j))
    assert fast == slow


# ------------------------------------------------------------------- knot units


def _strands_from_codes(*codes):
    from pipeline.artifacts import Strand

    return [Strand(id="a", points=None, length_mm=0.0, visits=tuple(c.split()), visit_s=()) for c in codes]


def test_units_of_a_sounding_line():
    code = "1+ 2- 3+ 1- 2+ 3- 4+ 5- 6+ 4- 5+ 6- 7+ 8- 9+ 7- 8+ 9-"
    units = knot_units(_strands_from_codes(code))
    atomic = [(u.first, u.last) for u in units if u.atomic]
    assert atomic == [(0, 5), (6, 11), (12, 17)]
    assert sorted((u.first, u.last) for u in units if not u.atomic) == [(0, 11), (0, 17), (6, 17)]
    whole = next(i for i, u in enumerate(units) if (u.first, u.last) == (0, 17))
    assert all(u.parent != -1 for i, u in enumerate(units) if i != whole)


def test_unit_inside_a_unit():
    # 1 2 (3 3) ... : a curl 3 inside the unit of 1 and 2
    units = knot_units(_strands_from_codes("1+ 2- 3+ 3- 1- 2+"))
    spans = {(u.first, u.last): u.atomic for u in units}
    assert spans == {(2, 3): True, (0, 5): False}


# ------------------------------------------------------------- dense traces (issue #12)


def dense_overhand(n_points=20235, decimals=2):
    """The library's overhand resampled to about ``n_points`` points (an SVG import)."""
    from pipeline.geom.polyline import polyline_length, resample

    spec = load_knot("overhand", KNOTS)
    pts = np.array(spec.strands[0].points_px)
    spacing = polyline_length(pts) / n_points
    while len(resample(pts, spacing)) < n_points:
        spacing *= 0.999
    dense = np.round(resample(pts, spacing), decimals)
    strand = dataclasses.replace(spec.strands[0], points_px=tuple(map(tuple, dense)))
    return dataclasses.replace(spec, strands=(strand,)), spec


def test_library_traces_are_not_dense(library_knot):
    spec, d = library_knot
    assert d.simplified == ()
    for strand_spec, strand in zip(spec.strands, d.strands):
        assert len(strand.points) == len(strand_spec.points_px)  # used exactly as traced


def test_dense_overhand_is_simplified_and_keeps_its_code():
    dense, plain = dense_overhand()
    assert len(dense.strands[0].points_px) >= 20235
    d = diagram(dense.drawing(), dense.tolerance)
    ref = diagram(plain.drawing(), plain.tolerance)
    (s,) = d.simplified
    assert s.points_before >= 20235 and s.points_after < 400
    assert s.deviation_mm <= s.tolerance_mm <= TOL.simplify_mm
    assert d.signed_code() == ref.signed_code() and len(d.cells) == len(ref.cells)
    for a, b in zip(d.crossings, ref.crossings):  # the same drawing, to far below a string's diameter
        assert np.hypot(*np.subtract(a.position, b.position)) < 0.3
    pts = d.strands[0].points
    for c in d.crossings:  # every crossing sits mid-segment, clear of the vertex gap
        assert np.min(np.hypot(*(pts - np.array(c.position)).T)) > TOL.vertex_gap_mm


def test_dense_trace_with_repeated_points():
    dense, _ = dense_overhand(4000, decimals=0)  # integer px: many repeated points
    pts = dense.strands[0].points_px
    assert any(a == b for a, b in zip(pts[:-1], pts[1:]))
    d = diagram(dense.drawing(), dense.tolerance)
    assert d.simplified and len(d.crossings) == 3


def test_simplification_that_would_drop_a_crossing_is_refused():
    """A dense trace whose only crossing is a 0.02 mm curl (a nodal cubic, crossing at 90°):
    no tolerance keeps the curl once the points near the crossing go, so the re-check
    refuses it and says where, naming the settings."""
    from pipeline.errors import KnotError

    t = np.arange(-22.0, 22.0 + 1e-9, 0.02)
    pts = 0.02 * np.stack([t ** 2 - 1.0, t ** 3 - t], axis=1)
    spec = spec_of([pts], ["1+ 1-"])
    assert planar.decide_pairs(*(lambda tb: (tb, planar.candidate_pairs(tb)))(planar.segment_table([pts])),
                               vertex_gap=1e-9, eps=1e-9)  # the trace itself does cross
    with pytest.raises(KnotError) as info:
        diagram(spec, TOL)
    err = info.value
    assert "dense trace" in err.what and "crossings change near (" in err.what, err.render()
    assert err.where == "strands[0].points" and "tolerance.simplify_mm" in err.fix


@pytest.mark.parametrize("name", ["figure-eight", "square-knot"])
@pytest.mark.parametrize("spacing_mm, decimals", [(0.05, 1), (0.1, 0)])
def test_dense_resampled_library_knots_keep_their_code(name, spacing_mm, decimals):
    """Resampled and rounded to a coarse grid (integer px: crossings land on points, runs
    share grid lines), the simplified diagram still has the knot's signed code and cells."""
    from pipeline.geom.polyline import resample

    spec = load_knot(name, KNOTS)
    strands = tuple(dataclasses.replace(s, points_px=tuple(map(tuple, np.round(
        resample(np.array(s.points_px), spacing_mm / spec.mm_per_px), decimals)))) for s in spec.strands)
    dense = dataclasses.replace(spec, strands=strands)
    d, ref = diagram(dense.drawing(), dense.tolerance), diagram(spec.drawing(), spec.tolerance)
    assert len(d.simplified) == len(spec.strands)
    assert d.signed_code() == ref.signed_code() and len(d.cells) == len(ref.cells)
    assert all(s.deviation_mm <= 0.25 for s in d.simplified)  # grid contacts smoothed: more than simplify_mm
