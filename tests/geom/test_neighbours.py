"""The numpy replacements for scipy on a cold build's path (pipeline.geom.neighbours,
pipeline.geom.components, pipeline.geom.taut.triangulation) against scipy itself, which
the tests may import: the same pairs, distances and components bit for bit, the same
Delaunay triangles, and the same taut paths from either triangulation."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from pipeline.geom import neighbours as nb
from pipeline.geom.components import connected_components
from pipeline.geom.taut import sleeve, triangulation

scipy_spatial = pytest.importorskip("scipy.spatial")


def _instance(seed):
    """Points and a radius: uniform, a lattice (many pairs exactly at the radius: the
    boundary rule), or a wide spread."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    if seed % 3 == 0:
        return rng.uniform(-50, 50, (n, 2)), float(rng.uniform(0.1, 20))
    if seed % 3 == 1:
        step = float(rng.choice([0.5, 0.1, 1 / 3, 0.7]))
        pts = rng.integers(0, 12, (n, 2)).astype(float) * step
        return pts, step * float(rng.choice([1.0, 2.0, 5 ** 0.5, 2 ** 0.5]))
    return rng.normal(0, 1, (n, 2)) * 1e3, float(rng.uniform(1, 500))


def _kd_pairs(pts, r):
    ref = scipy_spatial.cKDTree(pts).query_pairs(r, output_type="ndarray")
    return ref[np.lexsort((ref[:, 1], ref[:, 0]))] if len(ref) else ref.reshape(0, 2)


@pytest.mark.parametrize("seed", range(60))
def test_close_pairs_are_the_kd_trees(seed, monkeypatch):
    pts, r = _instance(seed)
    want = _kd_pairs(pts, r)
    assert np.array_equal(nb.close_pairs(pts, r), want)
    monkeypatch.setattr(nb, "BLOCK_PAIRS", 5)      # many blocks
    monkeypatch.setattr(nb, "ALL_PAIRS_N", 1)      # the buckets even for a few points
    assert np.array_equal(nb.close_pairs(pts, r), want)


def test_close_pairs_at_the_radius_and_with_a_tiny_one():
    # 3-4-5 triangles: squared distances exactly r² count, one ulp beyond does not
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0], [np.nextafter(9.0, 10.0), 12.0]])
    assert nb.close_pairs(pts, 5.0).tolist() == [[0, 1], [1, 2]] == _kd_pairs(pts, 5.0).tolist()
    # a radius far below the spread: the buckets are capped (MAX_BUCKETS), the pairs stay
    rng = np.random.default_rng(3)
    wide = np.vstack([rng.uniform(0, 1e6, (200, 2)), [[5.0, 5.0], [5.0, 5.0 + 1e-9]]])
    assert np.array_equal(nb.close_pairs(wide, 2e-9), _kd_pairs(wide, 2e-9))
    assert nb.close_pairs(wide[:1], 1.0).shape == (0, 2)


@pytest.mark.parametrize("seed", range(30))
def test_near_any_is_the_ball_query(seed):
    pts, r = _instance(seed)
    rng = np.random.default_rng(seed + 100)
    centres = pts[rng.integers(0, len(pts), 6)] + rng.normal(0, r / 3, (6, 2)) * (seed % 2)
    want = np.zeros(len(pts), dtype=bool)
    for near in scipy_spatial.cKDTree(pts).query_ball_point(centres, r):
        want[near] = True
    assert np.array_equal(nb.near_any(pts, centres, r), want)


@pytest.mark.parametrize("seed", range(20))
def test_directed_hausdorff_is_scipys_to_the_bit(seed):
    from scipy.spatial.distance import directed_hausdorff

    rng = np.random.default_rng(seed)
    a = rng.uniform(-60, 60, (int(rng.integers(1, 500)), 2))
    b = rng.uniform(-60, 60, (int(rng.integers(1, 500)), 2))
    assert nb.directed_hausdorff(a, b) == directed_hausdorff(a, b)[0]
    assert nb.directed_hausdorff(b, a, chunk=7) == directed_hausdorff(b, a)[0]


@pytest.mark.parametrize("seed", range(20))
def test_components_are_scipys(seed):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components as scipy_components

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3000))
    e = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, e), rng.integers(0, n, e)
    if seed % 2:   # long paths in a shuffled numbering: many hooking rounds
        perm = rng.permutation(n)
        a, b = perm[:-1], perm[1:]
    count, labels = connected_components(n, a, b)
    k, ref = scipy_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    assert count == k
    # the same partition; ours numbered by each component's smallest node
    _, first = np.unique(ref, return_index=True)
    rank = np.empty(k, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(k)
    assert np.array_equal(labels, rank[ref])


def _frame(rng, m, lattice=False):
    C = (rng.integers(0, 8, (m, 2)) * 7.5) if lattice else rng.uniform(0, 100, (m, 2))
    C = np.unique(C, axis=0)
    P = rng.uniform(0, 100, (5, 2))
    X, _, _ = sleeve._mesh(C, P)
    return C, np.asarray(X)


@pytest.mark.parametrize("seed", range(20))
def test_geos_triangulation_is_qhulls_delaunay(seed):
    rng = np.random.default_rng(seed)
    C, pts = _frame(rng, int(rng.integers(1, 80)))
    simp, neigh = triangulation.frame_delaunay(pts)
    tri = scipy_spatial.Delaunay(pts)
    assert sorted(map(sorted, simp.tolist())) == sorted(map(sorted, tri.simplices.tolist()))
    # neighbours: across the edge opposite vertex j lies the triangle holding that edge reversed
    for t, (row, nrow) in enumerate(zip(simp.tolist(), neigh.tolist())):
        for j in range(3):
            u, v = row[(j + 1) % 3], row[(j + 2) % 3]
            if nrow[j] < 0:
                assert {u, v} <= set(range(len(pts) - 4, len(pts)))
            else:
                other = simp[nrow[j]].tolist()
                assert any((other[k], other[(k + 1) % 3]) == (v, u) for k in range(3))


@pytest.mark.parametrize("seed", range(8))
def test_cocircular_lattice_still_triangulates(seed):
    """Lattice centres (many cocircular quadruples, where Delaunay is not unique): either
    a checked triangulation or None (Qhull's then), never a wrong one."""
    rng = np.random.default_rng(seed)
    C, pts = _frame(rng, 40, lattice=True)
    got = triangulation.frame_delaunay(pts)
    if got is not None:
        simp = got[0]
        assert len(simp) == 2 * len(pts) - 6
        area = sum(sleeve.orient_many(pts[s[0]], pts[s[1]], pts[s[2]]) for s in simp.tolist()) / 2
        side = pts[-4:].max(axis=0) - pts[-4:].min(axis=0)
        assert math.isclose(area, side[0] * side[1], rel_tol=1e-12)


def test_a_bad_geos_output_falls_back_to_qhull(monkeypatch):
    import shapely

    rng = np.random.default_rng(5)
    C = rng.uniform(0, 100, (30, 2))
    P = np.array([[-5.0, -5.0], [105.0, 105.0]])
    want = sleeve._mesh(C, P)
    real = shapely.delaunay_triangles

    def short(geom):   # one triangle lost
        parts = shapely.get_parts(real(geom))
        return shapely.geometrycollections(list(parts[1:]))

    monkeypatch.setattr(shapely, "delaunay_triangles", short)
    X = np.asarray(want[0])
    assert triangulation.frame_delaunay(X) is None
    X2, S2, N2 = sleeve._mesh(C, P)     # Qhull's: the same Delaunay triangles
    assert sorted(map(sorted, S2)) == sorted(map(sorted, want[1]))


@pytest.mark.parametrize("seed", range(12))
def test_taut_paths_do_not_depend_on_the_triangulation(seed, monkeypatch):
    from tests.geom.test_taut import random_instance

    from pipeline.geom.taut.path import taut_path

    pts, C, R = random_instance(seed)
    geos = taut_path(pts, C, R).to_dict()
    monkeypatch.setattr(triangulation, "frame_delaunay", lambda *a: None)
    assert taut_path(pts, C, R).to_dict() == geos


def test_a_cold_path_imports_no_scipy():
    """The stages' geometry runs without scipy (its import is ~1 s of a cold build)."""
    code = """
import sys, numpy as np
from pipeline.geom.taut.path import taut_path
from pipeline.geom import meshcheck, neighbours, planar, simplify
from pipeline.layout import finish, loose
from pipeline.verify import string_in_place
t = np.linspace(0, 6.0, 200)
path = taut_path(np.stack([t * 10, np.sin(t) * 20], axis=1), np.array([[15.0, 0.0], [40.0, 2.0]]), np.array([3.0, 3.0]))
neighbours.close_pairs(path.sample(0.5), 1.0)
cube = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
meshcheck.mesh_report(cube, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
bad = sorted(m for m in sys.modules if m == "scipy" or m.startswith("scipy."))
assert not bad, bad
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
