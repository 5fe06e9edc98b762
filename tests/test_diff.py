"""knotfix diff: per-part volume, bbox, triangles and Hausdorff distance; other files byte-wise; exit codes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import run_cli, shared_workspace
from pipeline.diff import (COVER, PartStats, Surface, diff_paths, diff_trees, format_report, hausdorff,
                           mesh_stats, parse_stl, point_triangle_distance, report_json, sample_surface,
                           stats_changes, within_tolerance)
from pipeline.errors import KnotError
from pipeline.geom.solid import arrays, binary_stl, box


def cube(x1=10.0, y1=10.0, z1=10.0):
    """Binary STL of the box [0, x1] × [0, y1] × [0, z1] (mm), as manifold3d triangulates it."""
    return binary_stl(*arrays(box(0.0, 0.0, 0.0, x1, y1, z1)))


def tris_of(data):
    return parse_stl(data)


def split_at_centroids(data):
    """The same surface with every triangle split in three at its centroid (float32 exact here)."""
    t = parse_stl(data).astype(np.float32)
    g = t.mean(axis=1)
    pieces = np.concatenate([np.stack([t[:, 0], t[:, 1], g], 1), np.stack([t[:, 1], t[:, 2], g], 1),
                             np.stack([t[:, 2], t[:, 0], g], 1)])
    return binary_stl(pieces.reshape(-1, 3), np.arange(3 * len(pieces)).reshape(-1, 3))


def moved_corner(data, by_mm):
    """The cube with its (max, max, max) corner moved outwards along (1, 1, 1) by ``by_mm``."""
    t = parse_stl(data).reshape(-1, 3).astype(np.float32)
    top = np.all(t == t.max(axis=0), axis=1)
    t[top] += np.float32(by_mm / math.sqrt(3.0))
    return binary_stl(t, np.arange(len(t)).reshape(-1, 3))


def folder(root, files):
    for rel, data in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    return root


def build_like(**extra):
    files = {"parts/top.stl": cube(), "parts/bottom.stl": cube(20.0, 10.0, 5.0),
             "previews/layout.svg": b"<svg>layout</svg>\n", "manifest.json": b'{"name": "x"}\n'}
    files.update(extra)
    return {k: v for k, v in files.items() if v is not None}


# --------------------------------------------------------------------- reading and stats


def test_parse_round_trips_binary_stl():
    v, t = arrays(box(0.0, 0.0, 0.0, 3.0, 4.0, 5.0))
    got = parse_stl(binary_stl(v, t))
    assert got.shape == (len(t), 3, 3) and np.array_equal(got, v[t].astype(np.float64))


def test_stats_of_a_box_are_closed_form():
    s = mesh_stats(tris_of(cube(3.0, 4.0, 5.0)))
    assert s.volume_mm3 == pytest.approx(60.0, abs=1e-9)
    assert s.area_mm2 == pytest.approx(2 * (12 + 15 + 20), abs=1e-9)
    assert s.bbox_mm == ((0.0, 0.0, 0.0), (3.0, 4.0, 5.0)) and s.triangles == 12


@pytest.mark.parametrize("data, message", [
    (b"", "shorter than the 84-byte header"),
    (cube()[:-7], "truncated binary STL"),
    (cube() + b"\0", "bytes after the last triangle"),
    (b"solid cube\n  facet normal 0 0 1\n" + b" " * 100, "ASCII STL"),
    (b'{"name": "overhand", "units": "mm", "parts": []}' + b" " * 100, "not a binary STL"),
])
def test_bad_stl_is_a_user_error(data, message):
    with pytest.raises(KnotError, match=message) as exc:
        parse_stl(data, "parts/x.stl")
    assert exc.value.file == "parts/x.stl" and exc.value.fix


def test_non_finite_coordinate_is_a_user_error():
    data = bytearray(cube())
    data[84 + 12:84 + 16] = np.float32(np.nan).tobytes()  # triangle 0, corner 0, x
    with pytest.raises(KnotError, match="triangle 0 has a NaN or infinite coordinate"):
        parse_stl(bytes(data), "x.stl")


# --------------------------------------------------------------------- distances


def test_point_triangle_distance_is_exact():
    rng = np.random.default_rng(7)
    tri = rng.normal(size=(400, 3, 3))
    tri[:50, 2] = tri[:50, 0] + 1e-9 * rng.normal(size=(50, 3))  # nearly degenerate: a segment
    p = 2.0 * rng.normal(size=(400, 3))
    d = point_triangle_distance(p, tri)
    # a dense barycentric grid on each triangle: its nearest node is never nearer than the
    # closest point, and no farther than the grid's covering radius
    n = 80
    g = np.array([(i / n, j / n) for i in range(n + 1) for j in range(n + 1 - i)])
    nodes = tri[:, None, 0] + g[None, :, :1] * (tri[:, None, 1] - tri[:, None, 0]) \
        + g[None, :, 1:] * (tri[:, None, 2] - tri[:, None, 0])
    grid = np.linalg.norm(nodes - p[:, None], axis=2).min(axis=1)
    longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    assert np.all(d <= grid + 1e-12)
    assert np.all(grid - d <= longest / n)
    # closed forms: above the face, beyond an edge, beyond a corner
    t = np.array([[[0.0, 0, 0], [4, 0, 0], [0, 4, 0]]] * 3)
    q = np.array([[1.0, 1, 3], [2, -2, 0], [-3, -4, 0]])
    assert point_triangle_distance(q, t) == pytest.approx([3.0, 2.0, 5.0], abs=1e-12)


@pytest.mark.parametrize("tri", [
    [[0.0, 0, 0], [10, 0, 0], [3, 7, 0]],          # an ordinary triangle
    [[0.0, 0, 0], [100, 0, 0], [50, 0.01, 0]],     # a long sliver (cap)
    [[0.0, 0, 0], [0.2, 0, 0], [60, 0.1, 5]],      # a needle
])
def test_samples_cover_the_triangle(tri):
    tri = np.array([tri])
    spacing = 0.5
    points, owner = sample_surface(tri, spacing)
    assert np.all(owner == 0)
    for corner in tri[0]:  # every vertex is a sample
        assert np.min(np.linalg.norm(points - corner, axis=1)) == 0.0
    rng = np.random.default_rng(3)
    u, v = rng.random((2, 20000))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    probe = tri[0, 0] + u[:, None] * (tri[0, 1] - tri[0, 0]) + v[:, None] * (tri[0, 2] - tri[0, 0])
    far = np.max(np.min(np.linalg.norm(probe[:, None] - points[None], axis=2), axis=1))
    assert far <= COVER * spacing
    area = 0.5 * np.linalg.norm(np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0]))
    longest = np.linalg.norm(tri[0] - np.roll(tri[0], 1, axis=0), axis=1).max()
    assert len(points) <= 2 * area / spacing ** 2 + 2 * longest / spacing + 10  # area-weighted, not per edge²


def test_surface_distance_matches_brute_force():
    rng = np.random.default_rng(11)
    tris = rng.normal(size=(300, 3, 3)) * 5.0
    p = rng.normal(size=(2000, 3)) * 8.0
    brute = np.min(point_triangle_distance(np.repeat(p, len(tris), axis=0), np.tile(tris, (len(p), 1, 1)))
                   .reshape(len(p), len(tris)), axis=1)
    assert np.array_equal(Surface(tris, sample_surface(tris, 1.0)).distance(p), brute)


# --------------------------------------------------------------------- Hausdorff closed forms


def test_translated_face():
    """A cube with one face translated 0.5 mm: Hausdorff 0.5, volume change = area × 0.5."""
    a, b = cube(), cube(z1=10.5)
    report = diff_trees({"parts/top.stl": a}, {"parts/top.stl": b})
    (part,) = report.parts
    assert part.status == "changed" and report.exit_code == 1
    assert part.hausdorff.mm == pytest.approx(0.5, abs=1e-9)
    assert part.volume_change_mm3 == pytest.approx(100.0 * 0.5, abs=1e-9)
    assert part.bbox_change_mm == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.5))
    assert part.triangle_change == 0


def test_one_vertex_moved():
    """The corner moved 0.5 mm along the diagonal: its distance to the old cube is 0.5 (the corner)."""
    h = hausdorff(tris_of(cube()), tris_of(moved_corner(cube(), 0.5)))
    assert h.mm == pytest.approx(0.5, abs=1e-5)  # float32 coordinates
    assert h.bound_mm == pytest.approx(h.mm + COVER * 0.5)
    report = diff_trees({"parts/top.stl": cube()}, {"parts/top.stl": moved_corner(cube(), 0.5)})
    assert report.exit_code == 1 and report.parts[0].status == "changed"
    assert report.parts[0].bbox_change_mm[1] == pytest.approx((0.5 / math.sqrt(3),) * 3, abs=1e-6)


def test_hausdorff_is_symmetric():
    a, b = tris_of(cube()), tris_of(cube(z1=9.25))
    assert hausdorff(a, b).mm == hausdorff(b, a).mm == pytest.approx(0.75, abs=1e-9)


def test_retriangulated_surface_is_within_tolerance():
    """Same surface, three times the triangles: H ≈ 0, not the sample spacing; triangles reported, not judged."""
    report = diff_trees({"parts/top.stl": cube()}, {"parts/top.stl": split_at_centroids(cube())})
    (part,) = report.parts
    assert part.status == "within" and report.exit_code == 0
    assert part.hausdorff.mm < 1e-6 and part.triangle_change == 24
    assert "12 → 36" in format_report(report)


def test_tolerance_decides():
    a, b = cube(), cube(z1=10.0005)  # 0.5 µm, float32 has ~1 nm here
    assert diff_trees({"p.stl": a}, {"p.stl": b}).exit_code == 0
    assert diff_trees({"p.stl": a}, {"p.stl": b}, tol=1e-4).exit_code == 1


def test_volume_and_bbox_rules():
    a = PartStats(1000.0, ((0, 0, 0), (10, 10, 10)), 12, 600.0)
    near = PartStats(1000.0 + 0.59, ((0, 0, 0), (10, 10, 10)), 12, 600.0)  # just under tol × area
    far = PartStats(1000.0 + 0.61, ((0, 0, 0), (10, 10, 10)), 12, 600.0)
    wide = PartStats(1000.0, ((0, 0, 0), (10, 10, 10.002)), 12, 600.0)
    assert within_tolerance(a, near, 0.0, 1e-3) and not within_tolerance(a, far, 0.0, 1e-3)
    assert not within_tolerance(a, wide, 0.0, 1e-3) and not within_tolerance(a, a, 0.0011, 1e-3)


# --------------------------------------------------------------------- folders and exit codes


def test_identical_builds_say_no_change(tmp_path):
    a, b = folder(tmp_path / "a", build_like()), folder(tmp_path / "b", build_like())
    report = diff_paths(a, b)
    assert report.exit_code == 0 and report.identical
    assert all(p.status == "same" and p.hausdorff.mm == 0.0 for p in report.parts)
    assert "no change (exit 0)" in format_report(report)


def test_added_and_removed_parts(tmp_path):
    old = folder(tmp_path / "old", build_like())
    new = folder(tmp_path / "new", build_like(**{"parts/inlet.stl": cube(2.0, 2.0, 2.0), "parts/bottom.stl": None}))
    report = diff_paths(old, new)
    assert report.exit_code == 1
    assert {p.name: p.status for p in report.parts} == {"parts/bottom.stl": "removed", "parts/inlet.stl": "added",
                                                      "parts/top.stl": "same"}
    text = format_report(report)
    assert "ADDED" in text and "REMOVED" in text and "1 added, 1 removed, 1 byte-identical" in text


def test_changed_svg_is_listed_and_strict_fails(tmp_path):
    old = folder(tmp_path / "old", build_like())
    new = folder(tmp_path / "new", build_like(**{"previews/layout.svg": b"<svg>moved</svg>\n"}))
    report = diff_paths(old, new)
    assert report.exit_code == 0 and not report.identical
    assert [(f.path, f.status) for f in report.files if f.status != "same"] == [("previews/layout.svg", "changed")]
    assert "previews/layout.svg" in format_report(report)
    assert diff_paths(old, new, strict=True).exit_code == 1
    # a part whose bytes differ within tolerance also fails --strict
    retri = folder(tmp_path / "retri", build_like(**{"parts/top.stl": split_at_centroids(cube())}))
    assert diff_paths(old, retri).exit_code == 0 and diff_paths(old, retri, strict=True).exit_code == 1


def test_two_stl_files(tmp_path):
    (tmp_path / "a.stl").write_bytes(cube())
    (tmp_path / "b.stl").write_bytes(cube(z1=10.5))
    report = diff_paths(tmp_path / "a.stl", tmp_path / "b.stl")
    assert report.exit_code == 1 and report.parts[0].name == "a.stl → b.stl" and report.files == ()


def test_output_is_deterministic_json(tmp_path):
    old = folder(tmp_path / "old", build_like())
    new = folder(tmp_path / "new", build_like(**{"parts/top.stl": moved_corner(cube(), 0.5)}))
    first, second = report_json(diff_paths(old, new)), report_json(diff_paths(old, new))
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)
    top = next(p for p in first["parts"] if p["name"] == "parts/top.stl")
    assert top["status"] == "changed" and top["hausdorff_mm"] == pytest.approx(0.5, abs=1e-5)
    assert top["hausdorff_mm"] <= top["hausdorff_bound_mm"] and first["exit_code"] == 1


@pytest.mark.parametrize("make, message", [
    (lambda t: (t / "missing", t / "b"), "no such file or folder"),
    (lambda t: (t / "a.stl", t / "b"), "cannot compare a file with a folder"),
    (lambda t: (t / "b", t / "a.stl"), "cannot compare a folder with a file"),
    (lambda t: (t / "a.stl", t / "short.stl"), "truncated binary STL"),
    (lambda t: (t / "b", t / "c"), "truncated binary STL"),  # inside a folder: named by its path
    (lambda t: (t / "b", t / "empty"), "the folder holds no files"),
])
def test_bad_input(tmp_path, make, message):
    (tmp_path / "a.stl").write_bytes(cube())
    (tmp_path / "short.stl").write_bytes(cube()[:100])
    folder(tmp_path / "b", build_like())
    folder(tmp_path / "c", build_like(**{"parts/top.stl": cube()[:-1]}))
    (tmp_path / "empty").mkdir()
    a, b = make(tmp_path)
    with pytest.raises(KnotError, match=message) as exc:
        diff_paths(a, b)
    assert exc.value.fix and "error: " in exc.value.render()
    if message == "truncated binary STL" and b.name == "c":
        assert exc.value.file == f"{b}/parts/top.stl"


def test_cli_bad_input_exits_2_without_traceback(tmp_path):
    (tmp_path / "a.stl").write_bytes(cube())
    (tmp_path / "b.stl").write_bytes(cube()[:-10])
    done = run_cli("diff", tmp_path / "a.stl", tmp_path / "b.stl")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"error: {tmp_path / 'b.stl'}: truncated binary STL" in done.stderr and "fix:" in done.stderr
    done = run_cli("diff", tmp_path / "a.stl", tmp_path / "nothing-here")
    assert done.returncode == 2 and "no such file or folder" in done.stderr and "Traceback" not in done.stderr


def test_cli_exit_codes_and_json(tmp_path):
    old = folder(tmp_path / "old", build_like())
    same = folder(tmp_path / "same", build_like())
    new = folder(tmp_path / "new", build_like(**{"parts/top.stl": cube(z1=10.5)}))
    done = run_cli("diff", old, same)
    assert done.returncode == 0 and "no change" in done.stdout, done.stderr
    done = run_cli("diff", old, new, "--json")
    assert done.returncode == 1, done.stderr
    data = json.loads(done.stdout)
    top = next(p for p in data["parts"] if p["name"] == "parts/top.stl")
    assert top["hausdorff_mm"] == pytest.approx(0.5) and top["volume_change_mm3"] == pytest.approx(50.0)
    assert data["exit_code"] == 1


def test_stats_changes_name_what_moved():
    old = {"top": PartStats(1000.0, ((0, 0, 0), (10, 10, 10)), 12, math.nan).record(),
           "gone": PartStats(1.0, ((0, 0, 0), (1, 1, 1)), 12, math.nan).record()}
    new = {"top": PartStats(1050.0, ((0, 0, 0), (10, 10, 10.5)), 14, math.nan).record(),
           "new": PartStats(8.0, ((0, 0, 0), (2, 2, 2)), 12, math.nan).record()}
    lines = stats_changes(old, new)
    assert lines[0] == "gone: removed" and lines[1].startswith("new: added")
    assert "volume 1000.000 → 1050.000 mm³ (+50.000)" in lines[2] and "+0.5000" in lines[2]
    assert "triangles 12 → 14 (+2)" in lines[2]
    assert stats_changes(old, old) == []


def test_cli_help_states_the_estimate_and_the_exit_codes():
    done = run_cli("diff", "--help")
    assert done.returncode == 0 and "usage: knotfix diff" in done.stdout
    assert "H + 1.12 x spacing" in done.stdout and "exit status: 0" in done.stdout and "--strict" in done.stdout


# --------------------------------------------------------------------- one real build


def test_real_channel_change(tmp_path):
    """The overhand against itself with a 7.0 mm channel: the four pieces and the fit coupon's channel
    piece move; the inlet fitting and the coupon's slider and dovetail do not."""
    import shutil

    from pipeline.runner import build_knot

    ws = shared_workspace(tmp_path, ["overhand"])  # the overhand's stages come from the session's other builds
    (ws.knots_dir / "overhand-channel-7.yaml").write_text(
        "name: overhand-channel-7\nextends: overhand\ntitle: Overhand knot, 7.0 mm channel\n"
        "derivation: |\n  The overhand of overhand.yaml with a narrower channel.\nfixture: {channel_mm: 7.0}\n")
    for name in ("overhand", "overhand-channel-7"):
        build_knot(name, ws, progress=None)
    old, new = ws.out_dir("overhand"), ws.out_dir("overhand-channel-7")
    report = diff_paths(old, new)
    print(format_report(report))  # pytest -s shows what a user sees
    assert report.exit_code == 1
    status = {p.name: p.status for p in report.parts}
    for same in ("inlet-fitting-1", "fit-coupon-slider", "fit-coupon-dovetail"):
        assert status.pop(f"parts/{same}.stl") == "same", same
    assert set(status.values()) == {"changed"} and len(status) == 5
    for part in report.parts:
        if part.status == "changed":  # the channel's walls move by at least half the 0.5 mm change
            assert 0.25 - 1e-4 <= part.hausdorff.mm <= part.hausdorff.bound_mm
            assert part.volume_change_mm3 != 0.0
    assert {f.path for f in report.files if f.status == "changed"} >= {"manifest.json", "string-path.json"}
    # a committed copy of a build is no change
    shutil.copytree(old, tmp_path / "committed" / "overhand")
    copy = diff_paths(tmp_path / "committed" / "overhand", old)
    assert copy.exit_code == 0 and copy.identical

