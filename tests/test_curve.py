"""Stage ``curve``: the taut string's certificates on every knot (exact geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import LIBRARY
from pipeline.geom.taut.path import Arc, Segment, homotopy_word, tautpath_homotopy_word


@pytest.fixture(scope="module", params=LIBRARY)
def built(request, tmp_path_factory):
    """(spec, diagram, rods, curve), run by the stage table through the session's shared cache."""
    from conftest import stage_values

    spec, v = stage_values(tmp_path_factory.mktemp("curve"), request.param, "curve", keep=("diagram", "rods"))
    return spec, v["diagram"], v["rods"], v["curve"]


def test_code_is_preserved_with_handedness(built):
    _, d, _, cv = built
    assert cv.code_preserved
    assert [(c.label, c.handedness) for c in cv.crossings] == [(c.label, c.handedness) for c in d.crossings]


def test_clearance_from_every_rod(built):
    _, _, rs, cv = built
    centres = np.array([r.centre for r in rs.rods])
    for path in cv.paths:
        for piece in path.pieces:
            if isinstance(piece, Segment):
                a, b = np.asarray(piece.start), np.asarray(piece.end)
                ab = b - a
                t = np.clip(((centres - a) @ ab) / max(ab @ ab, 1e-300), 0, 1)
                dist = np.hypot(*(a + t[:, None] * ab - centres).T)
                assert dist.min() >= rs.disc_radius_mm * (1 - 1e-9)
            else:
                assert piece.radius == pytest.approx(rs.disc_radius_mm)


def test_taut_tangent_continuity_and_positive_wraps(built):
    _, _, _, cv = built
    for path in cv.paths:
        pieces = path.pieces
        assert isinstance(pieces[0], Segment) and isinstance(pieces[-1], Segment)
        for n, piece in enumerate(pieces):
            if not isinstance(piece, Arc):
                continue
            assert abs(piece.sweep) > 0
            for seg, angle, sign in ((pieces[n - 1], piece.start_angle, 1), (pieces[n + 1],
                                                                            piece.start_angle + piece.sweep, -1)):
                point = np.asarray(piece.point(angle))
                end = np.asarray(seg.end if sign == 1 else seg.start)
                assert np.allclose(point, end, atol=1e-7)
                tangent = np.array([-math.sin(angle), math.cos(angle)]) * math.copysign(1, piece.sweep)
                d = np.asarray(seg.end) - np.asarray(seg.start)
                if np.hypot(*d) > 1e-9:
                    assert np.allclose(d / np.hypot(*d), tangent, atol=1e-7)


def test_contacts_match_arcs_and_sides(built):
    _, _, _, cv = built
    arcs = [p for path in cv.paths for p in path.pieces if isinstance(p, Arc)]
    assert len(cv.contacts) == len(arcs)
    for c in cv.contacts:
        assert c.wrap_deg > 0 and c.side in ("ccw", "cw") and c.s_end_mm > c.s_start_mm


def test_rope_length_is_exact_and_shorter(built):
    _, _, _, cv = built
    for path, length, before in zip(cv.paths, cv.rope_length_mm, cv.input_length_mm):
        assert math.isclose(sum(p.length for p in path.pieces), length, rel_tol=1e-12)
        assert length < before


def test_homotopic_to_the_trace(built):
    _, _, rs, cv = built
    centres = np.array([r.centre for r in rs.rods])
    for strand, path in zip(rs.strands, cv.paths):
        assert homotopy_word(strand, centres) == tautpath_homotopy_word(path, centres)
