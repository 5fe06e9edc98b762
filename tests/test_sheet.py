"""The ``sheet`` stage (pipeline.sheet): print figures against closed forms, the part pictures,
the bought hardware, and the PDF and README of a real build read back as a user's tools read
them (pdfinfo, pdffonts, pdftotext)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from pipeline.params import Printing
from pipeline.sheet import bom

PRINTING = Printing(filament="PLA", layer_height_mm=0.2, perimeters=3, infill_percent=20.0,
                    filament_diameter_mm=1.75, density_g_cm3=1.24, speed_mm_s=28.0, top_layers=5, bottom_layers=4)


def _stl(solid):
    from pipeline.geom import solid as so

    v, t = so.arrays(solid)
    return so.binary_stl(v, t)


def _frustum(bottom, top, height):
    """A square frustum standing on the bed, ``bottom`` mm wide at z = 0 and ``top`` at ``height``."""
    import manifold3d as m3d

    b, t = bottom / 2, top / 2
    pts = [(x, y, 0.0) for x in (-b, b) for y in (-b, b)] + [(x, y, height) for x in (-t, t) for y in (-t, t)]
    return m3d.Manifold.hull_points(pts)


def test_cube_figures_match_the_closed_form():
    from pipeline.geom import solid as so

    fig = bom.mesh_figures(_stl(so.box(0, 0, 0, 20, 20, 20)))
    assert fig["area_mm2"] == pytest.approx(2400.0, abs=1e-6)
    assert fig["volume_mm3"] == pytest.approx(8000.0, abs=1e-6)
    assert fig["overhang_mm2"] == 0.0 and fig["bridge_mm2"] == 0.0
    assert fig["up_mm2"] == pytest.approx(400.0) and fig["down_mm2"] == pytest.approx(400.0)
    est = bom.print_figures(fig, PRINTING, 0.4)
    width = bom.EXTRUSION_WIDTH * 0.4
    shell = 1600.0 * 3 * width + (400.0 * 5 + 400.0 * 4) * 0.2  # sides: perimeters; top and bottom: solid layers
    extruded = shell + 0.2 * (8000.0 - shell)                   # 3904 mm³
    assert est["extruded_mm3"] == pytest.approx(extruded)
    assert est["filament_g"] == pytest.approx(extruded * 1.24e-3)
    assert est["filament_m"] == pytest.approx(extruded / (math.pi * 0.875 ** 2) / 1000)
    assert est["layers"] == 100 and not est["supports"]
    assert est["time_min"] == pytest.approx((extruded / (28.0 * width * 0.2) + 100 * bom.LAYER_S) / 60)


def test_an_overhang_past_45_degrees_needs_supports_and_a_bridge_does_not():
    from pipeline.geom import solid as so

    # frustum 10 → 50 mm over 10 mm: each side rises 10 mm over a 20 mm run (63° from vertical)
    fig = bom.mesh_figures(_stl(_frustum(10.0, 50.0, 10.0)))
    side = (10.0 + 50.0) / 2 * math.hypot(20.0, 10.0)
    assert fig["overhang_mm2"] == pytest.approx(4 * side, rel=1e-6)
    assert bom.print_figures(fig, PRINTING, 0.4)["supports"]
    # the same frustum upside down leans inwards only: no overhang
    assert bom.mesh_figures(_stl(_frustum(50.0, 10.0, 10.0)))["overhang_mm2"] == 0.0
    # a table: a 30 mm slab on a 10 mm post; its underside is a horizontal bridge, not an overhang
    table = so.union([so.box(10, 10, 0, 20, 20, 10), so.box(0, 0, 10, 30, 30, 12)])
    fig = bom.mesh_figures(_stl(table))
    assert fig["overhang_mm2"] == 0.0 and fig["bridge_mm2"] == pytest.approx(900.0 - 100.0, abs=1e-6)


def test_stocked_screw_lengths():
    assert bom.standard_m3(27.9 + 1 + 2.4 + 1) == 35
    assert bom.standard_m3(6.0) == 6 and bom.standard_m3(6.01) == 8
    with pytest.raises(ValueError, match="threaded rod"):
        bom.standard_m3(500.0)


def test_chart_ticks_are_round_and_cover_the_range():
    from pipeline.sheet.pdf import _ticks

    assert _ticks(0.0, 180.0) == [0.0, 50.0, 100.0, 150.0]
    assert _ticks(2.3, 2.9) == [2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9]


def test_plan_view_keeps_a_through_hole_open_and_front_view_is_the_silhouette():
    import shapely

    from pipeline.geom import solid as so
    from pipeline.sheet.thumbs import views

    def even_odd(rings):  # the region the rings draw with the even-odd rule
        region = shapely.Polygon()
        for r in rings:
            region = region.symmetric_difference(shapely.Polygon(r))
        return region

    def signed_area(rings):  # outlines counter-clockwise count +, holes clockwise −
        return sum(0.5 * float(np.sum(r[:, 0] * np.roll(r[:, 1], -1) - np.roll(r[:, 0], -1) * r[:, 1]))
                   for r in rings)

    block = so.box(0, 0, 0, 40, 20, 10) - so.prism([so.circle((20, 10), 4)], -1, 11)
    v = views(_stl(block))
    assert [k for k, _ in v["plan"]] == [3]                  # one flat top: the highest band
    rings = v["plan"][0][1]
    plan = even_odd(rings)
    hole = so.circle((20, 10), 4)
    assert plan.area == pytest.approx(800.0 - shapely.Polygon(hole).area, rel=1e-3)
    assert signed_area(rings) == pytest.approx(plan.area, rel=1e-9)  # the hole winds clockwise
    assert not plan.contains(shapely.Point(20, 10))
    assert even_odd(v["front"]).area == pytest.approx(400.0, rel=1e-6)  # 40 × 10
    again = views(_stl(block))
    assert [(k, [r.tobytes() for r in g]) for k, g in again["plan"]] == [(k, [r.tobytes() for r in g])
                                                                         for k, g in v["plan"]]


# ------------------------------------------------------------------ a built knot, read back


@pytest.fixture(scope="module")
def overhand(tmp_path_factory):
    from conftest import build_in

    return build_in(tmp_path_factory.mktemp("sheet"), "overhand")


def _tool(name):
    if shutil.which(name) is None:
        pytest.skip(f"{name} (poppler-utils) is not installed: .ci/run installs it")
    return name


@pytest.mark.slow
def test_the_pdf_has_every_section_embedded_fonts_and_the_parts(overhand):
    pdf = overhand / "overhand-assembly.pdf"
    info = subprocess.run([_tool("pdfinfo"), str(pdf)], capture_output=True, text=True, check=True).stdout
    pages = int(next(line.split()[-1] for line in info.splitlines() if line.startswith("Pages:")))
    assert 7 <= pages <= 12
    assert "CreationDate:    Sat Jan  1 00:00:00 2000" in info or "CreationDate" not in info
    fonts = subprocess.run([_tool("pdffonts"), str(pdf)], capture_output=True, text=True, check=True).stdout
    rows = fonts.splitlines()[2:]
    assert rows and all(r.split()[-5] == "yes" for r in rows), fonts  # the "emb" column
    assert all("DejaVuSans" in r for r in rows), fonts
    text = subprocess.run([_tool("pdftotext"), str(pdf), "-"], capture_output=True, text=True, check=True).stdout
    from pipeline.sheet.pdf import SECTIONS

    for heading in SECTIONS:
        assert heading in text, heading
    manifest = json.loads((overhand / "manifest.json").read_text())
    for part in manifest["parts"]:
        assert part["name"] in text and part["file"] in text.replace("\n", "")
    assert "1+ 2- 3+ 1- 2+ 3-" in text                                  # the Gauss code
    for item in manifest["hardware"]:
        assert item["item"] in text.replace("\n", " ")


@pytest.mark.slow
def test_manifest_readme_and_sheet_agree_on_plates_parts_and_hardware(overhand):
    manifest = json.loads((overhand / "manifest.json").read_text())
    plates = manifest["plates"]
    assert [p["file"] for p in plates] == sorted(p.name for p in overhand.glob("*.3mf"))
    on_plates = sorted(n for p in plates for n in p["parts"])
    assert on_plates == sorted(p["name"] for p in manifest["parts"])
    for p in manifest["parts"]:
        pr = p["print"]
        assert pr["quantity"] == 1 and pr["material"] == "PLA" and pr["filament_g"] > 0
        # filament follows the STL's volume: never more than solid, never less than the infill share
        assert 0.2 * p["volume_mm3"] * 1.24e-3 - 0.005 <= pr["filament_g"] <= p["volume_mm3"] * 1.24e-3 + 0.005  # to 0.01 g
    for pl in plates:
        grams = sum(p["print"]["filament_g"] for p in manifest["parts"] if p["plate"] == pl["file"])
        assert pl["filament_g"] == pytest.approx(grams, abs=0.06)
    bolts = [h for h in manifest["hardware"] if h["item"].startswith("M3 ×")]
    block_h = manifest["arrangement"]["block_mm"][2]
    assert bolts and int(bolts[0]["item"].split("×")[1].split()[0]) >= block_h + 2 * bom.WASHER_M3_MM + bom.NUT_M3_MM
    assert any(h["item"] == "M3 nut (ISO 4032)" for h in manifest["hardware"])
    assert any(h["item"] == "string" for h in manifest["hardware"])
    for rel in ("overhand-assembly.pdf", "README.md"):
        assert rel in manifest["files"]
    readme = (overhand / "README.md").read_text()
    assert "overhand-assembly.pdf" in readme
    for pl in plates:
        assert pl["file"] in readme
    for h in manifest["hardware"]:
        assert h["spec"] in readme


def test_readme_of_a_build_with_nothing_to_print_says_so_last():
    from pipeline.artifacts import Sheet
    from pipeline.sheet.stage import _readme

    class K:
        name, title = "sounding-line", "Sounding line"

    empty = Sheet(files=(), parts=(), plates=(), hardware=(("string", 1, "⌀3.5 mm", "arrangement"),), steps=(),
                  fit=("Sliding fits have 0.3 mm clearance.",), settings="PLA", summary=(("knot", "x"),),
                  estimate_rule="")
    text = _readme(K, empty, {"previews/diagram.svg": b""}).decode()
    assert "nothing to print" in text.lower()
    assert text.strip().splitlines()[-1].startswith("Nothing printable")


def test_assembly_box_takes_the_print_pose_through_the_transform():
    from types import SimpleNamespace

    from pipeline.sheet.figures import assembly_box

    # a 10 × 20 × 5 mm part, turned upside down (x → x, y → −y, z → −z) and moved up 30 mm
    part = SimpleNamespace(vertices=[(0, 0, 0), (10, 20, 5)],
                           assembly_transform=((1, 0, 0, 2), (0, -1, 0, 20), (0, 0, -1, 30), (0, 0, 0, 1)))
    assert assembly_box(part) == ((2.0, 0.0, 25.0), (12.0, 20.0, 30.0))


@pytest.mark.slow
def test_every_removal_step_has_its_captioned_panel(overhand):
    manifest = json.loads((overhand / "manifest.json").read_text())
    orders = {p["removal"]["order"] for p in manifest["parts"] if p["removal"]["order"] > 0}
    text = subprocess.run([_tool("pdftotext"), str(overhand / "overhand-assembly.pdf"), "-"], capture_output=True,
                          text=True, check=True).stdout
    for k in sorted(orders):  # every step's panel is captioned "k. part: moves"
        part = next(p for p in manifest["parts"] if p["removal"]["order"] == k)
        assert f"{k}. {part['name']}:" in text


def test_readme_of_a_spool_knot_says_only_the_tightening_fixture_is_printed():
    from pipeline.artifacts import Sheet
    from pipeline.sheet.stage import _readme

    class K:
        name, title = "cloverleaf", "Chinese cloverleaf knot"

    part = {"name": "base-plate-1", "file": "parts/base-plate-1.stl", "plate": "cloverleaf-plate-1.3mf",
            "role": "base-plate", "size_mm": [100.0, 80.0, 6.0], "filament_g": 40.0, "supports": False}
    plate = {"file": "cloverleaf-plate-1.3mf", "parts": ["base-plate-1"], "filament_g": 40.0, "filament_m": 13.4,
             "time_min": 120.0}
    sheet = Sheet(files=(), parts=(part,), plates=(plate,), hardware=(), steps=(), fit=(), settings="PLA",
                  summary=(), estimate_rule="")
    text = _readme(K, sheet, {}).decode()
    assert "only its tightening\nfixture is printed" in text or "only its tightening fixture is printed" in text
    assert "cloverleaf-plate-1.3mf" in text and "Nothing printable" not in text


def test_every_seat_note_opens_the_steps_and_none_repeats_among_the_tightening_steps():
    """The seat's notes are the drive's own field, not picked from its notes by a word: a
    note on the rods' straight length (no "spacers" in it) is a seat step too."""
    from dataclasses import replace
    from types import SimpleNamespace

    from pipeline.artifacts import Drive
    from pipeline.sheet.steps import opening_steps, tightening_steps

    seat = ("the six-piece block sits on 4 spacers 12.1 mm tall on the deck; take them out first",
            "the rods must stand straight 95.0 mm above the plate (rod_height_mm is 60): the rods listed are longer")
    drive = replace(Drive.none("x"), mechanism="tilted", notes=("lower the carrier 122.5 mm",) + seat,
                    seat_notes=seat)
    arrangement = SimpleNamespace(variant="six-piece", removal_notes=("1. Lift the top halves 20 mm.",))
    opening = opening_steps(arrangement, drive)
    assert opening == ["The six-piece block sits on 4 spacers 12.1 mm tall on the deck; take them out first",
                       "The rods must stand straight 95.0 mm above the plate (rod_height_mm is 60): the rods listed "
                       "are longer", "Lift the top halves 20 mm."]
    tightening = tightening_steps(drive, SimpleNamespace(pull_length_mm=0.0))
    assert "Lower the carrier 122.5 mm." in tightening and not any("spacers" in t for t in tightening)


def test_reportlabs_c_number_formatting_is_loaded_and_writes_the_pure_python_strings():
    """rl-accel (a pinned dependency) formats every number in the PDF's content streams;
    its strings must be the pure-Python formatter's, so the bytes do not depend on it."""
    code = ("import random, reportlab; reportlab._rl_testing = True; import reportlab.lib.rl_accel as ra; "
            "c, py = ra._c_funcs['fp_str'], ra._py_funcs['fp_str']; r = random.Random(4); "
            "vals = [r.uniform(-2000, 2000) for _ in range(40000)] + [round(r.uniform(-900, 900), 2) "
            "for _ in range(40000)] + [r.uniform(-1e-3, 1e-3) for _ in range(5000)] + "
            "[0.0, -0.0, 1e-7, 2e-7, 0.5, 1.0, 10.0, 1000.0, 999.9999996, 123456.789, 0.015, 2.5]; "
            "print(sum(c(v) != py(v) for v in vals), len(vals))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", "85012"]
    from reportlab.lib.rl_accel import fp_str

    assert type(fp_str).__name__ == "builtin_function_or_method"  # the C one, not _py_fp_str
