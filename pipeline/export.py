"""Stage ``files``: every output file of ``build/<name>/`` as bytes.

Pure: it returns ``{relative path: bytes}`` and the runner publishes the folder
atomically. The manifest lists every other file with its sha256 and size
(DESIGN §4). Later stages add STLs, 3MF plates, the PDF sheet and their previews.
"""

from __future__ import annotations

import hashlib
import json

from pipeline import __version__
from pipeline.previews import curve_svg, diagram_svg, rods_svg


def files(knot, material, diagram, rods, curve) -> dict:
    """Output files for one knot.

    Parameters
    ----------
    knot : KnotSpec
    material : dict
        ``string_diameter_mm`` goes to the manifest's top level.
    diagram : Diagram
    rods : RodSet
    curve : Curve

    Returns
    -------
    dict of str → bytes
    """
    out = {"previews/diagram.svg": diagram_svg(diagram, knot.title),
           "previews/rods.svg": rods_svg(rods, diagram, knot.title),
           "previews/curve.svg": curve_svg(curve, rods, knot.title)}
    out["manifest.json"] = manifest_bytes(knot, material, diagram, rods, curve, out)
    return out


def manifest_bytes(knot, material, diagram, rods, curve, outputs: dict) -> bytes:
    manifest = {
        "name": knot.name,
        "title": knot.title,
        "generator": f"knotfix {__version__}",
        "units": "mm",
        "string_diameter_mm": material["string_diameter_mm"],
        "crossings": len(diagram.crossings),
        "cells": len(diagram.cells),
        "rods": {"scale": round(rods.scale, 6), "placed": len(rods.placed), "kept": len(rods.rods),
                 "doubled": [list(d) for d in rods.doubled], "shared": list(rods.shared),
                 "stationary": [r.id for r in rods.rods if r.stationary],
                 "rod_diameter_mm": 2 * rods.rod_radius_mm},
        "rope_length_mm": {"traced": [round(x, 3) for x in rods.traced_length_mm],
                           "taut": [round(x, 3) for x in curve.rope_length_mm]},
        "files": {rel: {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}
                  for rel, data in sorted(outputs.items())},
        "parts": [],
    }
    return (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
