"""The arrangement fixture and its verify stage: certificates on real fixtures (the
overhand's four pieces, the shoelace's six tiled pieces), closed forms for the channel
geometry, and negative cases that verify must catch (DESIGN §5)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from conftest import stage_values
from pipeline.arrangement.stage import arrangement
from pipeline.artifacts import Rejected
from pipeline.geom import channel as ch
from pipeline.geom import meshcheck as mc
from pipeline.geom import solid as so
from pipeline.geom.topology import check_signed_code
from pipeline.loader import load_knot
from pipeline.export import encoded_parts
from pipeline.verify.stage import verify


def _stages(root, name):
    spec, v = stage_values(root, name, "arrangement", ("diagram", "layout"))
    return spec, v["diagram"], v["layout"], v["arrangement"]


@pytest.fixture(scope="module")
def overhand(tmp_path_factory):
    return _stages(tmp_path_factory.mktemp("overhand"), "overhand")


@pytest.fixture(scope="module")
def shoelace(tmp_path_factory):
    return _stages(tmp_path_factory.mktemp("shoelace"), "shoelace")


@pytest.fixture(scope="module", params=["overhand", "shoelace"])
def fixture_of(request, overhand, shoelace):
    return {"overhand": overhand, "shoelace": shoelace}[request.param]


def _assembled(part):
    return so.apply(so.from_arrays(part.vertices, part.triangles), np.asarray(part.assembly_transform))


def _pieces(arr):
    out = {}
    for part in arr.parts:
        out.setdefault(part.piece, []).append(_assembled(part))
    return {k: so.union(v) for k, v in out.items()}


def _verify(spec, d, arr):
    # the arrangement's own checks: encoded_parts holds its STLs, not the build's plates
    return verify(arr, encoded_parts(arr), d, spec.material, spec.tolerance, spec.printer, plates=False)


def _turned_down(result, match=""):
    """``result`` is verify's Rejected for this arrangement, its reason matching ``match``."""
    import re

    assert isinstance(result, Rejected), f"verify passed: {result}"
    assert result.stage == "verify" and result.variant in ("four-piece", "six-piece")
    assert re.search(match, result.what), result.what


# ------------------------------------------------------------------ closed forms


@pytest.mark.parametrize("c,d,l", [(7.5, 5.5, 5.5), (7.5, 6.5, 8.0), (4.5, 4.0, 6.0), (4.5, 4.0, 4.0)])
def test_slider_radius_is_the_fitting_threshold(c, d, l):
    r = ch.slider_min_radius(c, d, l)
    assert ch.slider_fits(c, d, l, r + 1e-6)
    if r > 0:
        assert not ch.slider_fits(c, d, l, r - 1e-3)
    assert ch.slider_min_radius(c, c, l) == math.inf  # a slider as wide as the channel never passes


def test_straight_strand_path_length_in_closed_form():
    """One straight strand over a vertical section: two quarter circles of radius R
    replace 2R of the plan run, and the vertical run joins the layers."""
    R, c, zb, zt = 6.0, 7.5, 6.0, 24.0
    strand = [np.column_stack([np.linspace(0, 100, 201), np.zeros(201)])]
    route = ch.build_route(strand, [["1+", "2-"]], [[20.0, 80.0]], [(0, "section 1+/2-", (50.0, 0.0), "1+", "2-")],
                           channel_mm=c, bend_radius_mm=R, z_bottom=zb, z_top=zt)
    path = np.asarray(route.path3d[0])
    want = 100 - 2 * R + 2 * (math.pi * R / 2) + (zt - zb - 2 * R)
    # the bends are sampled as 9 chords of 10°: each quarter circle is short by R·(π/2 − 18 sin 5°)
    chord = 2 * R * (math.pi / 2 - 18 * math.sin(math.radians(5.0)))
    assert ch.path_length(path) == pytest.approx(want - chord, abs=1e-6)
    assert [r.layer for r in route.runs] == ["top", "bottom"]
    assert np.allclose(path[:, 1], 0.0)
    q = route.sections[0].q
    vertical = path[np.isclose(path[:, 0], q[0])]
    assert vertical[:, 2].min() == pytest.approx(zb + R) and vertical[:, 2].max() == pytest.approx(zt - R)


def test_bend_slabs_follow_the_outer_wall():
    """A bend's groove floor is the outer wall of radius R + c/2 about the bend's centre."""
    R, c, zb = 6.0, 7.5, 6.15
    plan = np.column_stack([np.linspace(0, 60, 121), np.zeros(121)])
    slabs = ch.bend_slices(plan, 30.0, -1, "bottom", R=R, c=c, floor_z=zb - c / 2, face_z=zb + R, layer_z=zb)
    floor = np.vstack([s[::2] for s in slabs])  # even rows: the floor points
    centre_s, centre_z = 30.0 - R, zb + R
    r = np.hypot(floor[:, 0] - centre_s, floor[:, 2] - centre_z)
    on_arc = floor[:, 0] >= centre_s - 1e-9
    assert np.allclose(r[on_arc], R + c / 2, atol=1e-9)


# --------------------------------------------------------------- the certificates


def test_verify_passes_and_counts_its_checks(fixture_of):
    spec, d, _, arr = fixture_of
    report = _verify(spec, d, arr)
    assert len(report.checks) > 30
    assert report.min_wall_mm >= 0.98 * spec.tolerance.min_wall_mm


def test_string_path_top_view_keeps_the_signed_code(fixture_of):
    _, d, _, arr = fixture_of
    plans = []
    for _, path in arr.string_path:
        p = np.asarray(path)[:, :2]
        keep = np.ones(len(p), dtype=bool)
        keep[1:] = np.hypot(*np.diff(p, axis=0).T) > 1e-9
        plans.append(p[keep])
    assert check_signed_code(plans, d.signed_code()).ok


def test_the_middle_slab_holds_only_straight_vertical_runs(fixture_of):
    from pipeline.verify.string_in_place import _bends_off_the_middle

    _, _, _, arr = fixture_of
    assert _bends_off_the_middle(arr) == 0.0
    h1, h2 = arr.heights.h1, arr.heights.h2
    crossing = sum(1 for _, p in arr.string_path for a, b in zip(p[:-1], p[1:])
                   if min(a[2], b[2]) <= h1 + 1e-9 and max(a[2], b[2]) >= h2 - 1e-9)
    assert crossing == len(arr.sections)  # one straight run per vertical section
    # a bend pushed up into the slab is caught
    sid, path = arr.string_path[0]
    bent = np.array(path)
    k = int(np.argmax(bent[:, 2] >= h1 - 1e-9))  # the first point at the top of a bottom bend
    bent[k - 1, 2] = (h1 + h2) / 2
    moved = dataclasses.replace(arr, string_path=((sid, bent),) + tuple(arr.string_path[1:]))
    assert _bends_off_the_middle(moved) > 0.1


def test_string_path_runs_from_face_to_face(fixture_of):
    _, _, _, arr = fixture_of
    X, Y, _ = arr.block_mm
    for _, path in arr.string_path:
        for p in (path[0], path[-1]):
            assert min(abs(p[0]), abs(p[0] - X), abs(p[1]), abs(p[1] - Y)) < 1e-6


def _inside(solid, point) -> bool:
    """Ray parity: a point is inside a closed solid when a ray from it crosses an odd
    number of faces (ray along a slightly irrational direction, away from edges)."""
    direction = np.array([0.5773, 0.5774, 0.5773]) * 1000.0
    hits = solid.ray_cast(tuple(point), tuple(np.asarray(point) + direction))
    return len(hits) % 2 == 1


def test_every_string_point_lies_in_the_channel_void(fixture_of):
    _, _, _, arr = fixture_of
    pieces = _pieces(arr)
    samples = np.vstack([np.asarray(p)[::7] for _, p in arr.string_path])
    X, Y, _ = arr.block_mm
    samples = samples[(samples[:, 0] > 0.5) & (samples[:, 0] < X - 0.5) & (samples[:, 1] > 0.5) & (samples[:, 1] < Y - 0.5)]
    assert len(samples) > 20
    for name, piece in pieces.items():
        assert not any(_inside(piece, p) for p in samples), name


def test_parts_are_closed_single_volumes_on_the_bed(fixture_of):
    spec, _, _, arr = fixture_of
    bed = sorted(spec.printer["bed_mm"][:2])
    for part in arr.parts:
        report = mc.mesh_report(part.vertices, part.triangles)
        assert report.open_edges == report.nonmanifold_edges == report.misoriented_edges == 0
        solid = so.from_arrays(part.vertices, part.triangles)
        assert len(solid.decompose()) == 1 and solid.volume() > 0
        v = np.asarray(part.vertices)
        assert v[:, 2].min() == pytest.approx(0.0, abs=1e-5)
        size = sorted((v.max(axis=0) - v.min(axis=0))[:2])
        assert size[0] <= bed[0] + 1e-6 and size[1] <= bed[1] + 1e-6


def test_pieces_and_voids_add_up_to_the_block(fixture_of):
    """Volume accounting: Σ pieces + Σ declared voids = block (pieces are disjoint, the
    voids disjoint from them and from each other up to float32 residue)."""
    _, _, _, arr = fixture_of
    X, Y, H = arr.block_mm
    pieces = sum(so.from_arrays(p.vertices, p.triangles).volume() for p in arr.parts if p.role.startswith("arrangement-"))
    voids = so.union([so.from_arrays(v, t) for _, v, t in arr.voids]).volume()
    assert pieces + voids == pytest.approx(X * Y * H, rel=1e-5)


def test_removal_moves_match_the_separation_scheme(fixture_of):
    _, _, _, arr = fixture_of
    moves = {p.piece: p.moves for p in arr.parts if p.role.startswith("arrangement-")}
    for name, mv in moves.items():
        first = mv[0]
        if name.startswith("top"):
            assert first[2] > 0 and first[0] == first[1] == 0
        elif name.startswith("bottom"):
            assert first[2] < 0 and first[0] == first[1] == 0
        else:
            assert first[2] == 0 and first[1] != 0 and (first[1] < 0) == name.endswith("front")
        if arr.variant == "six-piece" and not name.startswith("middle"):
            assert len(mv) == 2 and mv[1][2] == 0 and (mv[1][1] < 0) == name.endswith("front")
    orders = sorted({p.piece: p.removal_order for p in arr.parts}.values())
    assert orders == list(range(1, len(orders) + 1))


def test_six_piece_tiles_and_drive_interface(shoelace):
    spec, _, _, arr = shoelace
    fixture_parts = [p for p in arr.parts if p.role.startswith("arrangement-")]
    assert arr.variant == "six-piece" and len({p.piece for p in fixture_parts}) == 6
    assert len(fixture_parts) > 6  # the shoelace block is longer than the bed: tiles
    assert arr.free_below_mm > arr.heights.h1 - arr.heights.f
    assert arr.rods_straight_above_mm > 0
    assert arr.rod_z_mm[0] == pytest.approx(-arr.free_below_mm)
    rod_xs = sorted(p[0] for _, p in arr.rods)
    # the outer cut passes through every rod centre
    for _, (x, y) in arr.rods:
        assert any(x0 <= x <= x1 and abs(y - f) < 1e-9 for x0, x1, f in arr.cut_outer)
    assert len(rod_xs) == len(arr.rods)


def test_air_accessories(fixture_of):
    """An inlet fitting per strand and, where the channel has extra air inlets, a
    manifold plate whose grooves join every inlet hole to its tube socket; they come off
    first, and the holes are narrower than the string and the slider."""
    from functools import reduce

    from shapely.geometry import Point, Polygon, box

    spec, _, _, arr = fixture_of
    parts = {p.name: p for p in arr.parts}
    fittings = [p for p in arr.parts if p.role == "inlet-fitting"]
    assert len(fittings) == len(arr.string_path)
    holes = [i for i in arr.inlets if i["kind"] == "air"]
    s = spec.material["string_diameter_mm"]
    assert all(i["diameter_mm"] < min(s, arr.slider.diameter_mm) for i in holes)
    assert len({(round(i["point"][0], 3), round(i["point"][1], 3)) for i in holes}) == len(holes)  # no two share a hole
    accessories = [p for p in arr.parts if not p.role.startswith("arrangement-")]
    first = max(p.removal_order for p in accessories)
    assert all(p.removal_order > first for p in arr.parts if p.role.startswith("arrangement-"))
    X, Y, H = arr.block_mm
    for layer in ("top", "bottom"):
        mine = [i for i in holes if i["layer"] == layer]
        plate_parts = [p for p in arr.parts if p.piece == f"air-manifold-{layer}"]
        assert bool(mine) == bool(plate_parts)
        if not mine:
            continue
        plate = so.union([_assembled(p) for p in plate_parts])
        z = H + 1.0 if layer == "top" else -1.0  # mid-groove
        polys = [Polygon(q).buffer(0) for q in plate.slice(z).to_polygons() if len(q) > 2]
        material = reduce(lambda a, b: a.symmetric_difference(b), polys)
        free = box(-5.0, 0.0, X, Y).difference(material)
        outside = [g for g in getattr(free, "geoms", [free]) if g.intersects(Point(-1.0, g.centroid.y))
                   or g.bounds[0] < 0.0]
        network = [g for g in outside if any(g.distance(Point(i["point"][:2])) < 1e-6 for i in mine)]
        assert network and all(any(g.distance(Point(i["point"][:2])) < 1e-6 for g in network) for i in mine)
    assert parts  # every accessory is a printed part checked by verify like the pieces


def test_arrangement_is_deterministic(overhand):
    spec, d, lay, arr = overhand
    again = arrangement(d, lay, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
    for a, b in zip(arr.parts, again.parts):
        assert so.binary_stl(a.vertices, a.triangles) == so.binary_stl(b.vertices, b.triangles)


def test_binary_stl_layout(overhand):
    part = overhand[3].parts[0]
    data = so.binary_stl(part.vertices, part.triangles)
    assert data[:80] == bytes(80)
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    assert n == len(part.triangles) and len(data) == 84 + 50 * n


# ------------------------------------------------------------- negative cases


def _with_moves(arr, piece, moves=None, order=None):
    parts = []
    for p in arr.parts:
        if p.piece == piece:
            p = dataclasses.replace(p, moves=moves if moves is not None else p.moves,
                                    removal_order=order if order is not None else p.removal_order)
        parts.append(p)
    return dataclasses.replace(arr, parts=tuple(parts))


def test_wrong_direction_is_caught(overhand):
    spec, d, _, arr = overhand
    (dx, dy, dz), = next(p.moves for p in arr.parts if p.piece == "middle-front")
    bad = _with_moves(arr, "middle-front", moves=((dx, -dy, dz),))
    _turned_down(_verify(spec, d, bad), "middle-front")


def test_wrong_order_is_caught(overhand):
    """A middle half cannot leave while the top piece is on: its key sits in the top's
    blind slot."""
    spec, d, _, arr = overhand
    order = {p.piece: p.removal_order for p in arr.parts}
    bad = _with_moves(_with_moves(arr, "top", order=order["middle-front"]), "middle-front", order=order["top"])
    _turned_down(_verify(spec, d, bad), "meets top")


def test_sideways_move_before_clearing_the_string_is_caught(shoelace):
    spec, d, _, arr = shoelace
    lift, slide = next(p.moves for p in arr.parts if p.piece == "top-front")
    bad = _with_moves(arr, "top-front", moves=(slide, lift))
    _turned_down(_verify(spec, d, bad), r"top-front\): sweeps (the string|a rod)")


def test_a_cut_that_misses_a_vertical_hole_is_caught(overhand, monkeypatch):
    """Shift the middle cut off the first vertical hole: that half then holds the whole
    hole round the string, and sliding it away drags the string."""
    import pipeline.arrangement.stage as A

    spec, d, lay, _ = overhand
    real = A.staircase

    def shifted(elems, X):
        cut = real(elems, X)
        x0, x1, y = cut[1]
        return [cut[0], (x0, x1, y + lay.channel_mm)] + list(cut[2:])

    monkeypatch.setattr(A, "staircase", shifted)
    bad = arrangement(d, lay, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
    _turned_down(_verify(spec, d, bad), "sweeps the string|thin|volumes")


def test_a_piece_in_the_channel_is_caught(overhand):
    """Move the top piece down by half a channel: it fills part of the bottom layer's
    space and meets the string."""
    spec, d, _, arr = overhand
    parts = []
    for p in arr.parts:
        if p.piece == "top":
            t = np.asarray(p.assembly_transform, dtype=np.float64).copy()
            t[2, 3] -= arr.channel_mm / 2
            p = dataclasses.replace(p, assembly_transform=tuple(tuple(r) for r in t))
        parts.append(p)
    _turned_down(_verify(spec, d, dataclasses.replace(arr, parts=tuple(parts))))


# ------------------------------------------------------------------- auto


def test_auto_moves_on_when_a_candidate_is_turned_down_and_the_rejection_is_cached(workspace, monkeypatch):
    """An arrangement the later stages reject sends auto to its next candidate, each
    under its own cache keys, and the layout records why. The Rejected is a stage result
    like any other: cached, its record saying so, so the next build goes straight to the
    next candidate and designs nothing again; and the table run in memory
    (``dag.compute``) takes the same path to the same layout."""
    import pipeline.arrangement.stage as A
    from pipeline import dag
    from pipeline.runner import run_stages

    real, calls = A._fixture, []

    def first_fails(diagram, layout, *args):
        calls.append((layout.variant, layout.channel_mm))
        if layout.channel_mm == 7.5:
            raise ValueError("rejected for the test")
        return real(diagram, layout, *args)

    monkeypatch.setattr(A, "_fixture", first_fails)
    spec = load_knot("overhand", workspace.knots_dir)
    result = run_stages(spec, workspace, "arrangement", keep=("arrangement", "layout"))
    assert calls == [("four-piece", 7.5), ("four-piece", 4.5)]
    assert result.values["arrangement"].channel_mm == 4.5
    notes = {(v, c): n for v, c, _, _, n in result.values["layout"].candidates}
    assert "rejected for the test" in notes[("four-piece", 7.5)]
    again = run_stages(spec, workspace, "arrangement", keep=("layout",))
    assert len(calls) == 2, "the rejection and the second candidate come from the cache"
    assert all(run.cached for run in again.runs)
    assert dag.canonical_json(again.values["layout"]) == dag.canonical_json(result.values["layout"])
    rejected = [p for p in (workspace.cache.root / "arrangement").rglob("*.meta") if '"rejected": true' in p.read_text()]
    assert len(rejected) == 1
    memory = dag.compute(spec, "arrangement", keep=("layout",))
    assert calls[2:] == calls[:2]
    assert dag.canonical_json(memory["layout"]) == dag.canonical_json(result.values["layout"])
    assert memory["arrangement"].channel_mm == 4.5

def test_air_manifold_spurs_keep_a_wall_between_them():
    """Two air inlets 3.47 mm apart in x, both straight to the header, gave 3 mm grooves a
    0.47 mm wall apart (the shoelace traced 1.8x larger). A spur beside an earlier one
    joins it along x; one that would run beside it jogs a groove and a wall away."""
    from shapely.geometry import LineString

    from pipeline.arrangement.air import _spur

    apart, y_h = 3.0 + 1.2, 127.87
    first = (343.0, y_h, 195.9)  # an earlier spur from (343.0, 195.9) down to the header
    stub = _spur(np.array([346.47, 139.25]), y_h, [], keep=2.7, runs=[first], apart=apart)
    assert list(stub.coords) == [(346.47, 139.25), (343.0, 139.25)]
    later = _spur(np.array([343.0, 195.9]), y_h, [], keep=2.7, runs=[(346.47, y_h, 139.25)], apart=apart)
    run_x = later.coords[-1][0]
    assert abs(run_x - 346.47) >= apart and later.coords[-1][1] == y_h
    assert LineString(later.coords[1:]).distance(LineString([(346.47, y_h), (346.47, 139.25)])) >= apart
    alone = _spur(np.array([343.0, 195.9]), y_h, [], keep=2.7)
    assert list(alone.coords) == [(343.0, 195.9), (343.0, y_h)]  # nothing beside it: straight
