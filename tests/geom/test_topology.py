"""The signed-Gauss-code certificate itself: accepts the input, rejects changes."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import KNOTS, LIBRARY
from pipeline.diagram import diagram
from pipeline.geom.topology import check_signed_code
from pipeline.loader import load_knot


@pytest.fixture(scope="module", params=LIBRARY)
def knot(request):
    spec = load_knot(request.param, KNOTS)
    return diagram(spec.drawing(), spec.tolerance)


def test_accepts_its_own_drawing(knot):
    check = check_signed_code([s.points for s in knot.strands], knot.signed_code())
    assert check.ok, check.reason
    assert check.crossings == len(knot.crossings)


def test_rejects_the_mirror_image(knot):
    mirrored = [s.points * [-1.0, 1.0] for s in knot.strands]
    check = check_signed_code(mirrored, knot.signed_code())
    assert not check.ok and "handedness" in check.reason


def test_rejects_a_lost_crossing(knot):
    # Cut the first strand short just before its last crossing visit.
    strand = knot.strands[0]
    s_last = strand.visit_s[-1]
    from pipeline.geom.polyline import cumulative_length, sub_polyline

    short = sub_polyline(strand.points, cumulative_length(strand.points), 0.0, s_last - 1e-3)
    curves = [short] + [s.points for s in knot.strands[1:]]
    assert not check_signed_code(curves, knot.signed_code()).ok


def test_rejects_a_reversed_strand_of_an_asymmetric_code():
    spec = load_knot("double-coin", KNOTS)
    d = diagram(spec.drawing(), spec.tolerance)
    reversed_curve = [np.ascontiguousarray(d.strands[0].points[::-1])]
    assert not check_signed_code(reversed_curve, d.signed_code()).ok


# ------------------------------------------------- crossings on sample vertices


def _sampled(a, b, n):
    """The segment a → b sampled at n + 1 evenly spaced points (mm)."""
    return np.linspace(np.asarray(a, float), np.asarray(b, float), n + 1)


ONE_CROSSING = (((1, True, -1),), ((1, False, -1),))  # strand 0 over, strand 1 under (the X below)


def _plain(a, b):
    """The check of the same two straight curves sampled with no vertex at their crossing."""
    return check_signed_code([_sampled(a[0], a[-1], 3), _sampled(b[0], b[-1], 3)], ONE_CROSSING)


def test_a_crossing_on_both_curves_sample_vertices_is_one_crossing():
    """Two equal straight segments crossing at their midpoints, each sampled with a
    vertex there (as the taut string's tangent segments of a chain of overhands were):
    the plain test sees four "vertex" hits and rejects them; resolved, it is one
    crossing at the vertex, with the arc lengths and handedness the same curves give
    sampled without a vertex there."""
    from pipeline.geom.topology import plane_crossings, resolve_vertex_crossings

    a, b = _sampled((-4, -1), (4, 1), 4), _sampled((-4, 1), (4, -1), 4)   # both have (0, 0) as a vertex
    assert not check_signed_code([a, b], ONE_CROSSING).ok
    pc = plane_crossings([a, b], vertex_gap=1e-9, eps=1e-9)
    assert len(pc.degenerate) == 4 and not pc.crossings
    resolved = resolve_vertex_crossings(pc, [a, b], 1e-9)
    assert not resolved.degenerate and len(resolved.crossings) == 1
    got, plain = check_signed_code([a, b], ONE_CROSSING, resolve_vertices=True), _plain(a, b)
    assert got.ok and plain.ok
    assert np.allclose(got.visit_s, plain.visit_s) and got.visit_s[0][0] == pytest.approx(np.hypot(4, 1))
    flipped = check_signed_code([a, b[::-1]], ONE_CROSSING, resolve_vertices=True)
    assert not flipped.ok and "handedness" in flipped.reason   # b reversed: the other hand


def test_a_vertex_on_the_other_curves_segment_is_one_crossing():
    """Only one curve has a vertex at the crossing; the other passes through it inside a
    segment."""
    a, b = _sampled((-4, -1), (4, 1), 4), _sampled((-4, 1), (4, -1), 1)
    assert not check_signed_code([a, b], ONE_CROSSING).ok
    got = check_signed_code([a, b], ONE_CROSSING, resolve_vertices=True)
    assert got.ok and np.allclose(got.visit_s, _plain(a, b).visit_s)


def test_touching_at_a_vertex_and_a_curves_end_stay_degenerate():
    """B comes to A's vertex and turns back (a V touching the line): no crossing, so the
    contact stays degenerate; so does a crossing at a curve's own end."""
    from pipeline.geom.topology import plane_crossings, resolve_vertex_crossings

    a = _sampled((-4, 0), (4, 0), 4)
    touch = np.array([[-3.0, 2.0], [0.0, 0.0], [3.0, 2.0]])
    for b in (touch, np.array([[0.0, 3.0], [0.0, 0.0]])):
        pc = plane_crossings([a, b], vertex_gap=1e-9, eps=1e-9)
        assert pc.degenerate
        assert resolve_vertex_crossings(pc, [a, b], 1e-9).degenerate
    assert not check_signed_code([a, touch], ONE_CROSSING, resolve_vertices=True).ok
