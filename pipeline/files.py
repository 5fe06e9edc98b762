"""Stage ``files``: every output file of ``build/<name>/`` as bytes.

Pure: it returns ``{relative path: bytes}`` and the runner publishes the folder
atomically. The encoded files come from the ``export`` stage (the very bytes verify
read back); this stage adds ``manifest.json``, which lists every other file with its
sha256 and size (DESIGN §4), every printed part (file, role, colour, volume and
bounding box measured on the STL bytes, ``assembly_transform``, ``removal``) and the
arrangement's numbers, the drive's, and from the ``sheet`` stage the assembly PDF, the
build README, the plates (parts, filament, time), every part's print settings and the
bought hardware.
"""

from __future__ import annotations

import hashlib
import json

from pipeline import __version__
from pipeline.artifacts import to_jsonable


def files(knot, material, diagram, rods, curve, layout, arrangement, drive, export, verify, sheet) -> dict:
    """Output files for one knot.

    Parameters
    ----------
    knot : KnotSpec
    material : Material (pipeline.params)
        ``string_diameter_mm`` goes to the manifest's top level.
    diagram : Diagram
    rods : RodSet
    curve : Curve
    layout : Layout
    arrangement : Arrangement
    drive : Drive
        Its parts join the manifest's ``parts`` and its numbers the ``drive`` entry.
    export : Encoded
        The encoded files (STL parts, string path, previews).
    verify : Verification
        Its presence is the certificate: verify raises when a check fails.
    sheet : Sheet
        The assembly PDF and README, and the parts, plates and hardware tables the
        manifest lists.

    Returns
    -------
    dict of str → bytes
    """
    out = dict(export.files)
    out.update(dict(sheet.files))
    out["manifest.json"] = manifest_bytes(knot, material, diagram, rods, curve, layout, out, arrangement, verify, drive,
                                          sheet, export)
    return out


def stl_volume_bbox(data: bytes):
    """(volume mm³, [[x, y, z] min, [x, y, z] max] mm) of binary STL bytes
    (:func:`pipeline.geom.volume.signed_volume_mm3`)."""
    import numpy as np

    from pipeline.geom.meshcheck import stl_corners
    from pipeline.geom.volume import signed_volume_mm3

    tri = stl_corners(data).astype(np.float64)  # (m, 3 corners, 3)
    volume = signed_volume_mm3(tri)
    pts = tri.reshape(-1, 3)
    return volume, [[round(float(x), 4) for x in pts.min(axis=0)], [round(float(x), 4) for x in pts.max(axis=0)]]


PRINT_KEYS = ("quantity", "material", "settings", "supports", "filament_g", "filament_m", "time_min")


def _parts_manifest(arrangement, outputs, drive=None, sheet=None, export=None) -> list:
    out = []
    extra = tuple(drive.parts) if drive is not None else ()
    extra += tuple(export.coupon) if export is not None else ()
    plates = dict(export.plates) if export is not None else {}
    printing = {p["name"]: p for p in sheet.parts} if sheet is not None else {}
    for part in sorted(tuple(arrangement.parts) + extra, key=lambda p: p.name):
        volume, bbox = stl_volume_bbox(outputs[f"parts/{part.name}.stl"])
        row = {"name": part.name, "file": f"parts/{part.name}.stl", "plate": plates.get(part.name),
               "role": part.role, "colour": part.colour,
               "piece": part.piece, "volume_mm3": round(volume, 3), "bbox_mm": bbox,
               "assembly_transform": [list(row) for row in part.assembly_transform],
               "removal": {"order": part.removal_order, "moves": [list(m) for m in part.moves]}}
        if part.name in printing:
            row["print"] = {k: printing[part.name][k] for k in PRINT_KEYS}
        out.append(row)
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
            "heights_mm": to_jsonable(a.heights), "bend_radius_mm": round(a.bend_radius_mm, 3),
            "slider": to_jsonable(a.slider),
            "free_below_mm": round(a.free_below_mm, 3), "rods_straight_above_mm": round(a.rods_straight_above_mm, 3),
            "frame": to_jsonable(a.frame), "channel": to_jsonable(a.stats), "inlets": list(a.inlets),
            "hardware": {"clamp_bolts": [{"at_mm": [round(x, 3), round(y, 3)], "size": "M3"} for x, y, _ in a.bolts]},
            "tiles": [{"joint_x_mm": round(x, 3), "dovetails_y_mm": [round(y, 3) for y in ys]} for x, ys in a.tiles]
            + [{"joint_y_mm": round(y, 3), "strip_x_mm": [round(x0, 3), round(x1, 3)],
                "dovetails_x_mm": [round(t, 3) for t in ts]} for x0, x1, y, ts in a.tiles_y],
            "removal_steps": list(a.removal_notes),
            "verify": {"checks": len(verify.checks), "thinnest_wall_mm": verify.min_wall_mm,
                       "smallest_axis_gap_mm": verify.min_axis_gap_mm}}


def _drive_manifest(drive) -> dict:
    """The drive's entry: mechanism, why, its numbers, the kinematic table, hardware."""
    out = {"mechanism": drive.mechanism, "candidates": [{"kind": k, "passed": ok, "note": n} for k, ok, n in drive.reasons],
           "notes": list(drive.notes)}
    mech = drive.mech
    if mech is None:
        return out
    out.update({
        "input_deg": mech.input_deg, "sense": "ccw" if mech.sense >= 0 else "cw",
        "shafts_mm": [[round(x, 3), round(y, 3)] for x, y in mech.shafts],
        "sliders": [{"slider": s.index, "rods": list(s.rods), "tight_mm": [round(v, 3) for v in s.tight],
                     "track_mm": round(s.stroke_mm, 3), "group": s.group, "shaft": s.shaft, "layer": s.layer,
                     "crank_mm": round(s.crank_mm, 3), "coupler_mm": round(s.coupler_mm, 3),
                     "arm_mm": round(s.arm_mm, 3), "finish_deg": round(s.finish_deg, 3)} for s in mech.sliders],
        "check": {k: v for k, v in drive.report.to_dict().items() if k != "failures"},
        "pull_length_mm": round(drive.pull_length_mm, 3),
        "motor_torque_nm": round(drive.torque_nm, 4),
        "pull_schedule": [[round(t, 3), round(length, 3)] for t, length in drive.schedule],
        "kinematics": {"columns": ["input_deg"] + [f"slider-{s.index}_mm" for s in mech.sliders],
                       "rows": [list(r) for r in drive.kinematics]},
        "rod_length_mm": {str(r): round(x, 3) for r, x in drive.rod_length_mm},
        "tiles": [{"plate": j[0], "joint": j[1], "at_mm": j[2], "dovetails_mm": list(j[3])} for j in drive.joints],
        "hardware": [{"item": i, "quantity": q, "spec": sp} for i, q, sp in drive.hardware]})
    return out


def manifest_bytes(knot, material, diagram, rods, curve, layout, outputs: dict, arrangement, verify,
                   drive=None, sheet=None, export=None) -> bytes:
    manifest = {
        "name": knot.name,
        "title": knot.title,
        "generator": f"knotfix {__version__}",
        "units": "mm",
        "string_diameter_mm": material.string_diameter_mm,
        "crossings": len(diagram.crossings),
        "cells": len(diagram.cells),
        "rods": {"scale": round(rods.scale, 6), "placed": len(rods.placed), "kept": len(rods.rods),
                 "doubled": [list(d) for d in rods.doubled], "shared": list(rods.shared),
                 "stationary": [r.id for r in rods.rods if r.stationary],
                 "rod_diameter_mm": 2 * rods.rod_radius_mm},
        "rope_length_mm": {"traced": [round(x, 3) for x in rods.traced_length_mm],
                           "taut": [round(x, 3) for x in curve.rope_length_mm]},
        "layout": {
            "arrangement": layout.variant, "channel_mm": layout.channel_mm, "fits_bed": layout.fits_bed,
            "loose_scale": round(layout.loose_scale, 4), "loose_length_mm": round(layout.loose_length_mm, 3),
            "tight_length_mm": round(layout.tight_length_mm, 3), "pull_length_mm": round(layout.pull_length_mm, 3),
            "deviation_mm": round(layout.deviation_mm, 3), "vertical_elements": layout.occlusion_elements,
            "forced_block_length_mm": round(layout.forced_block_length_mm, 3),
            "constraints": [{"from": a, "to": b, "target_mm": t, "achieved_mm": round(x, 3),
                             "error_pct": round(e, 3), "how": h} for a, b, t, x, e, h in layout.constraints],
            "stacking": layout.stacking,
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
        "parts": _parts_manifest(arrangement, outputs, drive, sheet, export),
    }
    if sheet is not None:
        manifest["plates"] = [dict(p) for p in sheet.plates]
        manifest["hardware"] = [{"item": i, "quantity": q, "spec": s, "for": u} for i, q, s, u in sheet.hardware]
        manifest["estimates"] = sheet.estimate_rule
    if drive is not None and (drive.mechanism != "none" or drive.reasons):
        manifest["drive"] = _drive_manifest(drive)
    return (json.dumps(_rounded(manifest), indent=2, sort_keys=True) + "\n").encode()


MANIFEST_DECIMALS = 6


def _rounded(value):
    """Every float of the manifest to ``MANIFEST_DECIMALS`` (many are rounded coarser at
    their source); a value's last bits are noise that must not reach the bytes."""
    if isinstance(value, float):
        return round(value, MANIFEST_DECIMALS) + 0.0
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_rounded(v) for v in value]
    return value
