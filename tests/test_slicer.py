"""``make slice`` (pipeline.slicer): the G-code comment parser on a fixed sample, the
command it runs, the missing-slicer message, and one real slice of the smallest plate."""

from __future__ import annotations

import dataclasses
import json
import shutil

import pytest

from pipeline import slicer as sl
from pipeline.params import Printer

# The end of a PrusaSlicer 2.5 G-code file, as it writes it (figures, then the config block).
SAMPLE = """\
G1 X24.161 Y138.481 F7800
M84     ; disable motors
; filament used [mm] = 36071.76
; filament used [cm3] = 86.76
; filament used [g] = 107.58
; filament cost = 0.00
; total filament used [g] = 107.58
; estimated printing time (normal mode) = 1d 6h 46m 19s

; prusaslicer_config = begin
; bed_shape = 0x0,250x0,250x210,0x210
; fill_density = 20%
; layer_height = 0.2
; nozzle_diameter = 0.4
; perimeters = 3
; support_material = 0
; prusaslicer_config = end
"""


def test_parser_reads_time_filament_and_the_applied_settings_from_a_fixed_sample():
    got = sl.plate_figures(SAMPLE)
    assert got["print_time"] == "1d 6h 46m 19s"
    assert got["print_time_s"] == ((24 + 6) * 60 + 46) * 60 + 19
    assert (got["filament_mm"], got["filament_cm3"], got["filament_g"]) == (36071.76, 86.76, 107.58)
    assert got["settings"] == {"bed_shape": "0x0,250x0,250x210,0x210", "infill": "20%", "layer_height_mm": 0.2,
                               "nozzle_mm": 0.4, "perimeters": 3, "supports": False}


def test_durations_and_a_slice_without_an_estimate():
    assert [sl.duration_s(t) for t in ("19s", "3m 0s", "2h 0m 5s", "1d 0h 0m 0s")] == [19, 180, 7205, 86400]
    for bad in ("", "soon", "5 minutes"):
        with pytest.raises(ValueError):
            sl.duration_s(bad)
    with pytest.raises(ValueError, match="no print-time"):
        sl.plate_figures("; layer_height = 0.2\n")


def test_the_command_takes_the_knots_bed_and_nozzle_and_keeps_our_arrangement(tmp_path):
    from pipeline.loader import load_knot

    printing = dataclasses.replace(load_knot("overhand").printing, layer_height_mm=0.15, infill_percent=35.0)
    cmd = sl.slicer_command("prusa-slicer", tmp_path / "k.3mf", tmp_path / "k.gcode",
                            Printer(bed_mm=(300, 200.5, 200), nozzle_mm=0.6), printing)
    assert cmd[cmd.index("--bed-shape") + 1] == "0x0,300x0,300x200.5,0x200.5"
    assert cmd[cmd.index("--nozzle-diameter") + 1] == "0.6"
    assert "--dont-arrange" in cmd and cmd[cmd.index("--layer-height") + 1] == "0.15"  # the knot's printing group
    assert cmd[cmd.index("--fill-density") + 1] == "35%" and cmd[cmd.index("--perimeters") + 1] == "3"


def test_a_missing_slicer_is_a_clear_message_and_exit_2(tmp_path, monkeypatch, capsys):
    (tmp_path / "build" / "k").mkdir(parents=True)
    monkeypatch.setenv("PRUSA_SLICER", "")
    monkeypatch.setenv("PATH", str(tmp_path))  # no prusa-slicer on it
    assert sl.main(["k", "--build-dir", str(tmp_path / "build")]) == 2
    err = capsys.readouterr().err
    assert "prusa-slicer is not installed" in err and "fix:" in err


def test_nothing_built_is_exit_2(tmp_path, capsys):
    assert sl.main(["--all-built", "--build-dir", str(tmp_path)]) == 2
    assert "no built knot" in capsys.readouterr().err


SLICER = shutil.which("prusa-slicer")


@pytest.mark.slow
@pytest.mark.skipif(SLICER is None, reason="prusa-slicer is not installed (.ci/run installs it; the build needs none)")
def test_slicing_the_overhand_plate_reports_time_filament_and_settings(tmp_path):
    """One real slice, of the smallest library plate (the overhand's; about 20 s)."""
    from conftest import build_in

    out = build_in(tmp_path, "overhand")
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert sl.main(["overhand", "--build-dir", str(tmp_path / "build"), "--knots-dir", str(tmp_path / "knots")]) == 0
    data = (out / sl.REPORT_NAME).read_bytes()
    doc = json.loads(data)
    assert data == (json.dumps(doc, sort_keys=True, indent=2) + "\n").encode()  # sorted keys, as written
    assert [p["file"] for p in doc["plates"]] == sorted(p.name for p in out.glob("*.3mf"))
    for plate in doc["plates"]:
        assert plate["print_time_s"] > 60 and plate["filament_mm"] > 100 and plate["filament_g"] > 1
        s = plate["settings"]
        assert s["layer_height_mm"] == 0.2 and s["supports"] is False and s["nozzle_mm"] == 0.4
        assert s["bed_shape"] == "0x0,250x0,250x210,0x210"  # printer.bed_mm of the defaults
    assert doc["total"]["print_time_s"] == sum(p["print_time_s"] for p in doc["plates"])
    # the report is beside the build, not in it: the manifest does not list it and no file changed
    manifest = json.loads((out / "manifest.json").read_text())
    assert sl.REPORT_NAME not in json.dumps(manifest)
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != sl.REPORT_NAME} == before
