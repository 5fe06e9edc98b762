"""Stage ``sheet``: what a print shop reads — the assembly sheet ``<knot>-assembly.pdf``, the
build folder's ``README.md``, and the tables the manifest shares with them (DESIGN §4).

It runs after ``verify``, on the bytes ``export`` encoded (the part pictures and print
figures are measured on the STL bytes; the previews go into the PDF as they were written).
The tables — parts with print settings and estimates, plates, bought hardware, numbered
steps — are computed once here, so the PDF, the README and ``manifest.json`` agree.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pipeline.artifacts import Sheet
from pipeline.sheet import bom

TEMPLATES = Path(__file__).resolve().parent.parent.parent / "templates"
DATA_FILES = ("templates/build_readme.md.j2", "pipeline/sheet/fonts/DejaVuSans.ttf",
              "pipeline/sheet/fonts/DejaVuSans-Bold.ttf")  # part of this stage's code version (pipeline.dag)


def sheet(knot, material, fixture, printing, printer, tolerance, diagram, layout, arrangement, drive, export,
          verify) -> Sheet:
    """The sheet's tables and files for one knot.

    Parameters
    ----------
    knot : KnotSpec
        Name, title and the strands' Gauss codes.
    material : Material (pipeline.params)
        ``string_diameter_mm``.
    fixture : Fixture (pipeline.params)
        The fits the fit-test coupon tries (:func:`pipeline.coupon.fit_instructions`).
    printing : Printing (pipeline.params)
        Print settings and the estimate's constants: ``filament``, ``layer_height_mm``,
        ``perimeters``, ``infill_percent``, ``filament_diameter_mm``, ``density_g_cm3``,
        ``speed_mm_s``, ``top_layers``, ``bottom_layers`` (:mod:`pipeline.sheet.bom`).
    printer : Printer (pipeline.params)
        ``nozzle_mm`` (line width of the estimate), ``bed_mm``.
    tolerance : Tolerance
        ``clearance_mm`` and ``min_wall_mm``, stated under fit and tolerances.
    diagram, layout, arrangement, drive : the stages' artifacts, drawn and described.
    export : Encoded
        The encoded files (previews, STLs, plates) and which plate holds each part.
    verify : Verification
        Its presence is the certificate (verify raises when a check fails).

    Returns
    -------
    Sheet
    """
    from pipeline import __version__

    files = dict(export.files)
    tables = _tables(knot, material, fixture, printing, printer, tolerance, layout, arrangement, drive, export,
                     verify)
    ctx = {"knot": knot, "diagram": diagram, "layout": layout, "arrangement": arrangement, "drive": drive,
           "sheet": tables, "generator": f"knotfix {__version__}",
           "previews": {k: v for k, v in files.items() if k.startswith("previews/")},
           "stl": {k: v for k, v in files.items() if k.endswith(".stl")}}
    out = {f"{knot.name}-assembly.pdf": _pdf(ctx), "README.md": _readme(knot, tables, files)}
    return dataclasses.replace(tables, files=tuple(sorted(out.items())))


def _tables(knot, material, fixture, printing, printer, tolerance, layout, arrangement, drive, export, verify):
    from pipeline.plates import plate_number
    from pipeline.sheet.steps import all_steps

    files, plate_of = dict(export.files), dict(export.plates)
    nozzle = float(printer.nozzle_mm)
    parts = []
    for part in sorted(tuple(arrangement.parts) + tuple(drive.parts) + tuple(export.coupon), key=lambda p: p.name):
        rel = f"parts/{part.name}.stl"
        fig = bom.mesh_figures(files[rel])
        est = bom.print_figures(fig, printing, nozzle)
        lo, hi = fig["bbox_mm"]
        parts.append({"name": part.name, "file": rel, "quantity": 1, "plate": plate_of.get(part.name),
                      "role": part.role, "colour": part.colour, "material": printing.filament,
                      "settings": bom.settings_text(printing, nozzle, est["supports"]),
                      "supports": est["supports"], "overhang_mm2": round(fig["overhang_mm2"], 1),
                      "volume_mm3": round(fig["volume_mm3"], 1),
                      "size_mm": [round(h - low, 2) for low, h in zip(lo, hi)],
                      "filament_g": round(est["filament_g"], 2), "filament_m": round(est["filament_m"], 3),
                      "time_min": round(est["time_min"], 1)})
    plates = []
    for file in sorted({p["plate"] for p in parts if p["plate"]}, key=lambda f: plate_number(knot.name, f)):
        on = [p for p in parts if p["plate"] == file]
        plates.append({"file": file, "parts": [p["name"] for p in on],
                       "filament_g": round(sum(p["filament_g"] for p in on), 1),
                       "filament_m": round(sum(p["filament_m"] for p in on), 2),
                       "time_min": round(sum(p["time_min"] for p in on), 0)})
    hardware = bom.hardware_list(arrangement, drive, layout, material)
    test = [p for p in parts if p["role"] == "fit-test"]
    coupon = ([p["name"] for p in test], sum(p["time_min"] for p in test)) if test else None
    steps = all_steps(knot, layout, arrangement, drive, material, [(p["file"], p["parts"]) for p in plates], coupon)
    return Sheet(files=(), parts=tuple(parts), plates=tuple(plates), hardware=hardware, steps=tuple(steps),
                 fit=tuple(_fit_text(fixture, tolerance, printer, material, arrangement, files)),
                 settings=bom.settings_text(printing, nozzle),
                 summary=tuple(_summary(knot, layout, arrangement, drive, parts, plates, verify)),
                 estimate_rule=bom.ESTIMATE_RULE)


def _fit_text(fixture, tolerance, printer, material, arrangement, files) -> list:
    out = [f"Sliding fits (rods in their holes, sliders in their tracks, dovetails, keys) have "
           f"{tolerance.clearance_mm:g} mm clearance (tolerance.clearance_mm); no wall is thinner than "
           f"{tolerance.min_wall_mm:g} mm (tolerance.min_wall_mm) for a {float(printer.nozzle_mm):g} mm nozzle."]
    if "parts/fit-coupon.stl" in files:
        from pipeline.coupon import fit_instructions

        channel = 0.0 if arrangement.variant == "spool" else arrangement.channel_mm
        out += list(fit_instructions(fixture, tolerance, channel, float(material.string_diameter_mm), printer))
    return out


def _summary(knot, layout, arrangement, drive, parts, plates, verify) -> list:
    a = arrangement
    fixture = ("a threading plan (no arrangement fixture printed)" if a.variant == "spool" else
               f"{a.variant} arrangement fixture, block {' × '.join(f'{v:.1f}' for v in a.block_mm)} mm")
    drive_text = {"none": "none (the string's ends are pulled)"}.get(drive.mechanism, drive.mechanism)
    grams = sum(p["filament_g"] for p in parts)
    minutes = sum(p["time_min"] for p in plates)
    return [("knot", f"{knot.title} ({knot.name})"), ("arrangement", fixture),
            ("tightening", drive_text),
            ("string", f"{layout.loose_length_mm:.0f} mm loose, {layout.tight_length_mm:.0f} mm tight, "
                       f"{layout.pull_length_mm:.0f} mm pulled in"),
            ("printed parts", f"{len(parts)} on {len(plates)} plate{'s' if len(plates) != 1 else ''}, "
                              f"{grams:.0f} g of filament, about {minutes / 60:.1f} h (estimate)"
             if parts else "nothing to print"),
            ("verified", f"{len(verify.checks)} checks on the written bytes passed")]


def _pdf(ctx) -> bytes:
    from pipeline.sheet import pdf
    from pipeline.sheet.story import story

    pdf.register_fonts()
    return pdf.document(ctx["knot"].title, ctx["generator"], story(ctx))


def _readme(knot, tables, files) -> bytes:
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False,
                             keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True)
    text = env.get_template("build_readme.md.j2").render(
        knot=knot, sheet=tables, pdf=f"{knot.name}-assembly.pdf", previews=sorted(k for k in files
                                                                                 if k.startswith("previews/")))
    return text.encode()
