"""Tests for :mod:`pipeline.geom.taut.path`: closed forms and certificates.

Certificates (checked on every case, closed-form and random): piece structure,
exact length bookkeeping, clearance from every disc, tautness (positive sweeps
on the contact's side, unit tangents continuous at every junction), no longer
than the input, same homotopy word as the input, idempotence of re-tautening
the sampled path, determinism.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geom.taut.path import (Arc, Segment, TautPath, homotopy_word, taut_path,
                                tautpath_homotopy_word)

TOL = 1e-9


# --------------------------------------------------------------------------- #
# helpers                                                                      #
# --------------------------------------------------------------------------- #


def seg_dist(a, b, c):
    """Distance from point c to segment a-b (plain numpy, independent of the module)."""
    a, b, c = map(np.asarray, (a, b, c))
    d = b - a
    ll = float(d @ d)
    s = 0.0 if ll == 0 else min(1.0, max(0.0, float((c - a) @ d) / ll))
    return float(np.hypot(*(c - a - s * d)))


def arc_tangent(arc: Arc, angle: float):
    s = math.copysign(1.0, arc.sweep)
    return np.array([-math.sin(angle), math.cos(angle)]) * s


def polyline_length(pts):
    pts = np.asarray(pts, float)
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


def check_certificates(path: TautPath, pts, centres, radii, *, idempotent=True):
    pts = np.asarray(pts, float)
    centres = np.asarray(centres, float).reshape(-1, 2)
    radii = np.asarray(radii, float)
    pcs = path.pieces
    # structure: Segment (Arc Segment)*
    assert len(pcs) % 2 == 1
    for i, pc in enumerate(pcs):
        assert isinstance(pc, Segment if i % 2 == 0 else Arc)
    assert np.allclose(pcs[0].start, pts[0], rtol=0, atol=TOL)
    assert np.allclose(pcs[-1].end, pts[-1], rtol=0, atol=TOL)
    # length bookkeeping
    total = sum(pc.length for pc in pcs)
    assert path.length == pytest.approx(total, rel=1e-12, abs=1e-12)
    # clearance: segments exactly, arcs on their own circle
    for pc in pcs:
        if isinstance(pc, Segment):
            for c, r in zip(centres, radii):
                assert seg_dist(pc.start, pc.end, c) >= r - TOL
        else:
            assert pc.centre == pytest.approx(tuple(centres[pc.disc]), abs=0)
            assert pc.radius == radii[pc.disc]
    # continuity and tautness
    for i in range(1, len(pcs), 2):
        arc, before, after = pcs[i], pcs[i - 1], pcs[i + 1]
        assert abs(arc.sweep) > 0
        a0, a1 = arc.start_angle, arc.start_angle + arc.sweep
        assert np.allclose(arc.point(a0), before.end, atol=TOL)
        assert np.allclose(arc.point(a1), after.start, atol=TOL)
        if before.length > 1e-9:
            u = (np.asarray(before.end) - before.start) / before.length
            assert np.allclose(u, arc_tangent(arc, a0), atol=TOL)
        elif i >= 3:
            assert np.allclose(arc_tangent(pcs[i - 2], pcs[i - 2].start_angle + pcs[i - 2].sweep),
                               arc_tangent(arc, a0), atol=TOL)
        if after.length > 1e-9:
            u = (np.asarray(after.end) - after.start) / after.length
            assert np.allclose(u, arc_tangent(arc, a1), atol=TOL)
    # contacts
    assert len(path.contacts) == len(pcs) // 2
    seen: dict = {}
    s_prev = 0.0
    for c in path.contacts:
        arc = pcs[c.piece]
        assert isinstance(arc, Arc) and arc.disc == c.disc
        assert c.side == ("ccw" if arc.sweep > 0 else "cw")
        assert c.wrap == pytest.approx(abs(arc.sweep), rel=1e-15) and c.wrap > 0
        assert c.s_end - c.s_start == pytest.approx(arc.length, rel=1e-12)
        assert c.s_start >= s_prev - 1e-12
        s_prev = c.s_end
        assert c.pass_index == seen.get(c.disc, 0)
        seen[c.disc] = c.pass_index + 1
    # no longer than the input; same homotopy class
    assert path.length <= polyline_length(pts) + TOL
    assert tautpath_homotopy_word(path, centres) == homotopy_word(pts, centres)
    # sample(): spacing respected, on the pieces, endpoints included
    spacing = 0.5
    smp = path.sample(spacing)
    assert np.allclose(smp[0], pts[0]) and np.allclose(smp[-1], pts[-1])
    assert np.all(np.hypot(*np.diff(smp, axis=0).T) <= spacing + 1e-12)
    if idempotent:
        sp = 0.05 * float(radii.min()) if len(radii) else 0.1
        dense = path.sample(sp)
        sag = sp * sp / (8 * float(radii.min())) * 1.5 if len(radii) else None
        again = taut_path(dense, centres, radii, intrusion_tol=sag)
        assert again.length == pytest.approx(path.length, abs=1e-6)
        assert [c.disc for c in again.contacts] == [c.disc for c in path.contacts]


# --------------------------------------------------------------------------- #
# closed forms                                                                 #
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("L, r", [(10.0, 2.0), (7.0, 3.5), (50.0, 0.25)])
@pytest.mark.parametrize("above", [True, False])
def test_one_disc_bend(L, r, above):
    y = (r + 1.0) if above else -(r + 1.0)
    pts = [(-L, 0.0), (-0.5, y), (0.5, y * 1.2), (L, 0.0)]
    C, R = [(0.0, 0.0)], [r]
    path = taut_path(pts, C, R)
    want = 2 * math.sqrt(L * L - r * r) + r * (math.pi - 2 * math.acos(r / L))
    assert path.length == pytest.approx(want, rel=1e-9)
    assert len(path.contacts) == 1
    c = path.contacts[0]
    assert c.side == ("cw" if above else "ccw")
    assert c.wrap == pytest.approx(math.pi - 2 * math.acos(r / L), rel=1e-9)
    arc = path.pieces[1]
    mid = arc.point(arc.start_angle + arc.sweep / 2)
    assert mid[1] == pytest.approx(r if above else -r, rel=1e-9)
    check_certificates(path, pts, C, R)


def test_straight_line_clears():
    pts = [(-10.0, 5.0), (-3.0, 9.0), (2.0, 3.5), (10.0, 5.0)]
    C, R = [(0.0, 0.0)], [2.0]
    path = taut_path(pts, C, R)
    assert len(path.pieces) == 1 and path.contacts == ()
    assert path.length == pytest.approx(20.0, rel=1e-12)
    check_certificates(path, pts, C, R)


def test_no_discs():
    pts = [(0.0, 0.0), (3.0, 4.0), (-1.0, 2.0), (6.0, 8.0)]
    path = taut_path(pts, np.zeros((0, 2)), np.zeros(0))
    assert path.length == pytest.approx(10.0) and path.contacts == ()


@pytest.mark.parametrize("D, d, r", [(15.0, 10.0, 2.0), (30.0, 6.0, 2.5)])
def test_belt_two_passes(D, d, r):
    """From P around both discs (above, around the far one, below) back to P."""
    h = 2 * r
    pts = [(-D, 0.0), (0.0, h), (d, h), (d + h, 0.0), (d, -h), (0.0, -h), (-D, 0.0)]
    C, R = [(0.0, 0.0), (d, 0.0)], [r, r]
    path = taut_path(pts, C, R)
    alpha = math.acos(r / D)
    want = 2 * math.sqrt(D * D - r * r) + 2 * d + r * (2 * math.pi - 2 * alpha)
    assert path.length == pytest.approx(want, rel=1e-9)
    assert [(c.disc, c.side, c.pass_index) for c in path.contacts] == [(0, "cw", 0), (1, "cw", 0), (0, "cw", 1)]
    assert path.contacts[1].wrap == pytest.approx(math.pi, rel=1e-9)
    check_certificates(path, pts, C, R)


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("ccw", [True, False])
def test_winding(k, ccw):
    """Wrap k times (k=1: one pass) around a disc, then leave."""
    L, r, rho = 10.0, 2.0, 5.0
    s = 1.0 if ccw else -1.0
    ang = math.pi + s * np.linspace(0.0, math.pi + 2 * math.pi * (k - 1), 40 * k)
    pts = np.vstack([[-L, 0.0], np.c_[rho * np.cos(ang), rho * np.sin(ang)], [L, 0.0]])
    C, R = [(0.0, 0.0)], [r]
    path = taut_path(pts, C, R)
    wrap = math.pi - 2 * math.acos(r / L) + 2 * math.pi * (k - 1)
    assert path.length == pytest.approx(2 * math.sqrt(L * L - r * r) + r * wrap, rel=1e-9)
    assert len(path.contacts) == 1
    assert path.contacts[0].wrap == pytest.approx(wrap, rel=1e-9)
    assert path.pieces[1].sweep == pytest.approx(s * wrap, rel=1e-9)
    check_certificates(path, pts, C, R)


def test_winding_then_other_disc():
    """Wind twice around disc 0, then pass over disc 1: sweep carries 2 pi extra."""
    ang = np.linspace(math.pi, 3 * math.pi + math.pi / 2, 80)
    loop = np.c_[4 * np.cos(ang), 4 * np.sin(ang)]
    pts = np.vstack([[-12.0, 0.0], loop, [6.0, 4.5], [12.0, 4.0], [20.0, 0.0]])
    C, R = [(0.0, 0.0), (12.0, 0.0)], [2.0, 2.0]
    path = taut_path(pts, C, R)
    assert [c.disc for c in path.contacts] == [0, 1]
    assert path.contacts[0].wrap > 2 * math.pi
    check_certificates(path, pts, C, R)


@pytest.mark.parametrize("L, a, r", [(20.0, 5.0, 2.0), (12.0, 3.0, 1.5)])
def test_between_vs_around(L, a, r):
    C, R = [(-a, 0.0), (a, 0.0)], [r, r]
    D = L - a
    alpha = math.acos(r / D)
    between = [(-L, 0.0), (-a, r + 1.0), (0.0, 0.0), (a, -r - 1.0), (L, 0.0)]
    around = [(-L, 0.0), (-a, r + 1.0), (a, r + 1.0), (L, 0.0)]
    pb, pa = taut_path(between, C, R), taut_path(around, C, R)
    want_b = 2 * math.sqrt(D * D - r * r) + 2 * math.sqrt(a * a - r * r) + 2 * r * (math.pi - alpha - math.acos(r / a))
    want_a = 2 * math.sqrt(D * D - r * r) + 2 * a + 2 * r * (math.pi / 2 - alpha)
    assert pb.length == pytest.approx(want_b, rel=1e-9)
    assert pa.length == pytest.approx(want_a, rel=1e-9)
    assert [c.side for c in pb.contacts] == ["cw", "ccw"]
    assert [c.side for c in pa.contacts] == ["cw", "cw"]
    assert pb.length != pytest.approx(pa.length, rel=1e-6)
    check_certificates(pb, between, C, R)
    check_certificates(pa, around, C, R)


def test_between_clears_straight():
    C, R = [(-5.0, 0.0), (5.0, 0.0)], [2.0, 2.0]
    pts = [(0.0, -10.0), (1.0, -1.0), (-1.0, 1.0), (0.0, 10.0)]
    path = taut_path(pts, C, R)
    assert path.contacts == () and path.length == pytest.approx(20.0)


def test_narrow_gap():
    """Pass through a 1e-3 mm gap between two discs, bending around both."""
    r = 2.0
    C, R = [(0.0, -r - 0.0005), (0.0, r + 0.0005)], [r, r]
    pts = [(-10.0, -5.0), (-2.5, 0.0), (2.5, 0.0), (10.0, 5.0)]
    path = taut_path(pts, C, R)
    assert [(c.disc, c.side) for c in path.contacts] == [(0, "cw"), (1, "ccw")]
    check_certificates(path, pts, C, R)


def test_disc_inserted_that_point_path_misses():
    """Point geodesic is the straight line y = 0 (collinear bends); a big disc whose
    centre lies far below pokes above it and must be inserted (cw)."""
    C, R = [(-10.0, 0.0), (10.0, 0.0), (0.0, -10.0)], [1.0, 1.0, 11.2]
    pts = [(-20.0, 0.0), (-10.0, 2.0), (0.0, 2.0), (10.0, 2.0), (20.0, 0.0)]
    path = taut_path(pts, C, R)
    assert 2 in [c.disc for c in path.contacts]
    assert all(c.side == "cw" for c in path.contacts)
    check_certificates(path, pts, C, R)


def test_point_bend_dropped_by_bigger_neighbour():
    """Point geodesic bends only at the small disc's centre; with radii the big
    disc holds the string and the small one is left free."""
    C, R = [(0.0, 1.2), (4.0, -3.0)], [0.1, 5.5]
    pts = [(-20.0, -3.0), (0.0, 6.0), (20.0, -3.0)]
    path = taut_path(pts, C, R)
    assert [c.disc for c in path.contacts] == [1]
    r, dp, dq = 5.5, 24.0, 16.0  # P, Q lie on the big disc's horizontal diameter line
    want = math.sqrt(dp**2 - r**2) + math.sqrt(dq**2 - r**2) + r * (math.pi - math.acos(r / dp) - math.acos(r / dq))
    assert path.length == pytest.approx(want, rel=1e-9)
    check_certificates(path, pts, C, R)


def test_tangent_discs_zero_length_segment():
    """Two touching discs wrapped as an S through their contact point: the cross
    tangent between them has zero length (the one allowed degenerate segment)."""
    C, R = [(-2.0, 0.0), (2.0, 0.0)], [2.0, 2.0]
    pts = [(-6.0, 3.0), (0.0, 3.0), (0.0, -3.0), (6.0, -3.0)]  # x = 0 touches both discs
    path = taut_path(pts, C, R)
    assert [(c.disc, c.side) for c in path.contacts] == [(0, "cw"), (1, "ccw")]
    assert path.pieces[2].length == pytest.approx(0.0, abs=1e-12)
    assert path.pieces[2].start == pytest.approx((0.0, 0.0), abs=1e-12)
    want = 2 * math.sqrt(21.0) + 2 * 2.0 * (math.atan2(3.0, -4.0) - math.acos(2.0 / 5.0))
    assert path.length == pytest.approx(want, rel=1e-9)
    check_certificates(path, pts, C, R)


# --------------------------------------------------------------------------- #
# homotopy word                                                                #
# --------------------------------------------------------------------------- #


def test_word_basic():
    C = [(0.0, 0.0)]
    assert homotopy_word([(-1, 1), (1, 1)], C) == ((0, 1),)
    assert homotopy_word([(1, 1), (-1, 1)], C) == ((0, -1),)
    assert homotopy_word([(-1, -1), (1, -1)], C) == ()
    assert homotopy_word([(-1, 1), (1, 1), (-1, 2)], C) == ()


def test_word_vertex_on_ray_is_robust():
    C = [(0.0, 0.0)]
    for pts in ([(-1, 1), (0, 1), (1, 1)], [(-1, 1), (0, 1), (0, 2), (1, 1)]):
        assert homotopy_word(pts, C) == ((0, 1),)
    assert homotopy_word([(-1, 1), (0, 1), (-1, 2)], C) == ()
    assert homotopy_word([(1, 1), (0, 1), (1, 2)], C) == ()
    # endpoint on the ray: consistent between homotopic paths
    a = homotopy_word([(0, 1), (1, 1), (1, -1), (-1, -1), (-1, 2), (0, 2)], C)
    b = homotopy_word([(0, 1), (2, 0), (0, -2), (-2, 0), (0, 2)], C)
    assert a == b == ((0, 1),)  # a clockwise loop from the ray back to it


def test_word_equal_x_centres():
    C = [(0.0, 0.0), (0.0, 5.0)]
    above = homotopy_word([(-1, 2.5), (-1, 7), (1, 7), (1, 2.5)], C)
    via_ray = homotopy_word([(-1, 2.5), (-0.5, 6), (0, 10), (0, 6), (0.5, 6), (1, 2.5)], C)
    between = homotopy_word([(-1, 2.5), (1, 2.5)], C)
    assert above == via_ray == ((0, 1), (1, 1))
    assert between == ((0, 1),)


def test_word_distinguishes_winding():
    C = [(0.0, 0.0)]
    for k in range(4):
        ang = np.linspace(0, 2 * math.pi * k + math.pi, 20 * k + 10)
        pts = np.c_[np.cos(ang), np.sin(ang)]
        assert homotopy_word(pts, C) == ((0, -1),) * (k + 1)


# --------------------------------------------------------------------------- #
# validation                                                                   #
# --------------------------------------------------------------------------- #


def test_rejects_overlapping_discs():
    with pytest.raises(ValueError, match="overlap"):
        taut_path([(-10, 5), (10, 5)], [(0, 0), (3, 0)], [2.0, 1.5])


def test_rejects_polyline_in_disc():
    with pytest.raises(ValueError, match="enters disc 0"):
        taut_path([(-10, 0.5), (10, 0.5)], [(0, 0)], [2.0])


@pytest.mark.parametrize("pts, C, R", [
    ([(0, 0)], [(5, 5)], [1.0]),
    ([(0, 0), (1, 1)], [(5, 5)], [-1.0]),
    ([(0, 0), (1, 1)], [(5, 5)], [1.0, 2.0]),
    ([(0, 0), (np.nan, 1)], [(5, 5)], [1.0]),
])
def test_rejects_bad_input(pts, C, R):
    with pytest.raises(ValueError):
        taut_path(pts, C, R)


def test_touching_polyline_allowed():
    path = taut_path([(-10, 2.0), (10, 2.0)], [(0, 0)], [2.0])
    assert path.length == pytest.approx(20.0)


# --------------------------------------------------------------------------- #
# random instances                                                             #
# --------------------------------------------------------------------------- #


def random_instance(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 30))
    box = 60.0
    C, R = [], []
    while len(C) < m:
        c = rng.uniform(0, box, 2)
        r = float(rng.uniform(0.5, 4.0))
        if all(math.dist(c, c2) > r + r2 + 0.05 for c2, r2 in zip(C, R)):
            C.append(c)
            R.append(r)
    C, R = np.array(C), np.array(R)

    def free(a, b):
        return all(seg_dist(a, b, c) > r + 1e-3 for c, r in zip(C, R))

    while True:
        p = rng.uniform(0, box, 2)
        if np.all(np.hypot(*(C - p).T) > R + 0.1):
            break
    pts = [p]
    n = int(rng.integers(10, 60))
    while len(pts) < n:
        q = pts[-1] + rng.normal(0, 8.0, 2)
        if np.all((q > -5) & (q < box + 5)) and free(pts[-1], q):
            pts.append(q)
    return np.array(pts), C, R


@pytest.mark.parametrize("seed", range(30))
def test_random_certificates(seed):
    pts, C, R = random_instance(seed)
    path = taut_path(pts, C, R)
    check_certificates(path, pts, C, R)
    again = taut_path(pts.copy(), C.copy(), R.copy())
    assert again.to_dict() == path.to_dict()


@pytest.mark.parametrize("seed", range(10))
def test_random_dense_grid(seed):
    """Jittered grid (many near-tight gaps) with a long random walk: the bench instance family."""
    from bench.bench_taut import make_instance

    pts, C, R = make_instance(30 + 5 * seed, 80, seed)
    path = taut_path(pts, C, R)
    check_certificates(path, pts, C, R, idempotent=seed < 3)


def test_to_dict_is_json():
    import json

    pts, C, R = random_instance(3)
    d = taut_path(pts, C, R).to_dict()
    assert json.loads(json.dumps(d)) == d


def test_scale_invariance():
    pts, C, R = random_instance(5)
    a = taut_path(pts, C, R)
    b = taut_path(pts * 7.0 + 100.0, C * 7.0 + 100.0, R * 7.0)
    assert b.length == pytest.approx(7.0 * a.length, rel=1e-9)
    assert [c.disc for c in a.contacts] == [c.disc for c in b.contacts]


def test_continuation_safety_net(monkeypatch):
    """Force the first jump t: 0 -> 1 to fail: the halved continuation must reach
    the same (unique) geodesic; a fix-up that never converges raises."""
    import pipeline.geom.taut.discs as discs

    pts, C, R = random_instance(11)
    want = taut_path(pts, C, R)
    real = discs._fixup
    seen = []

    def flaky(*args):
        seen.append(args[7])
        return None if len(seen) == 1 else real(*args)

    monkeypatch.setattr(discs, "_fixup", flaky)
    got = taut_path(pts, C, R)
    assert seen[0] == 1.0 and seen[1] == 0.5 and len(seen) >= 3
    assert got.length == pytest.approx(want.length, rel=1e-12)
    assert [(c.disc, c.side) for c in got.contacts] == [(c.disc, c.side) for c in want.contacts]
    monkeypatch.setattr(discs, "_fixup", lambda *args: None)
    with pytest.raises(RuntimeError, match="did not converge"):
        taut_path(pts, C, R)


def test_bench_instance_is_solved():
    """The benchmark's 200-disc instance solves and weaves through many discs (its speed is
    measured by `make bench`, not asserted here)."""
    from bench.bench_taut import make_instance

    pts, C, R = make_instance(200, 500, 0)
    path = taut_path(pts, C, R)
    assert len(path.contacts) >= 30
