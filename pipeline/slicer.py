"""``make slice``: print time and filament of every build plate, from PrusaSlicer (issue #14).

The build never needs a slicer and its bytes never depend on one: this module runs
after a build, on ``build/<knot>/*.3mf``, and writes ``build/<knot>/slicer-report.json``,
which lies outside the manifest and the goldens. Each plate is sliced by Debian's
headless ``prusa-slicer`` with the knot's ``printing`` settings (:func:`print_settings`; plus its
nozzle and bed, ``printer.nozzle_mm`` and ``printer.bed_mm``), keeping our arrangement
on the bed (``--dont-arrange``). The figures are read from the comments PrusaSlicer
writes at the end of the G-code::

    ; filament used [mm] = 36071.76
    ; filament used [g] = 107.59
    ; estimated printing time (normal mode) = 6h 46m 19s

and the settings stated in the report are read back from the G-code's own config block
(``; layer_height = 0.2`` …), so the report says what the slicer applied, not what we
hoped it would. The JSON has sorted keys and no dates or run times, so slicing the same
plates with the same slicer gives the same bytes.

Use: ``python -m pipeline.slicer overhand figure-eight`` (or ``--all-built``), or
``knotfix slice NAME...``. Exit status 2 when the slicer is missing, a knot is not
built, or a plate fails to slice.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pipeline.errors import EXIT_USER_ERROR, KnotError

REPORT_NAME = "slicer-report.json"
SLICE_TIMEOUT_S = 1800
def print_settings(printing: dict) -> dict:
    """PrusaSlicer's options for the knot's ``printing`` group (knots/defaults.yaml: 0.2 mm
    layers, three perimeters — 3 × 0.45 mm lines ≥ the 1.2 mm least wall — 20 % infill,
    5 top and 4 bottom solid layers, PLA of 1.75 mm at 1.24 g/cm³, so PrusaSlicer reports
    grams at all), the same settings the sheet's estimates assume; no supports (the parts
    are designed to print without)."""
    layer = f"{float(printing.layer_height_mm):g}"
    return {"layer-height": layer, "first-layer-height": layer, "perimeters": str(int(printing.perimeters)),
            "fill-density": f"{float(printing.infill_percent):g}%",
            "top-solid-layers": str(int(printing.top_layers)),
            "bottom-solid-layers": str(int(printing.bottom_layers)), "filament-type": str(printing.filament),
            "filament-diameter": f"{float(printing.filament_diameter_mm):g}",
            "filament-density": f"{float(printing.density_g_cm3):g}"}
# The config keys (as the G-code's config block names them) stated in the report.
STATED = {"layer_height": ("layer_height_mm", float), "first_layer_height": ("first_layer_height_mm", float),
          "perimeters": ("perimeters", int), "fill_density": ("infill", str), "fill_pattern": ("infill_pattern", str),
          "top_solid_layers": ("top_solid_layers", int), "bottom_solid_layers": ("bottom_solid_layers", int),
          "support_material": ("supports", lambda v: v.strip() == "1"), "nozzle_diameter": ("nozzle_mm", float),
          "bed_shape": ("bed_shape", str), "filament_type": ("filament_type", str),
          "filament_diameter": ("filament_diameter_mm", float), "filament_density": ("filament_density_g_cm3", float)}
_COMMENT = re.compile(r"^;\s*([^=\n]+?)\s*=\s*(.*?)\s*$")
_DURATION = re.compile(r"(?:(\d+)d\s*)?(?:(\d+)h\s*)?(?:(\d+)m\s*)?(?:(\d+)s)?$")


def bed_shape(bed_mm) -> str:
    """PrusaSlicer's ``--bed-shape`` for a rectangular bed (x, y[, z]) mm: its corners
    from the origin, counter-clockwise (``0x0,250x0,250x210,0x210``)."""
    x, y = float(bed_mm[0]), float(bed_mm[1])
    return f"0x0,{x:g}x0,{x:g}x{y:g},0x{y:g}"


def slicer_command(slicer: str, plate: Path, gcode: Path, printer: dict, printing: dict) -> list:
    """The ``prusa-slicer`` argument list that slices ``plate`` into ``gcode`` with
    :func:`print_settings`, the knot's bed and nozzle, supports off, our arrangement kept."""
    args = [slicer, "--export-gcode", "--dont-arrange", "--bed-shape", bed_shape(printer.bed_mm),
            "--nozzle-diameter", f"{float(printer.nozzle_mm):g}"]
    for key, value in print_settings(printing).items():
        args += [f"--{key}", value]
    return args + [str(plate), "--output", str(gcode)]


def duration_s(text: str) -> int:
    """Seconds of a PrusaSlicer duration such as ``6h 46m 19s`` or ``1d 2h 3m 4s``.

    Raises ValueError on text that is not one."""
    m = _DURATION.match(text.strip())
    if not text.strip() or m is None or not any(m.groups()):
        raise ValueError(f"not a PrusaSlicer duration: {text!r}")
    d, h, mi, s = (int(g) if g else 0 for g in m.groups())
    return ((d * 24 + h) * 60 + mi) * 60 + s


def gcode_comments(text: str) -> dict:
    """Every ``; key = value`` comment line of G-code text (the last one wins), both the
    end-of-print figures and the config block; other lines are skipped."""
    out = {}
    for line in text.splitlines():
        if line.startswith(";"):
            m = _COMMENT.match(line)
            if m:
                out[m.group(1)] = m.group(2)
    return out


def plate_figures(text: str) -> dict:
    """The report's entry for one plate from its G-code text: print time (the text and
    seconds), filament (mm, cm³, g) and the settings PrusaSlicer applied (:data:`STATED`).

    Raises ValueError when the G-code lacks the estimate (a slice that did not finish)."""
    c = gcode_comments(text)
    time_key = next((k for k in c if k.startswith("estimated printing time (normal mode)")), None)
    if time_key is None or "filament used [mm]" not in c:
        raise ValueError("the G-code has no print-time or filament estimate")
    grams = c.get("filament used [g]", c.get("total filament used [g]"))
    out = {"print_time": c[time_key], "print_time_s": duration_s(c[time_key]),
           "filament_mm": _number(c["filament used [mm]"]),
           "filament_cm3": _number(c["filament used [cm3]"]) if "filament used [cm3]" in c else None,
           "filament_g": _number(grams) if grams is not None else None}
    out["settings"] = {name: convert(c[key]) for key, (name, convert) in STATED.items() if key in c}
    return out


def _number(text: str) -> float:
    """A figure of a comment: the first of several extruders' comma-separated values."""
    return round(float(text.split(",")[0]), 3)


def slice_plate(slicer: str, plate: Path, printer: dict, printing: dict, work: Path) -> dict:
    """Slice one 3MF plate (:func:`slicer_command`) and read its figures; the G-code is
    written in ``work`` and deleted. Raises KnotError when the slicer fails."""
    gcode = work / (plate.stem + ".gcode")
    run = subprocess.run(slicer_command(slicer, plate, gcode, printer, printing), capture_output=True, text=True,
                         timeout=SLICE_TIMEOUT_S)
    if run.returncode != 0 or not gcode.exists():
        tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
        raise KnotError(f"prusa-slicer could not slice {plate}: {' / '.join(tail) or 'no output'}",
                        fix="check the plate opens in PrusaSlicer; report this knot")
    try:
        return plate_figures(gcode.read_text(errors="replace"))
    except ValueError as exc:
        raise KnotError(f"prusa-slicer's G-code of {plate}: {exc}", fix="report this knot") from None
    finally:
        gcode.unlink(missing_ok=True)


def slicer_report(knot_dir: Path, printer: dict, printing: dict, slicer: str, log=None) -> bytes:
    """``slicer-report.json`` of one built knot folder: every ``*.3mf`` plate sliced
    (:func:`slice_plate`), with totals. Sorted keys, no dates: deterministic."""
    plates = sorted(knot_dir.glob("*.3mf"))
    if not plates:
        raise KnotError(f"{knot_dir} has no 3MF plates", fix="build it first: make build/<knot> "
                        "(a knot whose plan prints nothing has nothing to slice)")
    entries = []
    with tempfile.TemporaryDirectory(prefix="knotfix-slice-") as work:
        for plate in plates:
            start = time.perf_counter()
            entry = slice_plate(slicer, plate, printer, printing, Path(work))
            if log:
                log(f"[{knot_dir.name}] {plate.name}: {entry['print_time']}, {entry['filament_mm']:.0f} mm "
                    f"({time.perf_counter() - start:.1f} s to slice)")
            entries.append({"file": plate.name, **entry})
    total = {"print_time_s": sum(e["print_time_s"] for e in entries),
             "filament_mm": round(sum(e["filament_mm"] for e in entries), 3),
             "filament_g": (round(sum(e["filament_g"] for e in entries), 3)
                            if all(e["filament_g"] is not None for e in entries) else None)}
    doc = {"knot": knot_dir.name, "slicer": slicer_version(slicer), "units": "mm, g, s",
           "note": "estimates from the slicer's G-code comments; not part of the manifest or the goldens",
           "plates": entries, "total": total}
    return (json.dumps(doc, sort_keys=True, indent=2) + "\n").encode()


def slicer_version(slicer: str) -> str:
    """The slicer's name and version (``PrusaSlicer-2.5.0+UNKNOWN``), from its help text."""
    run = subprocess.run([slicer, "--help"], capture_output=True, text=True, timeout=120)
    for line in (run.stdout + run.stderr).splitlines():
        if line.startswith("PrusaSlicer"):
            return line.split(" based on")[0].strip()
    return "PrusaSlicer (version unknown)"


def find_slicer() -> str:
    """The ``prusa-slicer`` executable (``$PRUSA_SLICER``, else on PATH); KnotError if none."""
    found = os.environ.get("PRUSA_SLICER") or shutil.which("prusa-slicer")
    if not found:
        raise KnotError("prusa-slicer is not installed; print times and filament come from it",
                        fix="apt-get install prusa-slicer (Debian), or set PRUSA_SLICER to its path; "
                            "the build itself needs no slicer")
    return found


def built_knots(build_dir: Path) -> list:
    """The knot folders under ``build_dir`` that hold 3MF plates, by name."""
    return sorted(p.name for p in Path(build_dir).iterdir() if p.is_dir() and any(p.glob("*.3mf")))


def main(argv=None) -> int:
    """``python -m pipeline.slicer NAME... | --all-built [--build-dir build] [--knots-dir knots]``."""
    import argparse

    from pipeline.loader import load_knot

    p = argparse.ArgumentParser(prog="python -m pipeline.slicer", description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="*", metavar="NAME", help="built knots (build/<name>/)")
    p.add_argument("--all-built", action="store_true", help="every knot folder in the build dir with plates")
    p.add_argument("--build-dir", default="build")
    p.add_argument("--knots-dir", default="knots")
    args = p.parse_args(argv)
    try:
        names = built_knots(Path(args.build_dir)) if args.all_built and Path(args.build_dir).is_dir() else []
        names = sorted(set(names) | set(args.names))
        if not names:
            raise KnotError("no built knot to slice", fix="build one first (make build/overhand), or name it")
        slicer = find_slicer()
        for name in names:
            knot_dir = Path(args.build_dir) / name
            if not knot_dir.is_dir():
                raise KnotError(f"{knot_dir} does not exist", fix=f"build it first: make build/{name}")
            spec = load_knot(name, args.knots_dir)
            data = slicer_report(knot_dir, spec.printer, spec.printing, slicer, log=lambda s: print(s, file=sys.stderr))
            _write_atomic(knot_dir / REPORT_NAME, data)
            print(f"[{name}] wrote {knot_dir / REPORT_NAME}", file=sys.stderr)
    except KnotError as exc:
        print(exc.render(), file=sys.stderr)
        return EXIT_USER_ERROR
    return 0


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


if __name__ == "__main__":
    raise SystemExit(main())
