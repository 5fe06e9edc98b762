"""verify's exact short cuts (pipeline.geom.clearance, issue #11) against the booleans they
skip: closed forms (a cube against a capsule or box at known gaps, touching, inside it
and overlapping it by a known volume; cubes sliding past each other) and the overhand's
real pieces, string, rods and removal moves. A certificate may only say "clear" where the
boolean gives exactly 0.0 (or a sampled sweep's 0.0), and the checks still reject broken
cases (and tests/test_arrangement.py's negative cases run through them)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geom import clearance as cl
from pipeline.geom import solid as so
from pipeline.verify import measure as M, separation as S


def _old_hull_overlap(solid, point_sets, move=(0.0, 0.0, 0.0)):
    """verify's test before the short cut: one boolean against the hulls' union."""
    return so.overlap_volume(solid, so.swept_union(point_sets, move)) if point_sets else 0.0


def _old_sampled_collision(moving, other, move, step):
    """verify.sampled_collision before the sweep certificate (the sampling loop only)."""
    a0 = np.array(moving.bounding_box())
    lo, hi = np.minimum(a0[:3], a0[:3] + move), np.maximum(a0[3:], a0[3:] + move)
    b = np.array(other.bounding_box())
    clo, chi = np.maximum(lo, b[:3]) - 0.01, np.minimum(hi, b[3:]) + 0.01
    if np.any(chi <= clo + 0.02):
        return 0.0
    other_c = other ^ so.box(*clo, *chi)
    if other_c.is_empty():
        return 0.0
    mlo, mhi = np.minimum(clo, clo - move), np.maximum(chi, chi - move)
    moving_c = moving ^ so.box(*mlo, *mhi)
    if moving_c.is_empty():
        return 0.0
    n = max(1, int(math.ceil(float(np.linalg.norm(move)) / step)))
    worst = 0.0
    for i in range(n + 1):
        worst = max(worst, M.mean_thickness(so.translate(moving_c, move * (i / n)) ^ other_c))
        if worst > M.SLIVER_MM:
            break
    return worst


def _box_points(x0, y0, z0, x1, y1, z1):
    return np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], dtype=np.float64)


CUBE = so.box(0, 0, 0, 10, 10, 10)
R = 1.0


def _capsule_at(gap):
    """A capsule of radius R along y whose hull comes within ``gap`` of the cube's face x = 10
    (its hull reaches R / 0.93 from the axis along ±x: an icosahedron vertex direction)."""
    reach = float(np.max(so.capsule_points((0, 0, 0), (0, 1, 0), R)[:, 0]))
    x = 10.0 + gap + reach
    return so.capsule_points((x, 2.0, 5.0), (x, 8.0, 5.0), R)


# ------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("gap", [1.0, 0.01, 0.001])
def test_capsule_apart_from_a_cube_is_certified_clear(gap):
    caps = [_capsule_at(gap)]
    assert cl.hulls_clear(CUBE, *cl.swept_hulls(caps))
    assert _old_hull_overlap(CUBE, caps) == 0.0 == M.hull_overlap(CUBE, caps)


def test_touching_and_overlapping_capsules_are_left_to_the_boolean():
    for gap in (0.0, -0.5):
        caps = [_capsule_at(gap)]
        assert not cl.hulls_clear(CUBE, *cl.swept_hulls(caps))
        assert M.hull_overlap(CUBE, caps) == _old_hull_overlap(CUBE, caps)
    assert M.hull_overlap(CUBE, [_capsule_at(-0.5)]) > 0.1


def test_a_box_overlapping_by_a_known_volume_is_measured_by_the_boolean():
    pts = [_box_points(9, 0, 0, 11, 10, 10)]  # 1 × 10 × 10 inside the cube
    assert not cl.hulls_clear(CUBE, *cl.swept_hulls(pts))
    assert M.hull_overlap(CUBE, pts) == pytest.approx(100.0, abs=1e-6)
    assert M.hull_overlap(CUBE, pts) == _old_hull_overlap(CUBE, pts)


def test_a_capsule_wholly_inside_the_cube_is_caught():
    """No surface comes near: only the winding number tells inside from outside."""
    caps = [so.capsule_points((3, 3, 5), (7, 7, 5), R)]
    assert not cl.hulls_clear(CUBE, *cl.swept_hulls(caps))
    assert M.hull_overlap(CUBE, caps) == _old_hull_overlap(CUBE, caps) > 4.0
    # and a chain of capsules inside it, one probe for the chain
    chain = [so.capsule_points(a, b, R) for a, b in [((3, 3, 5), (5, 3, 5)), ((5, 3, 5), (5, 6, 5))]]
    assert not cl.hulls_clear(CUBE, *cl.swept_hulls(chain))


def test_a_sweep_that_reaches_the_cube_is_caught():
    """The capsule clears the cube at rest; swept by −v it passes through it."""
    caps = [_capsule_at(1.0)]
    move = (-8.0, 0.0, 0.0)
    assert cl.hulls_clear(CUBE, *cl.swept_hulls(caps))
    assert not cl.hulls_clear(CUBE, *cl.swept_hulls(caps, move))
    assert M.hull_overlap(CUBE, caps, move) == _old_hull_overlap(CUBE, caps, move) > 1.0


def test_the_cube_inside_a_big_hull_is_caught():
    pts = [_box_points(-5, -5, -5, 15, 15, 15)]
    assert not cl.hulls_clear(CUBE, *cl.swept_hulls(pts))
    assert M.hull_overlap(CUBE, pts) == pytest.approx(1000.0, abs=1e-6)


def test_winding_numbers_in_closed_form():
    v, t = cl._mesh(CUBE)
    w = cl.winding_numbers([(5, 5, 5), (11, 5, 5), (9.999, 0.001, 5), (-3, 20, 1)], v, t)
    assert np.allclose(w, [1, 0, 1, 0], atol=1e-9)


@pytest.mark.parametrize("move", [(0.0, 25.0, 0.0), (0.0, 0.0, -12.0), (0.0, -30.0, 0.0)])
def test_sliding_along_a_face_is_certified_and_the_samples_agree(move):
    """Cube B against A's face x = 10, sliding parallel to it: every sample touches,
    none overlaps; the sweep certificate says so, and the samples give 0.0."""
    a = so.box(10, 0, 0, 20, 10, 10)
    w = np.asarray(move)
    assert cl.sweep_clear(a, CUBE, w)
    assert S.sampled_collision(a, CUBE, w, 0.5) == 0.0 == _old_sampled_collision(a, CUBE, w, 0.5)


def test_sliding_into_a_block_is_not_certified_and_is_caught():
    a = so.box(12, 0, 0, 20, 10, 10)
    w = np.array([-5.0, 0.0, 0.0])
    assert not cl.sweep_clear(a, CUBE, w)
    hit = S.sampled_collision(a, CUBE, w, 0.5)
    assert hit == _old_sampled_collision(a, CUBE, w, 0.5) > M.SLIVER_MM


def test_a_thin_wall_between_samples_is_not_certified():
    """A wall thinner than a step: the samples may jump it, the sweep does not."""
    wall = so.box(0, 20.2, 0, 10, 20.3, 10)
    w = np.array([0.0, 30.0, 0.0])
    assert not cl.sweep_clear(CUBE, wall, w)


def test_a_diagonal_move_is_left_to_the_samples():
    a = so.box(10, 0, 0, 20, 10, 10)
    w = np.array([0.0, 10.0, 10.0])
    assert not cl.sweep_clear(a, CUBE, w)
    assert S.sampled_collision(a, CUBE, w, 0.5) == _old_sampled_collision(a, CUBE, w, 0.5)


def test_front_faces_cover_the_sweep():
    """vol(sweep) = vol(A) + vol(front prisms) for a box: 10·10·10 + 10·10·25."""
    import manifold3d as m

    w = np.array([0.0, 25.0, 0.0])
    faces = cl.front_faces(CUBE, w)
    swept = m.Manifold.batch_boolean([CUBE] + cl.prisms(faces, w), m.OpType.Add)
    assert swept.volume() == pytest.approx(1000.0 + 2500.0, abs=1e-6)


def test_swept_hulls_are_the_union_swept_union_makes():
    caps = [so.capsule_points((0, 0, 0), (5, 1, 2), 1.2), so.capsule_points((5, 1, 2), (9, 4, 2), 1.2)]
    move = (0.3, -2.0, 7.0)
    hulls, _ = cl.swept_hulls(caps, move)
    import manifold3d as m

    mine = m.Manifold.batch_boolean(hulls, m.OpType.Add)
    assert mine.volume() == so.swept_union(caps, move).volume()


# ------------------------------------------------------------------- real pieces


@pytest.fixture(scope="module")
def overhand(tmp_path_factory):
    from conftest import stage_values

    spec, values = stage_values(tmp_path_factory.mktemp("verify-speed"), "overhand", "arrangement")
    arr = values["arrangement"]
    pieces = {}
    for part in arr.parts:
        pieces.setdefault(part.piece, []).append(
            so.apply(so.from_arrays(part.vertices, part.triangles), np.asarray(part.assembly_transform)))
    return spec, arr, {k: so.union(v) for k, v in pieces.items()}


def test_real_pieces_string_and_rods_agree_with_the_boolean(overhand):
    spec, arr, pieces = overhand
    s = float(spec.material["string_diameter_mm"])
    caps, rods = M.string_capsules(arr, s), M.rod_bodies(arr)
    certified = 0
    for name, piece in sorted(pieces.items()):
        near = M.bodies_near(caps, piece.bounding_box())
        for bodies in (near, rods):
            old = _old_hull_overlap(piece, bodies)
            assert M.hull_overlap(piece, bodies) == old
            certified += bool(bodies) and cl.hulls_clear(piece, *cl.swept_hulls(bodies))
        # a piece moved down by half a channel meets the string: not certified, measured
        low = so.translate(piece, (0.0, 0.0, -arr.channel_mm / 2))
        near = M.bodies_near(caps, low.bounding_box())
        if near and _old_hull_overlap(low, near) > M.VOLUME_EPS_MM3:
            assert not cl.hulls_clear(low, *cl.swept_hulls(near))
            assert M.hull_overlap(low, near) == _old_hull_overlap(low, near)
    assert certified  # the short cut is taken on the real fixture


def test_a_first_move_sweep_that_clears_clears_the_resting_piece(overhand):
    """The string-in-place short cut: where the string (or the rods) swept back along a
    piece's first removal move certainly misses the piece, the resting string's boolean
    gives 0.0 too; the answer kept in the bodies' memo is the one asked afresh."""
    spec, arr, pieces = overhand
    s = float(spec.material["string_diameter_mm"])
    caps, rods = M.string_capsules(arr, s), M.rod_bodies(arr)
    first = {p.piece: -np.asarray(p.moves[0], dtype=np.float64) for p in arr.parts if p.moves}
    used = 0
    for name, piece in sorted(pieces.items()):
        back = first[name]
        for bodies, near in ((caps, M.bodies_near(caps, piece.bounding_box(), back)), (rods, rods)):
            if not len(near):
                continue
            clear = M.hulls_clear(piece, near, back)
            assert clear == cl.hulls_clear(piece, *cl.swept_hulls(list(near), back))   # afresh, no memo
            assert M.hulls_clear(piece, near, back) == clear and len(near.memo.answers)   # from the memo
            if clear:
                used += 1
                resting = M.bodies_near(bodies, piece.bounding_box()) if bodies is caps else rods
                assert _old_hull_overlap(piece, list(resting)) == 0.0
    assert used  # the short cut is taken on the real fixture


def test_real_removals_agree_with_the_sampled_sweeps(overhand):
    """Every removal move against every piece still in place, and each move reversed
    (which drives the piece into the others): new and old give the same number."""
    spec, arr, pieces = overhand
    step = float(spec.material["string_diameter_mm"]) / 4
    order = sorted({p.piece: p for p in arr.parts}.values(), key=lambda p: p.removal_order)
    remaining = dict(pieces)
    reversed_hits = 0
    for part in order:
        moving = remaining.pop(part.piece)
        for mv in part.moves:
            mv = np.asarray(mv, dtype=np.float64)
            for other in sorted(remaining):
                assert S.sampled_collision(moving, remaining[other], mv, step) == \
                    _old_sampled_collision(moving, remaining[other], mv, step)
                new = S.sampled_collision(moving, remaining[other], -mv, step)
                assert new == _old_sampled_collision(moving, remaining[other], -mv, step)
                reversed_hits += new > M.SLIVER_MM
            moving = so.translate(moving, mv)
    assert reversed_hits  # the reversed moves are caught


def test_a_small_volume_of_the_solid_inside_a_hull_is_caught():
    """A solid of two volumes, the small one wholly inside a capsule's hull."""
    two = so.union([CUBE, so.box(30, 4.5, 4.5, 30.5, 5, 5)])
    caps = [so.capsule_points((29, 4.75, 4.75), (32, 4.75, 4.75), 1.0)]
    assert not cl.hulls_clear(two, *cl.swept_hulls(caps))
    assert M.hull_overlap(two, caps) == _old_hull_overlap(two, caps) > 0.1
