"""The drive stage: closed-form kinematics, synthesis on synthetic tracks, and the
cloverleaf's built drive checked on its written STLs and manifest (DESIGN §5 "The
drive works")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import assert_drive_motion, built_manifest
from pipeline.geom.mechanism import cam_plate, check as ck
from pipeline.geom.mechanism import kinematics as kin
from pipeline.geom.mechanism import synthesis as sy
from pipeline.params import Fixture, Material, Tolerance

FIXTURE = Fixture(rod_diameter_mm=6.0, slider_carriage_mm=9.0, slider_height_mm=8.0, base_thickness_mm=6.0,
                  crank_pin_diameter_mm=4.0)
STACK = ck.stack_of(FIXTURE, Tolerance())


def _slider(index, tight, u, stroke, finish_t=1.0, group=0):
    u = np.asarray(u, dtype=float) / np.hypot(*u)
    return sy.Slider(index=index, rods=(index,), tight=tuple(map(float, tight)), u=tuple(map(float, u)),
                     stroke_mm=float(stroke), group=group, finish_t=finish_t, offsets=())


def _star(n, d_tight=40.0, stroke=60.0, start_deg=90.0, finish=None):
    """``n`` radial tracks around the origin, tight ``d_tight`` from it."""
    out = []
    for k in range(n):
        a = math.radians(start_deg + 360.0 * k / n)
        u = (math.cos(a), math.sin(a))
        out.append(_slider(k + 1, (d_tight * u[0], d_tight * u[1]), u, stroke,
                           finish_t=(finish[k] if finish else 1.0)))
    return tuple(out)


# ------------------------------------------------------------------ closed form


def test_in_line_crank_slider_stroke_is_twice_the_crank_and_ends_at_its_dead_centre():
    r, length = 30.0, 75.0
    tight, u = np.array([length - r, 0.0]), np.array([1.0, 0.0])  # folded dead centre at l − r
    psi = np.radians(np.arange(180.0, -1.0, -1.0))  # from the dead centre (crank at 180°) back to 0°
    s = kin.slider_s(tight, u, kin.crank_pin((0.0, 0.0), r, psi), length)
    assert s[0] == pytest.approx(0.0, abs=1e-12)
    assert s[-1] == pytest.approx(2 * r, abs=1e-9)  # the extended dead centre, l + r from the shaft
    # the closed form x = r cos ψ + √(l² − r² sin² ψ), measured from l − r
    expect = r * np.cos(psi) + np.sqrt(length ** 2 - (r * np.sin(psi)) ** 2) - (length - r)
    assert np.max(np.abs(s - expect)) < 1e-9


def test_overrun_past_the_dead_centre_is_second_order():
    r, length = 40.0, 52.0
    tight, u = np.array([length - r, 0.0]), np.array([1.0, 0.0])
    for deg in (1.0, 2.0, 5.0):
        psi = math.pi + math.radians(deg)  # past the folded dead centre: back out by r δ² (1 − r/l) / 2
        s = float(kin.slider_s(tight, u, kin.crank_pin((0.0, 0.0), r, np.array([psi])), length)[0])
        assert s == pytest.approx(kin.overrun_mm(r, length, deg), rel=0.02)
        psi = math.radians(deg)  # past the extended dead centre (2r out): back in by r δ² (1 + r/l) / 2
        s = float(kin.slider_s(tight, u, kin.crank_pin((0.0, 0.0), r, np.array([psi])), length)[0])
        assert 2 * r - s == pytest.approx(kin.overrun_mm(r, length, deg, folded=False), rel=0.02)
    assert kin.overrun_mm(40.0, 52.0, 5.0, folded=False) > 0.2  # the figure: 5° is more than 0.2 mm


def test_cycloidal_profile_starts_and_ends_at_rest():
    x = np.linspace(0.0, 1.0, 2001)
    f = kin.cycloidal(x)
    v = np.gradient(f, x)
    assert f[0] == 0.0 and f[-1] == pytest.approx(1.0) and abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3
    assert np.all(np.diff(f) >= 0)


def test_pressure_angle_of_a_coupler_along_the_track_is_zero():
    assert kin.pressure_angle_deg(np.array([[2.0, 0.0]]), (1.0, 0.0))[0] == pytest.approx(0.0)
    assert kin.pressure_angle_deg(np.array([[1.0, 1.0]]), (1.0, 0.0))[0] == pytest.approx(45.0)


# -------------------------------------------------------------------- synthesis


def test_opposite_tracks_rule_out_one_shaft_and_the_stacked_linkage_reaches_every_target():
    from pipeline.drive.stacking import stacked_linkage

    sliders = _star(4, d_tight=40.0, stroke=80.0)
    assert sy.opposite_pairs(sliders) == [(1, 3), (2, 4)]
    assert sy.linkage_candidates(sliders, STACK.arm_mm) == []
    mech, why = stacked_linkage(sliders, STACK)
    assert mech is not None, why
    assert sorted(s.layer for s in mech.sliders) == [0, 1, 2, 3] and len(mech.shafts) == 4
    rep = ck.kinematic_report(mech, STACK, {})
    assert not rep["failures"], rep["failures"]
    assert rep["end_error_mm"] <= ck.END_MM and rep["monotone"] <= ck.HOLD_MM
    assert rep["pressure_deg"] == pytest.approx(30.0, abs=0.01)  # asin(r / l) with l = 2r
    for s in mech.sliders:  # in-line: each shaft on its track's line
        rel = np.asarray(mech.shafts[s.shaft]) - np.asarray(s.tight)
        assert abs(rel[0] * s.u[1] - rel[1] * s.u[0]) < 1e-9
    th = ck.thetas(mech)
    table = ck.motion_table(mech, th)
    for s in mech.sliders:
        sv, _ = table[s.index]
        assert sv[0] == pytest.approx(s.stroke_mm, abs=1e-6) and abs(sv[-1]) < 1e-9


def test_one_shaft_linkage_for_three_tracks_at_120_degrees_reaches_its_targets():
    """Three tracks at 120° share one shaft: every candidate ends at its dead centres, moves
    monotonically and keeps the pressure angle within the limit (its parts' clearances
    are the report's other half, tested on the belted case)."""
    sliders = _star(3, d_tight=45.0, stroke=50.0)
    found = sy.linkage_candidates(sliders, STACK.arm_mm)
    assert found and all(len(m.shafts) == 1 for m in found)
    best = found[0]
    assert best.input_deg == 180.0 and np.hypot(*best.shafts[0]) < 1e-6  # the tracks' common point
    th = ck.thetas(best)
    for s in best.sliders:
        sv, _ = ck.motion_table(best, th)[s.index]
        assert sv[0] == pytest.approx(s.stroke_mm, abs=1e-6) and abs(sv[-1]) < 1e-9 and np.all(np.diff(sv) <= 1e-9)
        assert s.crank_mm == pytest.approx(s.stroke_mm / 2, rel=1e-6)  # in-line, a half turn: stroke = 2r


def test_a_crank_slider_cannot_keep_two_groups_but_a_cam_can():
    from pipeline.drive.stacking import stacked_linkage

    sliders = _star(3, d_tight=30.0, stroke=25.0, finish=[0.5, 1.0, 1.0])
    assert sy.linkage_candidates(sliders, STACK.arm_mm) == [] and stacked_linkage(sliders, STACK)[0] is None
    passed = None
    for mech in sy.cam_candidates(sliders, ()):
        rep = ck.kinematic_report(mech, STACK, {}, bed=(210.0, 250.0))
        if not rep["failures"]:
            passed = (mech, rep)
            break
    assert passed is not None
    mech, rep = passed
    assert rep["order_ok"] and rep["hold_mm"] <= ck.HOLD_MM and rep["pressure_deg"] <= sy.PRESSURE_LIMIT_DEG
    first = next(s for s in mech.sliders if s.finish_t == 0.5)
    assert first.finish_deg == pytest.approx(mech.input_deg / 2)
    th = ck.thetas(mech)
    sv, _ = ck.motion_table(mech, th)[first.index]
    assert np.all(np.abs(sv[th >= first.finish_deg]) < 1e-9)  # it dwells while the rest finish


def test_the_report_catches_a_collision_and_a_short_stroke():
    from dataclasses import replace

    from pipeline.drive.stacking import stacked_linkage

    sliders = _star(4, d_tight=40.0, stroke=80.0)
    crowded, _ = stacked_linkage(sliders, STACK)
    column = [("a column on a shaft", crowded.shafts[0], 5.0)]
    rep = ck.kinematic_report(crowded, STACK, {}, fixed=column)
    assert any("column" in f for f in rep["failures"])
    short = replace(crowded, sliders=tuple(replace(s, crank_mm=s.crank_mm * 0.9) if k == 0 else s
                                           for k, s in enumerate(crowded.sliders)))
    rep = ck.kinematic_report(short, STACK, {})
    assert rep["failures"]


def test_the_recorded_certificate_is_typed_and_declares_every_measure():
    """Drive.report is a DriveCheck: a report's keys are its fields (a new measure must be
    declared), floats are rounded to 1e-6, and the manifest's entry (to_dict) leaves out
    what this mechanism does not measure but keeps the always-present ones, None too."""
    from pipeline.artifacts import DriveCheck
    from pipeline.drive.stacking import stacked_linkage

    mech, _ = stacked_linkage(_star(3, d_tight=30.0, stroke=40.0), STACK)
    report = ck.kinematic_report(mech, STACK, {})
    check = DriveCheck.of(dict(report, seat_mm=12.3456789))
    assert check.seat_mm == 12.345679 and check.failures == tuple(report["failures"])
    assert check.clearance_mm == round(report["clearance_mm"], 6)
    out = check.to_dict()
    assert set(out) == set(report) | {"seat_mm"}
    assert "cam_radius_mm" in out and out["cam_radius_mm"] is None and "slot_offset_mm" not in out
    with pytest.raises(TypeError):
        DriveCheck.of(dict(report, an_undeclared_measure_mm=1.0))


# ---------------------------------------------------------- the cloverleaf built


@pytest.fixture(scope="module")
def cloverleaf(tmp_path_factory):
    return built_manifest(tmp_path_factory.mktemp("drive"), "cloverleaf")


@pytest.mark.slow
def test_cloverleaf_builds_a_linkage_after_passive_sliders_fail(cloverleaf):
    _, manifest = cloverleaf
    drive = manifest["drive"]
    assert drive["mechanism"] == "linkage"
    first, chosen = drive["candidates"][0], drive["candidates"][-1]
    assert first["kind"] == "passive" and not first["passed"] and "friction" in first["note"]
    assert chosen["kind"] == "linkage" and chosen["passed"]
    assert len(drive["sliders"]) == 4 and len(drive["shafts_mm"]) == 4  # stacked: opposite tracks
    assert sorted(s["layer"] for s in drive["sliders"]) == [0, 1, 2, 3]
    assert_drive_motion(drive)
    items = {h["item"] for h in drive["hardware"]}
    assert {"motor", "steel rod", "GT2 timing belt, closed loop"} <= items


@pytest.mark.slow
def test_cloverleaf_drive_parts_read_back_closed_flat_and_on_the_bed(cloverleaf):
    from pipeline.geom import meshcheck as mc

    out, manifest = cloverleaf
    roles = {p["name"]: p["role"] for p in manifest["parts"]}
    assert sum(r == "base-plate" for r in roles.values()) >= 2  # 483 × 422 mm: tiled
    for role in ("slider", "collar", "coupler", "crank", "motor-mount", "leg"):
        assert role in roles.values()
    bed = sorted([250.0, 210.0])
    for name, role in roles.items():
        v, t = mc.read_binary_stl((out / "parts" / f"{name}.stl").read_bytes())
        r = mc.mesh_report(v, t)
        assert r.open_edges == r.nonmanifold_edges == r.misoriented_edges == 0 and r.components == 1, name
        lo, hi = np.asarray(v).min(axis=0), np.asarray(v).max(axis=0)
        assert abs(lo[2]) < 1e-4, name
        assert sorted((hi - lo)[:2].tolist()) <= [bed[0] + 1e-6, bed[1] + 1e-6] or \
            all(a <= b + 1e-6 for a, b in zip(sorted((hi - lo)[:2].tolist()), bed)), name
    svg = (out / "previews" / "drive.svg").read_text()
    assert svg.count("<animate ") == 8  # x and y of four rods


def test_stacked_search_names_a_pair_too_close_to_stack():
    from pipeline.drive.stacking import stacked_linkage

    close = (_slider(1, (0.0, 0.0), (1.0, 0.0), 40.0), _slider(2, (0.0, 9.5), (1.0, 0.0), 40.0))
    mech, why = stacked_linkage(close, STACK)
    assert mech is None and "sliders 1 and 2 are too close" in why
    apart = (_slider(1, (0.0, 0.0), (1.0, 0.0), 40.0), _slider(2, (0.0, 120.0), (1.0, 0.0), 40.0))
    mech, why = stacked_linkage(apart, STACK)
    assert mech is not None and not ck.kinematic_report(mech, STACK, {})["failures"]


# ------------------------------------------------------------------ tilted rods


def test_segment_distance_closed_forms():
    from pipeline.geom.mechanism.tilted import segment_distance

    assert segment_distance((0, 0, 0), (10, 0, 0), (0, 3, 0), (10, 3, 0)) == pytest.approx(3.0)  # parallel
    assert segment_distance((0, 0, 0), (10, 0, 0), (5, -5, 4), (5, 5, 4)) == pytest.approx(4.0)  # skew, crossing
    assert segment_distance((0, 0, 0), (1, 0, 0), (4, 0, 0), (9, 0, 0)) == pytest.approx(3.0)  # collinear, apart
    assert segment_distance((0, 0, 0), (0, 0, 0), (3, 4, 0), (3, 4, 0)) == pytest.approx(5.0)  # two points
    # the leans of two rods whose tracks cross in plan at the same height: they meet
    assert segment_distance((0, 0, 0), (10, 10, 10), (10, 0, 0), (0, 10, 10)) == pytest.approx(0.0, abs=1e-12)


def _tilted(sliders):
    from types import SimpleNamespace

    from pipeline.drive import tilted

    arrangement = SimpleNamespace(variant="spool", free_below_mm=0.0, block_mm=(0.0, 0.0, 0.0),
                                  rods_straight_above_mm=0.0)
    mech, why = tilted.design(sliders, STACK, arrangement, Material(string_diameter_mm=3.5))
    assert mech is not None, why
    return mech


def test_tilted_rods_lean_no_steeper_than_45_degrees_and_cross_the_deck_in_their_slots():
    from pipeline.drive import tilted
    from pipeline.geom.mechanism.tilted import report

    mech = _tilted(_star(3, d_tight=30.0, stroke=40.0))
    assert mech.lean_mm == pytest.approx(40.0)  # the longest track over tan 45°
    rep = report(mech, STACK)
    assert not rep["failures"] and rep["pressure_deg"] == pytest.approx(45.0) and rep["slot_offset_mm"] < 1e-9
    for s in mech.sliders:  # the lowering's kinematics: still, then linear from loose to tight
        sv = sy.slider_s_at(mech, s, np.array([0.0, mech.straight_mm, mech.straight_mm + mech.lean_mm / 2,
                                              mech.input_deg]))
        assert sv.tolist() == pytest.approx([s.stroke_mm, s.stroke_mm, s.stroke_mm / 2, 0.0])
    fixed = tilted.fixed_parts(mech, STACK, {})
    assert fixed is not None and [n for n, _, _ in fixed][0] == "lead screw" and len(fixed) == 5
    assert not report(mech, STACK, fixed)["failures"]


def test_tilted_certificate_rejects_leans_that_meet_though_the_tracks_look_apart_in_y():
    from pipeline.geom.mechanism.tilted import report

    # two tracks crossing in plan: at the same lowering both crossings pass the same point
    crossing = (_slider(1, (40.0, 40.0), (-1.0, -1.0), 56.0), _slider(2, (0.0, 40.0), (1.0, -1.0), 56.0))
    rep = report(_tilted(crossing), STACK)
    assert any("Theorem 2" in f for f in rep["failures"])
    apart = (_slider(1, (0.0, 40.0), (0.0, 1.0), 30.0), _slider(2, (0.0, -40.0), (0.0, -1.0), 30.0))
    assert not report(_tilted(apart), STACK)["failures"]


# ---------------------------------------------------------------- the block's seat


def test_the_seat_keeps_the_bottom_halves_clear_of_the_carriages_and_spacers_off_the_slots():
    from types import SimpleNamespace

    from shapely.geometry import LineString, box

    from pipeline.artifacts import BlockFrame
    from pipeline.drive import seat

    arr = SimpleNamespace(variant="six-piece", frame=BlockFrame(axis_deg=30.0, offset=(-50.0, -20.0)),
                          block_mm=(120.0, 60.0, 25.0), free_below_mm=7.0, rods_straight_above_mm=6.0)
    corners, _ = seat.block_corners(arr)
    assert corners[0] == pytest.approx([-50.0 * math.cos(math.radians(30)) + 20.0 * math.sin(math.radians(30)),
                                        -50.0 * math.sin(math.radians(30)) - 20.0 * math.cos(math.radians(30))])
    h = seat.seat_height(arr, 8.0, 0.3)  # carriages 8 mm tall stand under the block
    assert h == pytest.approx(15.3) and seat.drop_clearance(arr, h, 8.0) == pytest.approx(1.3)  # drop = 6 mm
    slot = LineString([corners[0], corners[2]]).buffer(3.15)  # a slot along the block's diagonal
    squares = seat.spacers(arr, slot, 1.2, box(-500, -500, 500, 500))
    assert len(squares) == 4 and all(q.distance(slot) >= 1.2 - 1e-9 for q in squares)
    with pytest.raises(ValueError):
        seat.spacers(arr, slot, 1.2, box(1000, 1000, 1001, 1001))  # no plate under the block


def _slot_gap_every_pair(mech, th, table):
    """The cam slots' least centreline distance measured on every pair of samples of
    every pair of sliders on one shaft, the first pair in slider order at it."""
    slots = {s.index: cam_plate.cam_slot(mech, s, th, table[s.index][1]) for s in mech.sliders}
    best, who = math.inf, None
    for i, a in enumerate(mech.sliders):
        for b in mech.sliders[i + 1:]:
            if a.shaft == b.shaft:
                pa, pb = slots[a.index], slots[b.index]
                d = float(np.hypot(pa[:, None, 0] - pb[None, :, 0], pa[:, None, 1] - pb[None, :, 1]).min())
                if d < best:
                    best, who = d, f"of sliders {a.index} and {b.index}"
    return best, who


@pytest.mark.parametrize("n, d_tight, stroke, crowded", [(3, 30.0, 25.0, {False, True}), (7, 40.0, 60.0, {True}),
                                                          (12, 25.0, 80.0, {True})])
def test_the_cam_slot_gap_is_every_pair_s_least_distance_where_it_fails(n, d_tight, stroke, crowded):
    """The plate check measures only samples closer than the wall needs; where two slots
    come that close it names the same distance and pair as measuring every pair of samples,
    and it reports no gap where none does."""
    need = 2 * (STACK.rod_r + STACK.clearance) + STACK.wall
    sliders = _star(n, d_tight=d_tight, stroke=stroke, finish=[(1 + k % 3) / 3 for k in range(n)])
    seen = set()
    for mech in sy.cam_candidates(sliders, ()):
        th = ck.thetas(mech)
        table = ck.motion_table(mech, th)
        _, gap, who = cam_plate.plates(mech, STACK, th, table, need)
        best, pair = _slot_gap_every_pair(mech, th, table)
        if best < need:
            assert (gap, who) == (best, pair)
        else:
            assert (gap, who) == (math.inf, None)
        seen.add(best < need)
    assert seen == crowded  # the three slots fit on some plates; seven and twelve on none


@pytest.mark.parametrize("n, finish", [(3, None), (3, [0.5, 1.0, 1.0]), (7, [(1 + k % 3) / 3 for k in range(7)])])
def test_a_screened_report_gives_the_first_failure_or_the_whole_report(n, finish):
    """Screening (drive candidates) stops at the first failing check: the reason said is the
    full report's first, and a candidate that passes gets the full report."""
    sliders = _star(n, d_tight=30.0, stroke=25.0, finish=finish)
    mechs = list(sy.cam_candidates(sliders, ())) + sy.linkage_candidates(sliders, STACK.arm_mm)
    outcomes = set()
    for mech in mechs:
        full = ck.kinematic_report(mech, STACK, {}, bed=(210.0, 250.0))
        screened = ck.kinematic_report(mech, STACK, {}, bed=(210.0, 250.0), screen=True)
        if full["failures"]:
            assert screened["failures"] == full["failures"][:len(screened["failures"])] and screened["failures"]
        else:
            assert screened == full
        outcomes.add(bool(full["failures"]))
    assert outcomes == ({True} if n == 7 else {True, False})
