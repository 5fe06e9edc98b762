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
