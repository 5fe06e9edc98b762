"""Holes for bought parts (pipeline.fits): the stated rule, and the holes as cut, measured on
the written bytes of the fit-test coupon."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline import fits
from pipeline.params import Fixture, Printer, Tolerance

FIXTURE = Fixture(rod_diameter_mm=6.0, channel_mm=7.5, slider_carriage_mm=9.0, slider_height_mm=8.0)


def test_the_rule_adds_the_compensation_to_the_fit():
    printer = Printer(hole_compensation_mm=0.2)
    assert fits.hole_radius(6.0, 0.6, printer) == pytest.approx(3.4)   # rod sliding through: 6 + 2 × 0.3 + 0.2
    assert fits.hole_radius(4.0, 0.0, printer) == pytest.approx(2.1)   # a press-fit pin
    assert fits.hole_radius(6.0, 0.6, None) == pytest.approx(3.3)      # no printer: no compensation
    assert fits.compensation(None) == 0.0 and fits.compensation(Printer(hole_compensation_mm=0.1)) == 0.1


def _inner_radius(data, centre):
    """The least distance (mm) from ``centre`` (x, y) to the hole's wall: the flats of the
    polygon, on the STL's triangles near it."""
    from pipeline.geom.meshcheck import stl_corners

    tri = stl_corners(data).astype(np.float64)
    pts = tri.reshape(-1, 3)
    d = np.hypot(pts[:, 0] - centre[0], pts[:, 1] - centre[1])
    near = d[d < 5.0]
    return float(near.min())


@pytest.mark.parametrize("comp", [0.0, 0.3])
def test_coupon_holes_grow_by_half_the_compensation_in_radius(comp):
    from pipeline.coupon import coupon_dimensions, coupon_parts

    printer = Printer(hole_compensation_mm=comp)
    d = coupon_dimensions(FIXTURE, Tolerance(), printer=printer)
    body = next(p for p in coupon_parts(FIXTURE, Tolerance(), printer=printer) if p.name == "fit-coupon")
    from pipeline.geom.solid import binary_stl

    data = binary_stl(body.vertices, body.triangles)
    for clearance, r, centre in d["holes"]:
        assert r == pytest.approx(3.0 + clearance + comp / 2)
        # the cutter circumscribes r: its corners lie outside, so the nearest vertex is ≥ r
        assert _inner_radius(data, centre) >= r - 1e-3
        assert _inner_radius(data, centre) <= r / np.cos(np.pi / 128) + 0.02
