"""Verify's **printable** checks (DESIGN §5), on each part's STL bytes as written: the
mesh (the fit-test coupon's too, :func:`coupon_checks`) is closed and consistently
oriented (every directed edge once, its reverse once), one connected volume, positive
volume, resting flat (a face on z = 0) and inside the print bed; no two triangles
intersect; walls between opposing faces are at least the minimum, measured exactly
between every pair of nearly opposed faces
(:func:`pipeline.geom.meshcheck.min_wall_thickness`).

Takes the bytes (``export.file("parts/<name>.stl")``), the minimum wall (mm) and the
printer (``bed_mm``: x, y, z in mm); gives check rows (:mod:`pipeline.verify.measure`)
and the meshes read back.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.grid import snap_float
from pipeline.verify.measure import Checks

WALL_REACH = 2.5  # walls are measured exactly up to this many minimum walls thick
# Walls are planned from true circles and cut around polygons on the grid: a rod hole's
# 128-gon and its snapped corners reach ≤ 3 µm past the circle. The gate allows 5 µm.
WALL_GRACE_MM = 0.005


def printable_parts(arr, export, wall, printer, checks) -> dict:
    """The printable checks of every part of ``arr`` (:func:`printable`) on its bytes in
    ``export``, recorded in ``checks`` (:class:`~pipeline.verify.measure.Checks`).
    Returns part name → the mesh read back as a solid, moved by its
    ``assembly_transform`` into the assembly frame (mm)."""
    from pipeline.geom import solid as so

    placed = {}
    for part in arr.parts:
        vertices, triangles = printable(part.name, export.file(f"parts/{part.name}.stl"), wall, printer,
                                        checks.record, checks.fail, part.assembly_transform)
        placed[part.name] = so.apply(so.from_arrays(vertices, triangles), np.asarray(part.assembly_transform))
    return placed


def printable(name, data, wall, printer, record, fail, assembly_transform=None):
    """The printable checks of one part's STL bytes read back (module docstring): closed,
    consistently oriented, no degenerate triangles or fins, one volume, positive volume,
    no self-intersections, resting flat on the bed and inside it, and no wall thinner
    than ``wall`` mm (exact, :func:`pipeline.geom.meshcheck.min_wall_thickness`; a thin
    wall is reported in the assembly frame when ``assembly_transform`` is given, else
    in print pose). ``record(name, value, limit, unit, ok)`` keeps each row and
    ``fail(what)`` raises. Returns the mesh read back: (vertices, triangles)."""
    from pipeline.geom import meshcheck as mc, selfcross

    bed = sorted(float(b) for b in printer.bed_mm[:2]) + [float(printer.bed_mm[2])]
    vertices, triangles, dropped = mc.read_binary_stl(data, with_dropped=True)
    mesh = mc.mesh_report(vertices, triangles, dropped=dropped)
    bad_edges = mesh.open_edges + mesh.nonmanifold_edges + mesh.misoriented_edges
    record(f"{name}: open, non-manifold or misoriented edges", bad_edges, 0, "edges", bad_edges == 0)
    flat_tris = mesh.degenerate_triangles + mesh.dropped_triangles
    record(f"{name}: degenerate triangles", flat_tris, 0, "triangles", flat_tris == 0)
    record(f"{name}: zero-volume fins", mesh.fins, 0, "fins", mesh.fins == 0)
    record(f"{name}: pieces in the mesh", mesh.components, 1, "volumes", mesh.components == 1)
    record(f"{name}: volume", mesh.volume_mm3, 0.0, "mm³", mesh.volume_mm3 > 0)
    crossing = len(selfcross.self_intersections(vertices, triangles, limit=100))
    record(f"{name}: self-intersecting triangle pairs", crossing, 0, "pairs", crossing == 0)
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    size = sorted((hi - lo)[:2].tolist()) + [float(hi[2] - lo[2])]
    record(f"{name}: lowest point", float(lo[2]), 0.0, "mm", abs(lo[2]) < 1e-4)
    record(f"{name}: footprint over the bed", max(size[0] - bed[0], size[1] - bed[1], size[2] - bed[2]),
           0.0, "mm", all(a <= b + 1e-6 for a, b in zip(size, bed)))
    flat = _area_on_bed(v, triangles)
    record(f"{name}: area resting on the bed", flat, 1.0, "mm²", flat >= 1.0)
    # the thinnest wall, exact: between every pair of nearly opposed faces that share
    # no vertex (pipeline.geom.meshcheck.min_wall_thickness)
    exact = mc.min_wall_thickness(vertices, triangles, wall, search_factor=WALL_REACH, blades=False)
    thin = min(exact.thickness_mm, WALL_REACH * wall)
    if thin < wall - WALL_GRACE_MM:
        frame, xyz = "in print pose", np.asarray(exact.at, dtype=np.float64)
        if assembly_transform is not None:
            frame, xyz = "in the assembly frame", (np.asarray(assembly_transform) @ np.append(xyz, 1.0))[:3]
        fail(f"{name}: a wall {thin:.3f} mm thin (minimum {wall:g} mm) at ({_mm1(xyz[0])}, {_mm1(xyz[1])}, "
             f"{_mm1(xyz[2])}) mm {frame}")
    record(f"{name}: thinnest wall", thin, wall - WALL_GRACE_MM, "mm", True)
    return vertices, triangles


def coupon_checks(export, tolerance, printer) -> list:
    """Verify's printable checks (:func:`printable`) of the fit-test coupon's parts
    (``export.coupon``, :mod:`pipeline.coupon`), on their STL bytes. Returns (name,
    value, limit, unit) rows; raises KnotError on the first failure (the coupon does not
    depend on the candidate, so no other candidate would do better)."""
    from pipeline.errors import KnotError

    def fail(what):
        raise KnotError(f"the fit-test coupon fails verify: {what}", where="tolerance",
                        fix="check tolerance.clearance_mm and min_wall_mm, or report this knot")

    checks = Checks(fail)
    for part in getattr(export, "coupon", ()):
        printable(part.name, export.file(f"parts/{part.name}.stl"), tolerance.min_wall_mm, printer, checks.record,
                  checks.fail)
    return checks.rows


def _area_on_bed(v, tris) -> float:
    t = np.asarray(tris, dtype=np.int64)
    on = np.all(np.abs(v[t][:, :, 2]) < 1e-4, axis=1)
    a, b, c = v[t[on, 0]], v[t[on, 1]], v[t[on, 2]]
    return float(0.5 * np.abs(np.cross(b - a, c - a)[:, 2]).sum())


def _mm1(x) -> str:
    """A length to 0.1 mm for a message, snapped first and never "-0.0"."""
    text = f"{snap_float(x):.1f}"
    return "0.0" if text == "-0.0" else text
