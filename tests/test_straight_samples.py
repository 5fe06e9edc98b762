"""The cell test with tangent segments sampled at their ends only (``straight``), which
the motion's steps, the drive's schedule and the rods stage's removal trials use: the
same verdict, the same signed code and the same certifying order as the test with every
segment sampled every 0.5 mm, on every configuration a knot's rods and layout stages ask
about (certifying ones and failing ones alike)."""

from __future__ import annotations

import pytest

from conftest import KNOTS
from pipeline.geom.taut import certify as C
from pipeline.loader import load_knot
from pipeline.runner import compute


@pytest.mark.parametrize("name", ["figure-eight", "sounding-line"])
def test_straight_segments_give_the_same_verdicts(name, monkeypatch):
    seen = []
    plain = C.certified_curves

    def both(paths, reference, expected, min_area, strands=None, plain_too=False, memo=None, flips=None,
             straight=False):
        twin = None
        if memo is not None:  # the second run starts from the same remembered order
            twin = C.OrderMemo()
            twin.order, twin.hint = memo.order, memo.hint
        fine = plain(paths, reference, expected, min_area, strands, plain_too, memo, flips, False)
        coarse = plain(paths, reference, expected, min_area, strands, plain_too, twin, flips, True)
        assert (fine is None) == (coarse is None)
        if fine is not None:
            a, b = fine[1], coarse[1]
            assert a.ok and b.ok and a.crossings == b.crossings and sorted(a.positions) == sorted(b.positions)
            assert all(abs(x - y) < 1e-6 for va, vb in zip(a.visit_s, b.visit_s) for x, y in zip(va, vb))
            assert all(abs(a.positions[k][i] - b.positions[k][i]) < 1e-6 for k in a.positions for i in (0, 1))
            assert sum(map(len, coarse[0])) < sum(map(len, fine[0]))
            if memo is not None:
                assert twin.order == memo.order
        seen.append(fine is not None)
        return coarse if straight else fine

    monkeypatch.setattr(C, "certified_curves", both)
    compute(load_knot(name, KNOTS), "layout")
    assert True in seen and False in seen  # removal trials that break the knot were among them
