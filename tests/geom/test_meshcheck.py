"""Tests for :mod:`pipeline.geom.meshcheck`: closed forms, brute force and properties.

Meshes are made with manifold3d and written with :func:`pipeline.geom.solid.binary_stl`, then
judged on the bytes read back, as verify will.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from pipeline.geom import meshcheck as mc
from pipeline.geom import selfcross as sc
from pipeline.geom import solid as so
from pipeline.geom.grid import GRID_MM, snap_float

# --------------------------------------------------------------------------- helpers (independent)


def stl_of(*solids_or_arrays) -> bytes:
    """One binary STL holding every given manifold or (vertices, triangles)."""
    vs, ts, n = [], [], 0
    for s in solids_or_arrays:
        v, t = s if isinstance(s, tuple) else so.arrays(s)
        vs.append(np.asarray(v, dtype=np.float32))
        ts.append(np.asarray(t, dtype=np.int64) + n)
        n += len(v)
    return so.binary_stl(np.vstack(vs), np.vstack(ts))


def read(*solids_or_arrays):
    return mc.read_binary_stl(stl_of(*solids_or_arrays))


def cube(x0=0.0, y0=0.0, z0=0.0, size=10.0):
    return so.box(x0, y0, z0, x0 + size, y0 + size, z0 + size)


def lp_meet(P, Q, free):
    """Brute force: do triangles P, Q ((3, 3)) share a point whose weight on P's corners
    ``free`` (a mask) is positive? (A linear programme over barycentric weights.)"""
    from scipy.optimize import linprog

    a = np.zeros((5, 6))
    a[:3, :3], a[:3, 3:] = P.T, -Q.T
    a[3, :3] = a[4, 3:] = 1.0
    c = np.zeros(6)
    c[:3] = -np.asarray(free, dtype=float)
    res = linprog(c, A_eq=a, b_eq=[0, 0, 0, 1, 1], bounds=[(0, None)] * 6, method="highs")
    if res.status != 0:
        return False
    return -res.fun > 1e-7 if np.any(~np.asarray(free)) else True


# --------------------------------------------------------------------------- reading


def test_cube_reads_back_closed_with_its_exact_volume():
    v, t = read(cube())
    assert v.dtype == np.float32 and t.dtype == np.int64 and len(v) == 8 and len(t) == 12
    r = mc.mesh_report(v, t)
    assert r.is_ok and not r.problems()
    assert r.volume_mm3 == 1000.0 and r.volumes_mm3 == (1000.0,) and r.areas_mm2 == (600.0,)
    assert (r.open_edges, r.nonmanifold_edges, r.misoriented_edges, r.components) == (0, 0, 0, 1)


def test_prism_over_a_polygon_has_the_polygon_area_times_height():
    n, radius, h = 32, 5.0, 7.0
    v, t = read(so.prism([so.circle((1.0, 2.0), radius, n)], 0.0, h))
    r = mc.mesh_report(v, t)
    assert r.is_ok
    # circumscribing n-gon: area n r² tan(π/n), its circumradius one grid cell larger
    # (so it still circumscribes once snapped) and its corners on the grid
    big = (radius + GRID_MM * math.cos(math.pi / n)) ** 2
    assert r.volume_mm3 == pytest.approx(n * big * math.tan(math.pi / n) * h, rel=2e-4)


def test_vertices_merge_by_identical_float32_position_and_minus_zero_is_zero():
    v, t = so.arrays(cube())
    v = v.copy()
    corners = v[t].reshape(-1, 3).copy()  # every corner its own vertex
    corners[corners == 0.0] = -0.0  # one sign of zero here, the other in the rest
    corners[::2][corners[::2] == 0.0] = 0.0
    soup = np.arange(len(corners)).reshape(-1, 3)
    data = so.binary_stl(corners, soup)
    vv, tt = mc.read_binary_stl(data)
    assert len(vv) == 8 and mc.mesh_report(vv, tt).is_ok
    # lexicographic, deterministic
    assert np.array_equal(vv, vv[np.lexsort((vv[:, 2], vv[:, 1], vv[:, 0]))])
    assert all(np.array_equal(a, b) for a, b in zip(mc.read_binary_stl(data), (vv, tt)))
    # one ulp apart is not the same position
    corners[0, 0] = np.nextafter(corners[0, 0], np.float32(1.0))
    vv, tt = mc.read_binary_stl(so.binary_stl(corners, soup))
    assert len(vv) == 9 and mc.mesh_report(vv, tt).open_edges == 4  # its two edges, both sides


def test_merge_agrees_with_trimesh():
    import trimesh

    m = so.union([so.box(0, 0, 0, 20, 10, 5), so.hull(so.cylinder_points((15.0, 5.0), 4.0, 0.0, 9.0, 24))])
    data = stl_of(m)
    v, t = mc.read_binary_stl(data)
    import io

    tm = trimesh.load(io.BytesIO(data), file_type="stl")
    assert len(tm.vertices) == len(v) and len(tm.faces) == len(t)
    assert np.array_equal(np.unique(np.asarray(tm.vertices, dtype=np.float32), axis=0), v)


@pytest.mark.parametrize("cut", [0, 50, 83, 84 + 49])
def test_truncated_files_are_rejected(cut):
    data = stl_of(cube())
    with pytest.raises(ValueError, match="STL"):
        mc.read_binary_stl(data[:cut] if cut else b"")


def test_trailing_bytes_nan_and_ascii_are_rejected():
    data = stl_of(cube())
    with pytest.raises(ValueError, match="declares 12 triangles"):
        mc.read_binary_stl(data + b"\0")
    bad = bytearray(data)
    bad[84 + 12:84 + 16] = struct.pack("<f", float("nan"))
    with pytest.raises(ValueError, match="triangle 0 has a NaN"):
        mc.read_binary_stl(bytes(bad))
    with pytest.raises(ValueError, match="ASCII"):
        mc.read_binary_stl(b"solid cube\n  facet normal 0 0 1\n" + b" " * 80)


def test_triangles_with_two_corners_at_one_position_are_dropped_and_counted():
    v, t = so.arrays(cube())
    extra = np.array([[t[0, 0], t[0, 0], t[0, 1]]])
    vv, tt, dropped = mc.read_binary_stl(so.binary_stl(v, np.vstack([t, extra])), with_dropped=True)
    assert dropped == 1 and len(tt) == 12
    r = mc.stl_report(so.binary_stl(v, np.vstack([t, extra])))
    assert r.dropped_triangles == 1 and not r.is_ok and r.open_edges == 0
    assert mc.read_binary_stl(so.binary_stl(v, np.vstack([t, extra])))[1].shape == (12, 3)


# --------------------------------------------------------------------------- topology


def test_two_cubes_sharing_an_edge_have_one_edge_in_four_triangles_and_two_components():
    # the shared edge x = y = 10, 0 ≤ z ≤ 10 is a cube edge of each, hence a triangle edge
    # of two triangles of each: one undirected edge used four times, nothing else wrong
    r = mc.mesh_report(*read(cube(), cube(10.0, 10.0, 0.0)))
    assert (r.nonmanifold_edges, r.max_edge_use, r.open_edges, r.misoriented_edges) == (1, 4, 0, 0)
    assert r.components == 2 and r.volumes_mm3 == (1000.0, 1000.0) and not r.is_ok
    assert r.nonmanifold_edge_at == (10.0, 10.0, 5.0)


def test_a_double_sided_fin_on_a_cube_edge_is_a_zero_volume_component():
    v, t = so.arrays(cube())
    v = np.vstack([v, [[5.0, -5.0, 15.0]]]).astype(np.float32)
    p = int(np.flatnonzero((v == [0, 0, 10]).all(axis=1))[0])
    q = int(np.flatnonzero((v == [10, 0, 10]).all(axis=1))[0])
    fin = np.array([[p, q, 8], [q, p, 8]])
    vv, tt = mc.read_binary_stl(so.binary_stl(v, np.vstack([t, fin])))
    r = mc.mesh_report(vv, tt)
    assert r.fins == 1 and r.components == 2 and r.nonmanifold_edges == 1 and not r.is_ok
    assert r.volumes_mm3 == (1000.0, 0.0) and r.volume_mm3 == 1000.0
    assert r.fin_at == pytest.approx((5.0, -5.0 / 3, 35.0 / 3))
    # the two fin triangles coincide: a self-intersection too
    assert sc.self_intersections(vv, tt).tolist() == [[12, 13]]


def test_a_flipped_triangle_misorients_its_three_edges():
    v, t = so.arrays(cube())
    t = t.astype(np.int64).copy()
    t[5] = t[5, ::-1]
    r = mc.mesh_report(*mc.read_binary_stl(so.binary_stl(v, t)))
    assert (r.misoriented_edges, r.open_edges, r.nonmanifold_edges, r.components) == (3, 0, 0, 1)
    assert not r.is_ok and r.misoriented_edge_at is not None


def test_a_removed_triangle_leaves_three_open_edges():
    v, t = so.arrays(cube())
    r = mc.mesh_report(*mc.read_binary_stl(so.binary_stl(v, t[1:])))
    assert (r.open_edges, r.nonmanifold_edges, r.misoriented_edges) == (3, 0, 0) and not r.is_ok


def test_an_inside_out_cube_has_negative_volume_and_zero_area_triangles_count():
    v, t = so.arrays(cube())
    r = mc.mesh_report(v, t[:, ::-1])
    assert r.volume_mm3 == -1000.0 and not r.is_ok
    flat = np.vstack([v, [[5.0, 0.0, 0.0]]])  # on the edge (0,0,0)-(10,0,0)
    a = int(np.flatnonzero((v == [0, 0, 0]).all(axis=1))[0])
    b = int(np.flatnonzero((v == [10, 0, 0]).all(axis=1))[0])
    assert mc.mesh_report(flat, np.vstack([t, [[a, b, 8]]])).degenerate_triangles == 1


def test_disjoint_cubes_are_two_components_each_with_its_volume():
    r = mc.mesh_report(*read(cube(), cube(20.0, 0.0, 0.0, 5.0)))
    assert r.components == 2 and r.volumes_mm3 == (1000.0, 125.0) and r.fins == 0 and not r.is_ok


# --------------------------------------------------------------------------- self-intersections


def test_overlapping_cubes_give_exactly_the_pairs_a_brute_force_finds():
    v, t = read(cube(), cube(5.0, 5.0, 5.0))
    got = {tuple(p) for p in sc.self_intersections(v, t).tolist()}
    want = set()
    vv = v.astype(np.float64)
    for i in range(len(t)):
        for j in range(i + 1, len(t)):
            shared = set(t[i]) & set(t[j])
            if shared:
                continue  # a cube's own triangles meet only at their shared corners
            if lp_meet(vv[t[i]], vv[t[j]], [True] * 3):
                want.add((i, j))
    assert got == want and len(got) > 0
    assert all(i < 12 <= j for i, j in got)


def test_pairs_among_marked_triangles_are_the_full_answer_filtered():
    v, t = read(cube(), cube(5.0, 5.0, 5.0), cube(7.0, -3.0, 2.0, 4.0))
    every = [tuple(p) for p in sc.self_intersections(v, t, limit=10_000).tolist()]
    assert len(every) > 20
    rng = np.random.default_rng(3)
    for share in (0.05, 0.3, 1.0):
        marked = rng.random(len(t)) < share
        got = [tuple(p) for p in sc.self_intersections(v, t, limit=10_000, among=marked).tolist()]
        assert got == [(i, j) for i, j in every if marked[i] or marked[j]]  # same pairs, same order
    assert len(sc.self_intersections(v, t, among=np.zeros(len(t), dtype=bool))) == 0


@pytest.mark.parametrize("solid", ["sphere", "cylinder", "boolean"])
def test_clean_manifolds_do_not_self_intersect(solid):
    import manifold3d as m3

    if solid == "sphere":
        m = m3.Manifold.sphere(6.0, 48)
    elif solid == "cylinder":
        m = m3.Manifold.cylinder(10.0, 4.0, 4.0, 64)
    else:
        m = so.box(0, 0, 0, 30, 20, 8) - m3.Manifold.cylinder(20.0, 3.0, 3.0, 40).translate((10, 10, -5))
    v, t = read(m)
    assert mc.mesh_report(v, t).is_ok
    assert len(sc.self_intersections(v, t)) == 0


HINGE = np.array([[0, 0, 0], [10, 0, 0], [5, 5, 0]], dtype=np.float32)


@pytest.mark.parametrize("apex, meets", [
    ((5, 0, 5), False),  # a right-angled hinge
    ((5, -5, 0), False),  # flat, on the other side of the shared edge
    ((5, 3, 1e-3), False),  # almost folded flat, but not quite
    ((5, 3, 0), True),  # folded flat onto the first
    ((12, 3, 0), True),  # folded flat, reaching past it
])
def test_triangles_sharing_an_edge_meet_only_when_folded_flat(apex, meets):
    v = np.vstack([HINGE, [apex]]).astype(np.float32)
    t = np.array([[0, 1, 2], [1, 0, 3]])
    assert (len(sc.self_intersections(v, t)) == 1) == meets


@pytest.mark.parametrize("c, d", [
    ((-5, 5, 0), (-5, -5, 0)),  # coplanar, the corners apart
    ((-5, 5, 0), (6, 1, 0)),  # coplanar, the corners overlap
    ((0, -5, 3), (-5, -5, 3)),  # tilted away
    ((6, 1, -1), (6, 2, 1)),  # through the first triangle beyond the shared corner
])
def test_triangles_sharing_a_vertex_meet_only_beyond_it(c, d):
    v = np.array([HINGE[0], HINGE[1], HINGE[2], c, d], dtype=np.float32)
    t = np.array([[0, 1, 2], [0, 3, 4]])
    want = lp_meet(v[t[0]].astype(float), v[t[1]].astype(float), [False, True, True])
    assert (len(sc.self_intersections(v, t)) == 1) == want


def test_a_triangle_piercing_another_is_one_pair_and_one_touching_it_too():
    base = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0]], dtype=np.float32)
    spike = np.array([[2, 2, -3], [3, 2, 4], [2, 3, 4]], dtype=np.float32)
    t = np.array([[0, 1, 2], [3, 4, 5]])
    assert sc.self_intersections(np.vstack([base, spike]), t).tolist() == [[0, 1]]
    touch = spike.copy()
    touch[:, 2] -= touch[:, 2].min()  # one corner resting on the base triangle
    assert sc.self_intersections(np.vstack([base, touch]), t).tolist() == [[0, 1]]
    lifted = touch.copy()
    lifted[:, 2] += np.float32(1e-3)
    assert len(sc.self_intersections(np.vstack([base, lifted]), t)) == 0


def test_random_pairs_agree_with_a_linear_programme():
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(400):
        kind = trial % 3  # 0 apart, 1 sharing a vertex, 2 sharing an edge
        if trial % 2:
            pts = rng.integers(0, 3, size=(6, 3)).astype(np.float32)  # degenerate-rich
        else:
            pts = rng.random((6, 3)).astype(np.float32)
        if trial % 5 == 0:
            pts[:, 2] = 0  # coplanar
        t1, t2 = [0, 1, 2], [[3, 4, 5], [3, 0, 5], [1, 0, 5]][kind]
        used = sorted(set(t1 + t2))
        if len({tuple(p) for p in pts[used].tolist()}) < len(used):
            continue
        area = [np.linalg.norm(np.cross(*(pts[tt[1:]].astype(float) - pts[tt[0]]))) for tt in (t1, t2)]
        if min(area) < 1e-9:
            continue
        free = [k not in t2 for k in t1]
        want = lp_meet(pts[t1].astype(float), pts[t2].astype(float), free)
        got = len(sc.self_intersections(pts, np.array([t1, t2]))) == 1
        assert got == want, (kind, pts.tolist())
        checked += 1
    assert checked > 250


def test_orientation_predicates_are_exact_where_floats_are_not():
    from fractions import Fraction

    rng = np.random.default_rng(3)
    k = 400
    a, b, c = (rng.random((k, 3)).astype(np.float32) * 200 - 50 for _ in range(3))
    s, u = rng.random((k, 1)), rng.random((k, 1))
    d = (a + s * (b - a) + u * (c - a)).astype(np.float32)  # on the plane up to rounding
    d[::5] = ((a[::5].astype(float) + b[::5]) / 2).astype(np.float32)
    a, b, c, d = (x.astype(np.float64) for x in (a, b, c, d))

    def det3(p, q, r, w):
        p, q, r, w = ([Fraction(float(x)) for x in y] for y in (p, q, r, w))
        e = [[q[i] - p[i] for i in range(3)], [r[i] - p[i] for i in range(3)], [w[i] - p[i] for i in range(3)]]
        x = (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) + e[0][1] * (e[1][2] * e[2][0] - e[1][0] * e[2][2])
             + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]))
        return (x > 0) - (x < 0)

    want = [det3(*row) for row in zip(a, b, c, d)]
    assert mc.orient3d(a, b, c, d).tolist() == want and 0 in want
    a2, b2, d2 = a[:, :2], b[:, :2], d[:, :2].copy()
    d2[::5] = ((a2[::5] + b2[::5]) / 2).astype(np.float32)

    def det2(p, q, r):
        p, q, r = ([Fraction(float(x)) for x in y] for y in (p, q, r))
        x = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return (x > 0) - (x < 0)

    assert mc.orient2d(a2, b2, d2).tolist() == [det2(*row) for row in zip(a2, b2, d2)]


# --------------------------------------------------------------------------- wall thickness


def notched_box(wall=0.37):
    """A 40 × 40 × 10 box with a pocket (5 mm walls, 2 mm floor) and a 0.4 × 1 mm notch cut
    in from outside that leaves ``wall`` before the pocket."""
    body = so.box(0, 0, 0, 40, 40, 10) - so.box(5, 5, 2, 35, 35, 11)
    return body - so.box(20, -1, 3, 20.4, 5 - wall, 4)


def test_a_local_sliver_wall_is_found_exactly_and_located():
    v, t = read(notched_box())
    assert mc.mesh_report(v, t).is_ok
    w = mc.min_wall_thickness(v, t, 1.2)
    assert w.thickness_mm == pytest.approx(snap_float(0.37), abs=1e-5)  # the box is built on the grid
    assert w.thin_pairs > 0
    for p in (w.at, w.opposite):
        assert 20 - 1e-6 <= p[0] <= 20.4 + 1e-6 and 3 - 1e-6 <= p[2] <= 4 + 1e-6
    assert sorted([w.at[1], w.opposite[1]]) == pytest.approx([4.63, 5.0], abs=GRID_MM)
    # the same part, thicker there: the floor (2 mm) is beyond the search, nothing is thin
    w2 = mc.min_wall_thickness(*read(notched_box(1.5)), 1.2)
    assert w2.thickness_mm == pytest.approx(1.5, abs=1e-5) and w2.thin_pairs == 0
    assert mc.min_wall_thickness(v, t, 1.2) == w  # deterministic


def test_a_thick_slab_has_no_wall_within_the_search():
    w = mc.min_wall_thickness(*read(so.box(0, 0, 0, 50, 50, 10)), 1.2)
    assert w.thickness_mm == math.inf and w.at is None and w.thin_pairs == 0
    w = mc.min_wall_thickness(*read(so.box(0, 0, 0, 50, 50, 10)), 8.0)  # search 12 mm
    assert w.thickness_mm == pytest.approx(10.0) and w.thin_pairs == 0


def test_a_cylinder_shell_is_as_thick_as_its_polygons_allow():
    from shapely.geometry import Polygon

    # circumscribing polygons of one phase: flat faces 1.5 mm apart, corners on the grid
    ring = Polygon(so.circle((0.0, 0.0), 6.5), [so.circle((0.0, 0.0), 5.0)])
    w = mc.min_wall_thickness(*read(so.prism([ring], 0.0, 10.0)), 1.2)
    assert w.thickness_mm == pytest.approx(1.5, abs=GRID_MM)
    # manifold3d's cylinders have their corners on the circle: 1.5 cos(π/n) between facets
    import manifold3d as m3

    n = 48
    shell = m3.Manifold.cylinder(10.0, 6.5, 6.5, n) - m3.Manifold.cylinder(12.0, 5.0, 5.0, n).translate((0, 0, -1))
    w = mc.min_wall_thickness(*read(shell), 1.2)
    assert w.thickness_mm == pytest.approx(1.5 * math.cos(math.pi / n), abs=GRID_MM)


@pytest.mark.parametrize("deg, thickness", [(45.0, math.inf), (20.0, 0.0)])
def test_wedges_wider_than_the_opposing_cone_are_corners_sharper_ones_blades(deg, thickness):
    tip = so.prism([np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0 * math.tan(math.radians(deg))]])], 0.0, 10.0)
    w = mc.min_wall_thickness(*read(tip), 1.2)
    assert w.thickness_mm == thickness


def test_a_face_seen_past_an_oblique_one_is_not_a_wall():
    below = [[0, 0, 0], [0, 0.5, 0], [0.5, 0, 0]]  # normal −z: material above it
    above = [[0, 0, 1], [0.5, 0, 1], [0, 0.5, 1]]  # normal +z, 1 mm up
    slope = [[-1, -0.1, 0.15], [2, -0.1, 0.15], [2, 0.6, 0.85], [-1, 0.6, 0.85]]  # 45°, in between
    v = np.array(below + above + slope, dtype=np.float32)
    t = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8], [6, 8, 9]])
    assert mc.min_wall_thickness(v, t[:2], 1.2).thickness_mm == pytest.approx(1.0)
    assert mc.min_wall_thickness(v, t, 1.2).thickness_mm == math.inf


def test_a_partly_hidden_pair_takes_its_least_visible_vertex():
    below = [[0, 0, 0], [0, 0.5, 0], [0.5, 0, 0]]
    above = [[0, 0, 1], [0.5, 0, 1.05], [0, 0.5, 1]]  # tilted: 1 mm deep at x = 0, 1.05 at x = 0.5
    slope = [[-1, -0.1, 0.15], [0.2, -0.1, 0.15], [0.2, 0.6, 0.85], [-1, 0.6, 0.85]]  # hides x < 0.2
    v = np.array(below + above + slope, dtype=np.float32)
    t = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8], [6, 8, 9]])
    assert mc.min_wall_thickness(v, t[:2], 1.2).thickness_mm == pytest.approx(1.0, abs=1e-6)
    w = mc.min_wall_thickness(v, t, 1.2)
    # measured from either face, at a vertex of the overlap whose ray passes x ≥ 0.2
    assert 1.02 < w.thickness_mm <= 1.05 / math.cos(math.atan(0.1)) + 1e-6
    assert min(w.at[0], w.opposite[0]) >= 0.2 - 1e-6
