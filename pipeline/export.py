"""Stage ``files``: every output file of ``build/<name>/`` as bytes.

Pure: it returns ``{relative path: bytes}`` and the runner publishes the folder
atomically. The manifest lists every other file with its sha256 and size
(DESIGN §4), every printed part (file, role, colour, volume, bounding box,
``assembly_transform``, ``removal``) and the arrangement's numbers; the arrangement
stage's parts become ``parts/<part>.stl`` (binary, print pose) and its string path
``string-path.json``. Later stages add 3MF plates, the PDF sheet and the drive.
"""

from __future__ import annotations

import hashlib
import json

from pipeline import __version__
from pipeline.previews import curve_svg, diagram_svg, layout_svg, occlusion_svg, pull_svg, rods_svg


def files(knot, material, diagram, rods, curve, layout, arrangement, verify) -> dict:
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
    arrangement : Arrangement
    verify : Verification
        Its presence is the certificate: verify raises when a check fails.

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
    if arrangement.variant == "spool":
        from pipeline.previews_spool import spool_svg

        out["previews/spool.svg"] = spool_svg(arrangement.spool, layout, knot.title)
    else:
        from pipeline.geom.solid import binary_stl
        from pipeline.previews_arrangement import arrangement_svg

        out["previews/arrangement.svg"] = arrangement_svg(arrangement, knot.title)
        for part in arrangement.parts:
            out[f"parts/{part.name}.stl"] = binary_stl(part.vertices, part.triangles)
        out["string-path.json"] = string_path_bytes(arrangement)
    out["manifest.json"] = manifest_bytes(knot, material, diagram, rods, curve, layout, out, arrangement, verify)
    return out


def string_path_bytes(arrangement) -> bytes:
    """``string-path.json`` (DESIGN §4): the centreline from inlet to outlet, mm, 1e-4 mm."""
    doc = {"units": "mm", "strands": [{"id": sid, "points": [[round(float(v), 4) for v in p] for p in pts]}
                                      for sid, pts in arrangement.string_path]}
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode()


def _volume_bbox(vertices, triangles):
    import numpy as np

    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    return volume, [[round(float(x), 4) for x in v.min(axis=0)], [round(float(x), 4) for x in v.max(axis=0)]]


def _parts_manifest(arrangement) -> list:
    out = []
    for part in sorted(arrangement.parts, key=lambda p: p.name):
        volume, bbox = _volume_bbox(part.vertices, part.triangles)
        out.append({"name": part.name, "file": f"parts/{part.name}.stl", "role": part.role, "colour": part.colour,
                    "piece": part.piece, "volume_mm3": round(volume, 3), "bbox_mm": bbox,
                    "assembly_transform": [list(row) for row in part.assembly_transform],
                    "removal": {"order": part.removal_order, "moves": [list(m) for m in part.moves]}})
    return out


def _arrangement_manifest(arrangement, verify) -> dict:
    a = arrangement
    if a.variant == "spool":
        plan = a.spool
        return {"variant": "spool", "spool_diameter_mm": plan.spool_diameter_mm, "steps": len(plan.steps),
                "regrasps": plan.regrasps, "route_length_mm": round(plan.route_length_mm, 3),
                "min_spool_clearance_mm": round(plan.min_clearance_mm, 3) if plan.min_clearance_cell else None,
                "threading": [{"step": st.index, "strand": st.strand, "kind": st.kind, "text": st.text}
                              for st in plan.steps]}
    return {"variant": a.variant, "channel_mm": a.channel_mm, "block_mm": [round(x, 3) for x in a.block_mm],
            "heights_mm": a.heights, "bend_radius_mm": round(a.bend_radius_mm, 3), "slider": a.slider,
            "free_below_mm": round(a.free_below_mm, 3), "rods_straight_above_mm": round(a.rods_straight_above_mm, 3),
            "frame": a.frame, "channel": a.stats, "inlets": list(a.inlets),
            "hardware": {"clamp_bolts": [{"at_mm": [round(x, 3), round(y, 3)], "size": "M3"} for x, y, _ in a.bolts]},
            "tiles": [{"joint_x_mm": round(x, 3), "dovetails_y_mm": [round(y, 3) for y in ys]} for x, ys in a.tiles],
            "removal_steps": list(a.removal_notes),
            "verify": {"checks": len(verify.checks), "thinnest_wall_mm": verify.min_wall_mm,
                       "smallest_axis_gap_mm": verify.min_axis_gap_mm}}


def manifest_bytes(knot, material, diagram, rods, curve, layout, outputs: dict, arrangement, verify) -> bytes:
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
        "arrangement": _arrangement_manifest(arrangement, verify),
        "files": {rel: {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}
                  for rel, data in sorted(outputs.items())},
        "parts": _parts_manifest(arrangement),
    }
    return (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
