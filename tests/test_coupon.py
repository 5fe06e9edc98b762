"""The fit-test coupon (pipeline.coupon): every part one closed volume on its bytes read
back, the holes, slot, pin, key and rib measured on the meshes against the stated fits
in closed form, a small footprint, deterministic bytes, and its place in the build."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest

from pipeline import coupon as cp
from pipeline.artifacts import Encoded
from pipeline.geom import meshcheck as mc
from pipeline.geom import solid as so
from pipeline.geom.grid import GRID_MM
from pipeline.params import Fixture, Printer, Tolerance

FIXTURE = Fixture(rod_diameter_mm=6.0, slider_carriage_mm=9.0, slider_height_mm=8.0, channel_mm=7.5)
TOL = Tolerance()
EPS = 4 * GRID_MM  # the grid's reach on a snapped corner, twice over


@pytest.fixture(scope="module")
def parts():
    return {p.name: p for p in cp.coupon_parts(FIXTURE, TOL)}


@pytest.fixture(scope="module")
def dims():
    return cp.coupon_dimensions(FIXTURE, TOL)


def _read(part):
    v, t = mc.read_binary_stl(so.binary_stl(part.vertices, part.triangles))
    return np.asarray(v, dtype=np.float64), t


def test_three_parts_each_one_closed_volume_on_the_bytes_read_back(parts):
    assert sorted(parts) == ["fit-coupon", "fit-coupon-dovetail", "fit-coupon-slider"]
    for p in parts.values():
        assert p.role == cp.ROLE and p.colour.startswith("#")
        data = so.binary_stl(p.vertices, p.triangles)
        v, t, dropped = mc.read_binary_stl(data, with_dropped=True)
        r = mc.mesh_report(v, t, dropped=dropped)
        assert (r.open_edges, r.nonmanifold_edges, r.misoriented_edges, r.fins, dropped) == (0, 0, 0, 0, 0), p.name
        assert r.components == 1 and r.volume_mm3 > 100.0, p.name
        assert abs(float(np.min(v[:, 2]))) < 1e-9  # flat on the bed


def test_verify_printable_checks_pass_on_the_coupon(parts):
    from pipeline.verify.printable import coupon_checks

    files = tuple(sorted((f"parts/{p.name}.stl", so.binary_stl(p.vertices, p.triangles)) for p in parts.values()))
    rows = coupon_checks(Encoded(files=files, coupon=tuple(parts.values())), TOL, Printer(bed_mm=(250, 210, 210)))
    walls = {name: value for name, value, _, _ in rows if name.endswith("thinnest wall")}
    assert len(walls) == 3 and min(walls.values()) >= TOL.min_wall_mm - 0.005


def _ring(v, centre, z, r_lo, r_hi):
    """Vertices at height z (mm) whose distance from ``centre`` lies in [r_lo, r_hi]."""
    d = np.hypot(v[:, 0] - centre[0], v[:, 1] - centre[1])
    return d[(np.abs(v[:, 2] - z) < 1e-6) & (d >= r_lo) & (d <= r_hi)]


def test_each_rod_hole_is_the_arrangements_hole_at_its_stated_clearance(parts, dims):
    from pipeline.fits import ROD_HOLE_SEGMENTS as N

    v, _ = _read(parts["fit-coupon"])
    t = dims["plate"]
    assert [round(c - TOL.clearance_mm, 9) for c, _, _ in dims["holes"]] == list(cp.STEPS_MM)
    for clearance, r, xy in dims["holes"]:
        assert r == pytest.approx(FIXTURE.rod_diameter_mm / 2 + clearance)
        for z in (0.0, t):
            d = _ring(v, xy, z, r - 0.05, r + 0.05)
            assert len(d) >= N  # every corner of the 128-gon on both faces (and points on its sides)
            # so.circle: corners at r / cos(π/N) + one cell, then snapped; the hole's
            # inscribed circle (apothem) is then r to within the grid: diameter − rod = 2 × clearance
            corner = r / math.cos(math.pi / N) + GRID_MM
            assert abs(float(d.max()) - corner) <= EPS and float(d.min()) >= corner * math.cos(math.pi / N) - EPS
            apothem = float(d.max()) * math.cos(math.pi / N)
            assert apothem >= r - EPS and 2 * apothem - FIXTURE.rod_diameter_mm == pytest.approx(2 * clearance,
                                                                                                     abs=3 * EPS)


def test_hole_k_has_k_dots_below_it(parts, dims):
    v, _ = _read(parts["fit-coupon"])
    floor = v[np.abs(v[:, 2] - (dims["plate"] - cp.DOT_DEPTH_MM)) < GRID_MM]
    xs = np.array([xy[0] for _, _, xy in dims["holes"]])
    nearest = np.argmin(np.abs(floor[:, None, 0] - xs[None, :]), axis=1)
    counts = [int(np.sum(nearest == k)) // cp.DOT_SEGMENTS for k in range(len(xs))]
    assert counts == list(range(1, len(xs) + 1))


def test_the_slider_runs_in_the_slot_with_the_drives_clearance(parts, dims):
    body, _ = _read(parts["fit-coupon"])
    (ax, ay), (bx, by), half = dims["slot"]
    top = body[(np.abs(body[:, 2] - dims["plate"]) < 1e-6) & (body[:, 0] >= ax - 1e-6) & (body[:, 0] <= bx + 1e-6)
               & (np.abs(body[:, 1] - ay) < half + 0.01)]
    width = float(top[:, 1].max() - top[:, 1].min())
    assert width == pytest.approx(FIXTURE.rod_diameter_mm + TOL.clearance_mm, abs=EPS)  # track_slot's rule
    slider, _ = _read(parts["fit-coupon-slider"])
    o = cp._slider_axis(dims)
    pin = slider[slider[:, 2] > dims["carriage_h"] + 1e-6]
    reach = np.hypot(pin[:, 0] - o, pin[:, 1] - o)
    rod_r = FIXTURE.rod_diameter_mm / 2
    assert reach.max() <= rod_r + 1e-9 and reach.min() >= rod_r * math.cos(math.pi / cp.PIN_SEGMENTS) - EPS
    assert width - 2 * reach.max() >= TOL.clearance_mm - EPS  # never tighter than stated
    assert width - 2 * reach.max() <= TOL.clearance_mm + 2 * EPS
    # assembled (turned over, pin down in the slot) and slid to the slot's far end, it
    # meets the body nowhere, and its carriage rests on the plate
    b = so.from_arrays(*_read(parts["fit-coupon"]))
    s = so.apply(so.from_arrays(*_read(parts["fit-coupon-slider"])), np.asarray(parts["fit-coupon-slider"].assembly_transform))
    assert s.bounding_box()[2] == pytest.approx(0.0, abs=1e-6)
    for shift in (0.0, bx - ax):
        assert so.overlap_volume(b, so.translate(s, (shift, 0.0, 0.0))) < 1e-6


def test_key_rib_and_dovetail_fit_as_the_arrangement_cuts_them(parts, dims):
    from pipeline.fits import RIB

    body, _ = _read(parts["fit-coupon"])
    kx0, ky0, kx1, ky1, depth = dims["key_slot"]
    floor = body[np.abs(body[:, 2] - (dims["plate"] - depth)) < GRID_MM]
    floor = floor[(floor[:, 0] > kx0 - 0.01) & (floor[:, 0] < kx1 + 0.01)]
    tile, _ = _read(parts["fit-coupon-dovetail"])
    rib = tile[np.abs(tile[:, 2] - (dims["plate"] + RIB[2])) < 1e-6]
    for axis, size in ((0, RIB[0]), (1, RIB[1])):
        slot_w = float(np.ptp(floor[:, axis]))
        assert float(np.ptp(rib[:, axis])) == pytest.approx(size, abs=EPS)
        assert slot_w - size == pytest.approx(2 * TOL.clearance_mm, abs=2 * EPS)
    assert depth == pytest.approx(RIB[2] + TOL.clearance_mm, abs=GRID_MM)
    # the tab in its socket: they touch (no clearance, as the tiles are cut) and do not overlap
    b = so.from_arrays(*_read(parts["fit-coupon"]))
    m = so.apply(so.from_arrays(*_read(parts["fit-coupon-dovetail"])),
                 np.asarray(parts["fit-coupon-dovetail"].assembly_transform))
    assert so.overlap_volume(b, m) < 1e-3
    assert b.min_gap(m, 0.1) <= 1e-6


def test_a_small_print_footprint_and_the_channel_only_where_the_knot_prints_one(parts, dims):
    boxes = {n: (p.vertices.min(axis=0), p.vertices.max(axis=0)) for n, p in parts.items()}
    lo, hi = boxes["fit-coupon"]
    assert hi[0] - lo[0] <= 80.0 and hi[1] - lo[1] <= 60.0
    area = sum(float((h - lo_)[0] * (h - lo_)[1]) for lo_, h in boxes.values())
    assert area <= 80.0 * 60.0
    x0, y0, x1, y1, c, floor = dims["channel"]
    assert (x1 - x0, c) == (cp.CHANNEL_LENGTH_MM, FIXTURE.channel_mm) and float(hi[2]) == pytest.approx(floor + c)
    spool = cp.coupon_parts(FIXTURE, TOL, channel_mm=0.0)[0]  # a spool plan prints no channel
    assert float(spool.vertices[:, 2].max()) == pytest.approx(dims["plate"])


def _hashes_script():
    return ("import hashlib\nfrom pipeline import coupon as cp\nfrom pipeline.geom import solid as so\n"
            "from pipeline.params import Fixture, Tolerance\n"
            f"for p in cp.coupon_parts(Fixture(**{FIXTURE.to_dict()!r}), Tolerance()):\n"
            "    print(p.name, hashlib.sha256(so.binary_stl(p.vertices, p.triangles)).hexdigest())\n")


def test_bytes_are_deterministic_in_this_process_and_another(parts):
    again = cp.coupon_parts(FIXTURE, TOL)
    here = [f"{p.name} {hashlib.sha256(so.binary_stl(p.vertices, p.triangles)).hexdigest()}" for p in again]
    assert [so.binary_stl(p.vertices, p.triangles) for p in again] == \
        [so.binary_stl(parts[p.name].vertices, parts[p.name].triangles) for p in again]
    run = subprocess.run([sys.executable, "-c", _hashes_script()], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-500:]
    assert run.stdout.split("\n")[:-1] == here


def test_fit_instructions_name_every_hole_and_the_current_setting():
    lines = cp.fit_instructions(FIXTURE, TOL, string_mm=3.5)
    text = "\n".join(lines)
    for k, s in enumerate(cp.STEPS_MM, 1):
        assert f"hole {k} " in text and f"(clearance {TOL.clearance_mm + s:.2f})" in text
    assert "hole 1" in text and "current tolerance.clearance_mm = 0.3 mm" in text
    assert any(line.startswith("Channel:") and "3.5 mm string" in line for line in lines)
    assert not any(line.startswith("Channel:") for line in cp.fit_instructions(FIXTURE, TOL, channel_mm=0.0))


def test_a_clearance_that_leaves_no_hole_is_refused():
    with pytest.raises(ValueError, match="tightest"):
        cp.coupon_dimensions(FIXTURE, Tolerance(clearance_mm=-2.8))


@pytest.mark.slow
def test_the_overhand_build_writes_packs_and_verifies_the_coupon(tmp_path):
    from conftest import build_in
    from pipeline.plates import read_plate

    out = build_in(tmp_path, "overhand")
    on_plates = {name for plate in out.glob("*.3mf") for name, _, _ in read_plate(plate.read_bytes())}
    for name in ("fit-coupon", "fit-coupon-slider", "fit-coupon-dovetail"):
        assert (out / "parts" / f"{name}.stl").exists() and name in on_plates
