"""The sliding cam (pipeline/geom/mechanism/slide*.py, pipeline/drive/slide_*.py): its
profile, pressure angle, rack and pinion against closed forms; its synthesis on
side-by-side tracks where a turning cam cannot work; its certificate catching slots
that meet; and the sounding line's built drive read back from its files (DESIGN §5
"The drive works")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import assert_drive_motion, built_manifest
from pipeline.geom.mechanism import check as ck
from pipeline.geom.mechanism import kinematics as kin
from pipeline.geom.mechanism import slide as sl
from pipeline.geom.mechanism import slide_check as sc
from pipeline.drive import slide_parts as sp
from pipeline.geom.mechanism import synthesis as sy
from pipeline.params import Fixture, Tolerance

FIXTURE = Fixture(rod_diameter_mm=6.0, slider_carriage_mm=9.0, slider_height_mm=8.0, base_thickness_mm=6.0,
                  crank_pin_diameter_mm=4.0)
STACK = ck.stack_of(FIXTURE, Tolerance())


def _slider(index, tight, u, stroke, finish_t=1.0, group=0):
    u = np.asarray(u, dtype=float) / np.hypot(*u)
    return sy.Slider(index=index, rods=(index,), tight=tuple(map(float, tight)), u=tuple(map(float, u)),
                     stroke_mm=float(stroke), group=group, finish_t=finish_t, offsets=())


def _side_by_side():
    """A sounding-line unit in miniature: two long tracks of the later group and, between
    them, two short ones of the earlier group whose tight ends are 6 mm apart along x, so
    their dwell slots (parallel to the travel) could not keep a wall between them."""
    return (_slider(1, (0.0, 0.0), (-1.0, 0.0), 110.0, 1.0, 1),
            _slider(2, (20.0, -12.0), (-1.0, 0.0), 18.0, 0.5, 0),
            _slider(3, (26.0, -24.0), (-1.0, 0.0), 15.0, 0.5, 0),
            _slider(4, (4.0, -36.0), (-1.0, 0.0), 100.0, 1.0, 1))


# ------------------------------------------------------------------ closed forms


def test_ramped_profile_starts_and_ends_at_rest_and_peaks_at_one_over_one_minus_beta():
    x = np.linspace(0.0, 1.0, 20001)
    f = kin.ramped(x)
    v = np.gradient(f, x)
    assert f[0] == 0.0 and f[-1] == pytest.approx(1.0, abs=1e-12)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3
    assert np.all(np.diff(f) >= -1e-15)  # monotone
    assert v.max() == pytest.approx(1.0 / (1.0 - kin.RAMP), rel=1e-6)
    # continuous where the ramps meet the constant part
    for at in (kin.RAMP, 1.0 - kin.RAMP):
        k = int(round(at * 20000))
        assert abs(f[k + 1] - f[k - 1]) < 1e-3


def test_pressure_angle_of_a_track_across_the_travel_is_atan_of_the_slope():
    """u ⟂ m: the slot runs along (ds/dD)·u − m, so tan(pressure) = |ds/dD|; the profile's
    peak slope is S/(1 − β) over the window's travel."""
    from dataclasses import replace

    r, deg = sl.pitch_radius(), 360.0
    s = replace(_slider(1, (0.0, 0.0), (1.0, 0.0), 60.0), finish_deg=deg)
    mech = sy.Mechanism("cam", ((0.0, 0.0),), deg, -1, (s,), slide=(0.0, 1.0), pitch_mm=r)
    th = ck.thetas(mech)
    sv = sy.slider_s_at(mech, mech.sliders[0], th)
    travel = r * math.radians(deg)
    expect = math.degrees(math.atan(60.0 / (1.0 - kin.RAMP) / travel))
    assert sc.pressure_deg(mech, mech.sliders[0], th, sv) == pytest.approx(expect, abs=0.05)
    assert float(sl.travel_mm(mech, np.array([deg]))[0]) == pytest.approx(2 * math.pi * r, rel=1e-12)


def test_involute_pinion_has_its_teeth_tip_and_pitch_thickness():
    mod, z = sl.PINION_MODULE_MM, sl.PINION_TEETH
    gear = sp.involute_gear(z, mod, sl.PRESSURE_ANGLE_GEAR_DEG, samples=64)
    r = mod * z / 2
    from shapely.geometry import Point

    outer = max(math.hypot(x, y) for x, y in gear.exterior.coords)
    assert outer == pytest.approx(r + mod, abs=1e-9)
    ring = gear.intersection(Point(0, 0).buffer(r + 0.01, 2048).difference(Point(0, 0).buffer(r - 0.01, 2048)))
    assert len(ring.geoms) == z
    # tooth thickness at the pitch circle: half the circular pitch, π·m/2
    assert ring.area / 0.02 / z == pytest.approx(math.pi * mod / 2, rel=5e-3)


def test_rack_teeth_have_the_pinion_pitch_and_thin_by_the_backlash():
    band, teeth = sp.rack_teeth(0.0, 1, 0.0, 60.0)
    mod = sl.PINION_MODULE_MM
    pitch = math.pi * mod
    centres = sorted(g.centroid.y for g in teeth.geoms)
    assert np.allclose(np.diff(centres), pitch, atol=1e-9)
    from shapely.geometry import LineString

    at_pitch = teeth.intersection(LineString([(0.0, -10.0), (0.0, 70.0)]))
    widths = [g.length for g in at_pitch.geoms]
    assert np.allclose(widths, pitch / 2 - sl.BACKLASH_MM, atol=1e-9)
    assert teeth.bounds[2] == pytest.approx(mod) and teeth.bounds[0] == pytest.approx(-1.25 * mod)
    # a space (not a tooth) sits at every multiple of the pitch: the pinion's tooth goes there
    assert not teeth.contains(LineString([(0.0, pitch * 3), (0.0, pitch * 3 + 1e-3)]))


# ------------------------------------------------------------------ synthesis


@pytest.mark.parametrize("deg", [0.0, 17.0, 33.3, 120.0, 251.0])
def test_the_plate_is_one_region_in_any_turned_frame_and_its_area_is_the_rectangles(deg):
    """Neighbouring rectangles (plate axes) share an edge but differ in height; turned
    into the world and snapped corner by corner they would part by a grid cell (a chain
    of three overhands crashed on a two-piece plate). Made in the plate's axes first,
    the plate is one polygon with the rectangles' area, in every frame."""
    m = np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
    rects = [(-40.3, -10.7, -20.1, 30.9), (-10.7, 25.2, -35.5, 12.25), (25.2, 61.9, -5.0, 44.4)]
    plate = sl.plate_polygon(rects, m)
    assert plate.geom_type == "Polygon" and not plate.interiors
    want = sum((a1 - a0) * (b1 - b0) for a0, a1, b0, b1 in rects)
    assert plate.area == pytest.approx(want, abs=0.05)  # snapped corners: ≤ 0.5 µm each
    outline = sl.plate_outline(rects)
    assert outline.geom_type == "Polygon" and outline.area == pytest.approx(want, rel=1e-12)


def test_side_by_side_tracks_defeat_a_turning_cam_but_a_sliding_one_reaches_every_target():
    sliders = _side_by_side()
    turning = [ck.kinematic_report(m, STACK, {}) for m in sy.cam_candidates(sliders, ())]
    assert turning and all(r["failures"] for r in turning)
    mech = next(iter(sl.candidates(sliders, STACK)))
    assert mech.slide and mech.pitch_mm == pytest.approx(sl.pitch_radius())
    assert any(s.arm_mm for s in mech.sliders)  # the earlier group's dwell slots needed an arm
    report = ck.kinematic_report(mech, STACK, {})
    assert not report["failures"], report["failures"]
    assert report["end_error_mm"] <= ck.END_MM and report["pressure_deg"] <= 50.0 and report["order_ok"]
    assert report["cam_slot_margin_mm"] >= 0.0 and report["cam_mesh_margin_mm"] >= 0.0
    th = ck.thetas(mech)
    for s in mech.sliders:  # the earlier group dwells from half the input on
        sv = sy.slider_s_at(mech, s, th)
        if s.finish_t < 1.0:
            assert np.all(np.abs(sv[th >= mech.input_deg * 0.5]) < 1e-9)
            assert sv[th < mech.input_deg * 0.5].min() > 0.0
    fixed = sl_fixed(mech)
    assert fixed is not None
    names = [n for n, _, _ in fixed]
    assert sum(n.startswith("guide") for n in names) == sl.GUIDES and sum(n.startswith("leg") for n in names) == 4
    full = ck.kinematic_report(mech, STACK, {}, fixed=fixed)
    assert not full["failures"], full["failures"]
    assert full["cam_guide_margin_mm"] >= 0.0 and full["cam_sweep_gap_mm"] >= 0.0


def sl_fixed(mech):
    from pipeline.drive.slide_fixed import fixed_parts

    return fixed_parts(mech, STACK, {})


def test_the_certificate_catches_slots_that_meet_and_a_pinion_off_its_pitch_line():
    from dataclasses import replace

    mech = next(iter(sl.candidates(_side_by_side(), STACK)))
    bare = replace(mech, sliders=tuple(replace(s, arm_mm=0.0) for s in mech.sliders))
    report = ck.kinematic_report(bare, STACK, {})
    assert any("cam slots" in f for f in report["failures"])
    moved = replace(mech, shafts=(tuple(np.asarray(mech.shafts[0]) + np.array([0.3, 0.0])),))
    assert any("pitch distance" in f for f in ck.kinematic_report(moved, STACK, {})["failures"])


def test_pinion_turns_clockwise_on_the_high_edge_so_the_rack_moves_along_the_travel():
    mech = next(iter(sl.candidates(_side_by_side(), STACK)))
    th = ck.thetas(mech)
    rects = sl.plate_rects(mech, STACK, th, ck.motion_table(mech, th))
    _, side = sl.rack_rect(mech, rects)
    e1, e2 = sl.frame_of(mech.slide)
    centre = np.asarray(mech.shafts[0])
    contact = centre - side * sl.pitch_radius() * e1
    omega = mech.sense  # +1 ccw: the pinion's surface speed at the contact is ω ẑ × (contact − centre)
    rel = contact - centre
    speed = omega * np.array([-rel[1], rel[0]])
    assert float(speed @ e2) > 0.0  # along the travel, with the plate


# ------------------------------------------------------------------ the sounding line, built


@pytest.fixture(scope="module")
def sounding_line(tmp_path_factory):
    return built_manifest(tmp_path_factory.mktemp("slide"), "sounding-line")


@pytest.mark.slow
def test_sounding_line_builds_a_sliding_cam_after_the_turning_ones_fail(sounding_line):
    out, manifest = sounding_line
    drive = manifest["drive"]
    assert drive["mechanism"] == "cam"
    kinds = [(c["kind"], c["passed"]) for c in drive["candidates"]]
    assert kinds == [("passive", False), ("linkage", False), ("cam", True)]
    assert_drive_motion(drive)
    check = drive["check"]
    assert check["order_ok"] and check["cam_slot_margin_mm"] >= 0 and check["cam_guide_margin_mm"] >= 0
    assert check["cam_sweep_gap_mm"] >= 0 and check["cam_mesh_margin_mm"] >= 0
    rows = drive["kinematics"]["rows"]
    for k, s in enumerate(drive["sliders"], 1):
        at = [r[k] for r in rows if r[0] >= s["finish_deg"] - 1e-9]
        assert max(abs(x) for x in at) <= 0.2  # done at its group's angle, and holds
    assert {s["group"] for s in drive["sliders"]} == {0, 1}
    roles = {p["name"]: p["role"] for p in manifest["parts"]}
    for name in ("pinion", "guide-1", "motor-mount", "leg-1"):
        assert name in roles
    assert roles["pinion"] == "pinion" and roles["guide-1"] == "guide"
    # the legs stand outside the plate's sweep, at the plate's ends: stands under guides carry it between them
    assert any(n.startswith("guide-stand-") and r == "leg" for n, r in roles.items())
    assert sum(r == "cam-plate" for r in roles.values()) >= 2  # tiled between the units
    assert any(t["plate"] == "cam-plate" for t in drive["tiles"])
    items = {h["item"] for h in drive["hardware"]}
    assert {"motor", "steel rod", "dowel pin (cam pin)"} <= items
    svg = (out / "previews" / "drive.svg").read_text()
    assert svg.count("<animateTransform ") == 1  # the plate slides


@pytest.mark.slow
def test_sounding_line_cam_plate_tiles_read_back_closed_flat_and_on_the_bed(sounding_line):
    from pipeline.geom import meshcheck as mc

    out, manifest = sounding_line
    bed = sorted([250.0, 210.0])
    for p in manifest["parts"]:
        if p["role"] not in ("cam-plate", "pinion", "guide", "leg", "motor-mount", "collar"):
            continue
        v, t = mc.read_binary_stl((out / "parts" / f"{p['name']}.stl").read_bytes())
        r = mc.mesh_report(v, t)
        assert r.open_edges == r.nonmanifold_edges == r.misoriented_edges == 0 and r.components == 1, p["name"]
        lo, hi = np.asarray(v).min(axis=0), np.asarray(v).max(axis=0)
        assert abs(lo[2]) < 1e-4, p["name"]
        assert all(a <= b + 1e-6 for a, b in zip(sorted((hi - lo)[:2].tolist()), bed)), p["name"]


# ------------------------------------------------------------------ powered rods (pipeline/drive/powered.py)


def test_a_powered_rod_gets_a_bearing_seat_and_its_bracket_keeps_off_tracks_and_columns():
    from types import SimpleNamespace

    from pipeline.drive import powered

    layout = SimpleNamespace(low_tension_rods=(7, 9))
    seats, notes = powered.seats(layout, {7: (0.0, 0.0), 8: (50.0, 0.0)})
    assert seats == ((7, (0.0, 0.0)),) and len(notes) == 1 and "rod 9" in notes[0]  # 9 rides a slider
    holes = powered.plate_holes(seats, STACK)
    assert holes[0].contains(__import__("shapely").geometry.Point(powered.BEARING_OD_MM / 2 - 0.05, 0.0))
    mech = sy.Mechanism("passive", (), 0.0, 0, (_slider(1, (0.0, 20.0), (1.0, 0.0), 60.0),))
    fixed = tuple(powered.fixed_items(seats))
    assert powered.clash(fixed, mech, STACK) is None
    near = fixed + (("leg 1", (20.0, 0.0), 8.0),)
    assert "leg 1 stands on the motor bracket" in powered.clash(near, mech, STACK)
    crossing = sy.Mechanism("passive", (), 0.0, 0, (_slider(1, (-30.0, 0.0), (0.0, 1.0), 60.0),
                                                     _slider(2, (powered.COLUMN_AT_MM, -30.0), (0.0, 1.0), 60.0)))
    assert "falls in the track of slider 2" in powered.clash(fixed, crossing, STACK)
    (part,) = powered.parts(seats, STACK)
    from pipeline.geom import meshcheck as mc

    r = mc.mesh_report(part.vertices, part.triangles)
    assert r.open_edges == r.nonmanifold_edges == 0 and r.components == 1 and r.volume_mm3 > 0


@pytest.mark.slow
def test_a_flagged_stationary_rod_is_powered_and_its_bracket_is_certified_clear(tmp_path):
    from conftest import stage_values

    _, values = stage_values(tmp_path, "cloverleaf-powered", "drive", keep=("layout",))
    layout, drive = values["layout"], values["drive"]
    assert 0 in layout.low_tension_rods and 0 in dict(drive.stationary)
    assert any(n == "powered rod 0" for n, _, _ in drive.fixed)
    report = ck.kinematic_report(drive.mech, drive.stack, dict(drive.stationary), fixed=drive.fixed)
    assert not report["failures"] and report["clearance_mm"] >= drive.stack.clearance
    assert "rod-motor-mount-0" in [p.name for p in drive.parts]
    items = {i for i, _, _ in drive.hardware}
    assert {"N20 gear motor", "606ZZ ball bearing (6 × 17 × 6 mm)", "rigid shaft coupler"} <= items
    lengths = dict(drive.rod_length_mm)
    assert lengths[0] > lengths[3]  # rod 0 reaches down into its coupler; rod 3 stops at the plate
