"""The declared grid and the writer's mesh: exactness, canonical order, and manifold3d
giving the same triangles for the same inputs (DESIGN §5 "Output is deterministic")."""

from __future__ import annotations

import hashlib
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from pipeline.geom import solid as so
from pipeline.geom.meshcheck import mesh_report
from pipeline.geom.grid import GRID_MM, at_least, least_on_grid, snap, snap_float, snap_region, steps


def test_grid_values_are_exact_in_float32_and_closed_under_sums():
    rng = np.random.default_rng(3)
    x = snap(rng.uniform(-5000, 5000, size=10000))
    assert np.array_equal(x.astype(np.float32).astype(np.float64), x)
    y = snap(rng.uniform(-5000, 5000, size=10000))
    assert np.array_equal(snap(x + y), x + y) and np.array_equal(snap(x - y), x - y)
    assert np.array_equal(snap(x), x)  # idempotent


def test_snap_moves_a_value_by_at_most_half_a_cell_and_never_to_negative_zero():
    rng = np.random.default_rng(4)
    x = rng.uniform(-300, 300, size=10000)
    assert np.max(np.abs(snap(x) - x)) <= GRID_MM / 2
    assert math.copysign(1.0, snap_float(-1e-9)) > 0


def test_one_ulp_never_moves_a_snapped_value_unless_it_sits_on_a_half_cell():
    rng = np.random.default_rng(5)
    x = rng.uniform(-300, 300, size=100000)
    moved = snap(np.nextafter(x, np.inf)) != snap(x)
    # the chance is 2·ulp/grid ≈ 1e-10 per value: none of 10⁵
    assert not moved.any()
    half = (np.arange(1, 50) + 0.5) * GRID_MM
    assert (snap(np.nextafter(half, np.inf)) != snap(np.nextafter(half, -np.inf))).all()


@pytest.mark.parametrize("length,step,want", [(10.0, 0.5, 20), (10.0 + 1e-12, 0.5, 20), (10.0 - 1e-12, 0.5, 20),
                                              (10.2, 0.5, 21), (0.0, 0.5, 1), (0.3, 0.5, 1)])
def test_sample_counts_are_decided_on_the_grid(length, step, want):
    assert steps(length, step) == want


def _solid():
    box = so.box(0, 0, 0, 40, 30, 10)
    holes = [so.prism([so.circle((5 + 6 * k, 15 + 4 * np.sin(k)), 2.0)], -1, 11) for k in range(6)]
    tube = so.swept_union([so.capsule_points((2, 2, 5), (38, 28, 5), 1.5)])
    return (box - so.union(holes)) - tube


def test_canonical_mesh_is_on_the_grid_sorted_and_closed():
    v, t = so.canonical_mesh(_solid())
    assert v.dtype == np.float32 and t.dtype == np.uint32
    v64 = v.astype(np.float64)
    assert np.array_equal(snap(v64), v64)
    assert np.all(np.diff(np.lexsort((v64[:, 2], v64[:, 1], v64[:, 0]))) == 1)  # vertices sorted
    assert np.all(t[:, 0] < t[:, 1]) and np.all(t[:, 0] < t[:, 2])  # each starts at its least index
    assert len(np.unique(v, axis=0)) == len(v)  # one vertex per position
    report = mesh_report(v, t)
    assert report.open_edges == report.nonmanifold_edges == report.misoriented_edges == 0
    rebuilt = so.from_arrays(v, t)
    assert rebuilt.volume() == pytest.approx(_solid().volume(), rel=1e-5)


SCRIPT = """
import hashlib, sys
sys.path.insert(0, {tests!r})
from geom.test_grid import _solid
from pipeline.geom import solid as so
s = _solid()
raw = s.to_mesh64()
import numpy as np
h = hashlib.sha256(np.asarray(raw.vert_properties).tobytes() + np.asarray(raw.tri_verts).tobytes()).hexdigest()
print(h, hashlib.sha256(so.binary_stl(*so.canonical_mesh(s))).hexdigest())
"""


def _run(prefix=()):
    code = SCRIPT.format(tests=str(REPO / "tests"))
    out = subprocess.run([*prefix, sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_manifold3d_gives_the_same_triangles_for_the_same_inputs():
    """Checked, not assumed: the raw boolean output (before canonical ordering) repeats
    exactly in-process, across processes, and on one core against all of them."""
    first, second = _run(), _run()
    assert first == second
    if shutil.which("taskset"):
        assert _run(("taskset", "-c", "0")) == first
    raw = _solid().to_mesh64()
    again = _solid().to_mesh64()
    assert np.array_equal(np.asarray(raw.vert_properties), np.asarray(again.vert_properties))
    assert np.array_equal(np.asarray(raw.tri_verts), np.asarray(again.tri_verts))
    assert hashlib.sha256(so.binary_stl(*so.canonical_mesh(_solid()))).hexdigest() == first[1]


def test_a_turned_region_snaps_back_to_edges_that_coincide():
    """Two rectangles sharing an edge, turned by an angle whose cosine carries last-bit
    noise: snapped, their union has no sliver and the same vertices for either noise,
    and a later buffer by less than a grid step still works (no precision attached)."""
    import shapely
    from shapely import affinity

    left, right = shapely.box(0.0, 0.0, 10.0, 5.0), shapely.box(10.0, 0.0, 17.0, 5.0)
    outs = set()
    for c in (0.6, np.nextafter(0.6, 1.0)):
        sn = math.sqrt(1.0 - c * c)
        turn = [c, -sn, sn, c, 0.0, 0.0]
        a, b = (snap_region(affinity.affine_transform(r, turn)) for r in (left, right))
        coords = shapely.get_coordinates(shapely.union_all([a, b]).normalize())
        assert np.array_equal(snap(coords), coords)
        outs.add(coords.tobytes())
        assert abs(a.buffer(1e-6).area - a.area) < 1e-3  # not emptied by an attached grid
    assert len(outs) == 1


def test_picks_among_grid_points_do_not_follow_the_last_bit():
    """Two grid spots equally far from a corner, and a spot exactly a limit away from a
    column: one ulp either way must not change the pick or the test."""
    spots = np.array([[-22.0, 0.0], [-17.0, 0.0], [-12.0, 0.0]])
    corner, middle = np.array([-19.5, 0.0]), np.array([50.0, 0.0])
    for nudge in (-1.0, 0.0, 1.0):
        c = corner.copy()
        c[0] = np.nextafter(c[0], c[0] + nudge) if nudge else c[0]
        d = np.hypot(*(spots - c[None, :]).T)
        assert least_on_grid(d, np.hypot(*(spots - middle[None, :]).T)) == 1  # the one further in
        assert least_on_grid(d) == 0  # no tiebreak: the lowest index
        limit = np.hypot(3.0, 4.0)  # 5 mm between grid points (3, 4) apart
        near = np.nextafter(5.0, 5.0 + nudge) if nudge else 5.0
        assert at_least(np.array([near]), limit).tolist() == [True]
    assert at_least(np.array([5.0 - 0.01]), 5.0).tolist() == [False]
