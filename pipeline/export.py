"""Stage ``files``: every output file of ``build/<name>/`` as bytes.

Pure: it returns ``{relative path: bytes}`` and the runner publishes the folder
atomically. The manifest lists every other file with its sha256 and size
(DESIGN §4). Later stages add STLs, 3MF plates, the PDF sheet and their previews.
"""

from __future__ import annotations

import hashlib
import json

from pipeline import __version__
from pipeline.previews import curve_svg, diagram_svg, layout_svg, occlusion_svg, pull_svg, rods_svg


def files(knot, material, diagram, rods, curve, layout) -> dict:
    """Output files for one knot.

    Parameters
    ----------
    knot : KnotSpec
    material : dict
        ``string_diameter_mm`` goes to the manifest's top level.
    diagram : Diagram
    rods : RodSet
    curve : Curve
    layout : Layout

    Returns
    -------
    dict of str → bytes
    """
    out = {"previews/diagram.svg": diagram_svg(diagram, knot.title),
           "previews/rods.svg": rods_svg(rods, diagram, knot.title),
           "previews/curve.svg": curve_svg(curve, rods, knot.title),
           "previews/layout.svg": layout_svg(layout, knot.title),
           "previews/pull.svg": pull_svg(layout, knot.title),
           "previews/occlusion.svg": occlusion_svg(layout, knot.title)}
    out["manifest.json"] = manifest_bytes(knot, material, diagram, rods, curve, layout, out)
    return out


def manifest_bytes(knot, material, diagram, rods, curve, layout, outputs: dict) -> bytes:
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
        "layout": {
            "arrangement": layout.arrangement, "channel_mm": layout.channel_mm, "fits_bed": layout.fits_bed,
            "loose_scale": round(layout.loose_scale, 4), "loose_length_mm": round(layout.loose_length_mm, 3),
            "tight_length_mm": round(layout.tight_length_mm, 3), "pull_length_mm": round(layout.pull_length_mm, 3),
            "deviation_mm": round(layout.deviation_mm, 3), "vertical_elements": layout.occlusion_elements,
            "forced_block_length_mm": round(layout.forced_block_length_mm, 3),
            "constraints": [{"from": a, "to": b, "target_mm": t, "achieved_mm": round(x, 3),
                             "error_pct": round(e, 3), "how": h} for a, b, t, x, e, h in layout.constraints],
            "groups": [{"finish_t": round(t, 6), "rods": list(m)} for t, m in layout.groups],
            "order": layout.order_note,
            "low_tension_rods": list(layout.low_tension_rods),
            "backoffs": [{"rod": i, "track_kept": round(k, 4)} for i, k in layout.backoffs],
            "backoff_loss_mm": round(layout.backoff_loss_mm, 3),
            "slot_conflicts": [{"rods": [a, b], "distance_mm": round(d, 3)} for a, b, d in layout.slot_conflicts],
            "shared_sliders": [list(g) for g in layout.shared_sliders],
            "candidates": [{"variant": v, "channel_mm": c, "fits_bed": f, "note": n}
                           for v, c, _, f, n in layout.candidates],
        },
        "files": {rel: {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}
                  for rel, data in sorted(outputs.items())},
        "parts": [],
    }
    return (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
