"""Verify's checks of the drive (DESIGN §5 "The drive works"), on the bytes as written:
the kinematic certificate re-run from the mechanism's numbers, the rope never
lengthening along the recorded schedule, and every drive part's STL read back.

Takes the :class:`~pipeline.artifacts.Drive` (``mech``, ``stack``, ``stationary``,
``fixed``, ``schedule``: (θ degrees, rope length mm) rows, ``parts``, ``report``), the
export's bytes, the printer (``bed_mm``) and the tolerance; gives check rows
(:mod:`pipeline.verify.measure`).

The certificate itself is the one the drive stage chooses a mechanism by: the motion
model's (:func:`pipeline.geom.mechanism.check.kinematic_report`,
:func:`pipeline.geom.mechanism.tilted.report`), run again here on what is written.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.mechanism.check import END_MM, kinematic_report
from pipeline.geom.mechanism.synthesis import PRESSURE_LIMIT_DEG
from pipeline.verify.measure import Checks


def verify_drive(drive, export, printer, tolerance) -> list:
    """Verify's checks of the drive (DESIGN §5): the kinematic certificate re-run from the
    mechanism's numbers, the rope never lengthening along the recorded schedule, and
    every drive part's STL read back as a slicer reads it — closed, one volume, flat on
    the bed, inside it. Returns (name, value, limit, unit) rows; raises KnotError on the
    first failure (a drive that fails is no candidate to retry: the build stops)."""
    from pipeline.errors import KnotError
    from pipeline.geom import meshcheck as mc

    def fail(what):
        raise KnotError(f"the {drive.mechanism} drive fails verify: {what}", where="fixture.drive",
                        fix="try another fixture.drive, or report this knot")

    checks = Checks(fail)
    need = checks.record
    bed = sorted(float(b) for b in printer.bed_mm[:2]) + [float(printer.bed_mm[2])]
    if drive.mechanism == "tilted":
        from pipeline.geom.mechanism.tilted import MAX_LEAN_DEG, report as tilted_report

        report = tilted_report(drive.mech, drive.stack, drive.fixed)
        limit = MAX_LEAN_DEG
    else:
        report = kinematic_report(drive.mech, drive.stack, dict(drive.stationary), fixed=drive.fixed, bed=bed[:2])
        limit = PRESSURE_LIMIT_DEG
    if report["failures"]:
        fail(report["failures"][0])
    need("drive: largest end error", report["end_error_mm"], END_MM, "mm", report["end_error_mm"] <= END_MM)
    need("drive: worst pressure angle (tilted: steepest lean)", report["pressure_deg"], limit, "°",
         report["pressure_deg"] <= limit + 1e-9)
    need("drive: least clearance between moving parts", report["clearance_mm"], drive.stack.clearance, "mm",
         report["clearance_mm"] >= drive.stack.clearance)
    if drive.report.seat_drop_clearance_mm is not None:  # the six-piece block's bottom halves drop clear of the plate's parts
        gap = drive.report.seat_drop_clearance_mm
        need("six-piece seat: bottom halves above the carriages after their drop", gap, drive.stack.clearance, "mm",
             gap >= drive.stack.clearance - 1e-9)
    lengths = [length for _, length in drive.schedule]
    growth = max((b - a for a, b in zip(lengths, lengths[1:])), default=0.0)
    need("drive: largest rope lengthening along the schedule", growth, 1e-6, "mm", growth <= 1e-6)
    for part in drive.parts:
        data = export.file(f"parts/{part.name}.stl")
        v, t, dropped = mc.read_binary_stl(data, with_dropped=True)
        m = mc.mesh_report(v, t, dropped=dropped)
        bad = m.open_edges + m.nonmanifold_edges + m.misoriented_edges + m.degenerate_triangles + m.dropped_triangles
        need(f"{part.name}: bad edges or triangles", bad, 0, "", bad == 0)
        need(f"{part.name}: pieces in the mesh", m.components, 1, "volumes", m.components == 1)
        need(f"{part.name}: volume", m.volume_mm3, 0.0, "mm³", m.volume_mm3 > 0)
        vv = np.asarray(v, dtype=np.float64)
        lo, hi = vv.min(axis=0), vv.max(axis=0)
        size = sorted((hi - lo)[:2].tolist()) + [float(hi[2] - lo[2])]
        need(f"{part.name}: lowest point", lo[2], 0.0, "mm", abs(lo[2]) < 1e-4)
        over = max(a - b for a, b in zip(size, bed))
        need(f"{part.name}: footprint over the bed", over, 0.0, "mm", over <= 1e-6)
    return checks.rows
