"""The pre-check of shared sliders (pipeline.layout.finish._shift_keeps_design): the tight string
carried through a shift of the rods must end as the design's string solved at the shifted rods."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import stage_values
from pipeline.layout.finish import _shift_keeps_design
from pipeline.layout.tight import certifier


@pytest.fixture(scope="module")
def cloverleaf(tmp_path_factory):
    spec, v = stage_values(tmp_path_factory.mktemp("shared"), "cloverleaf", "rods", ("diagram",))
    d, rods = v["diagram"], v["rods"]
    s = SimpleNamespace(certify=certifier(d, rods, spec.material.string_diameter_mm), rods=rods, diagram=d,
                        material=spec.material)
    tight = {r.id: np.asarray(r.centre, dtype=np.float64) for r in rods.rods}
    strands = [np.asarray(x, dtype=np.float64) for x in rods.strands]
    return s, tight, strands


def test_no_shift_keeps_the_design(cloverleaf):
    s, tight, strands = cloverleaf
    assert _shift_keeps_design(s, tight, dict(tight), strands, strands)


def test_a_rod_carried_across_the_traced_string_is_refused(cloverleaf):
    """Rod 0 moved straight across the nearest part of the traced curve, to two disc radii past it:
    the carried string wraps it as before, the design's curve now passes on its other side."""
    s, tight, strands = cloverleaf
    r = s.rods.disc_radius_mm
    pts = np.vstack(strands)
    c = tight[0]
    near = pts[int(np.argmin(np.hypot(*(pts - c).T)))]
    way = (near - c) / np.linalg.norm(near - c)
    trial = dict(tight)
    trial[0] = near + way * 2 * r
    assert not _shift_keeps_design(s, tight, trial, strands, strands)
