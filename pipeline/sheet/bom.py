"""What a print shop prints and buys: per-part print figures from the STL bytes, per-plate
totals, and the bought hardware of the whole fixture (DESIGN §4).

**Print figures** are deterministic estimates from each part's mesh, so the build never
needs a slicer (``make slice`` writes the slicer's own figures beside the build):

* extruded volume = shell + infill × (volume − shell), where the shell is the steep
  faces' area × ``perimeters`` lines of 1.125 × ``printer.nozzle_mm`` width (the usual
  extrusion width) plus the flat faces' area × ``top_layers`` (facing up) or
  ``bottom_layers`` (down) layers, capped at the part's volume;
* filament: that volume in g (``printing.density_g_cm3``) and in m of
  ``printing.filament_diameter_mm`` filament;
* time: the extruded volume at ``printing.speed_mm_s`` (an average extrusion speed over
  perimeters, infill and travel) × line width × layer height, plus ``LAYER_S`` per layer
  for the layer changes. The default speed is fitted to PrusaSlicer 2.5's defaults at
  these settings (``make slice`` on the overhand's plate).

**Supports** are needed when the part, as it lies on the bed, has more than
``SUPPORT_AREA_MM2`` of downward faces steeper than 45° from vertical (and not
horizontal: horizontal downward faces over an opening are bridges, which print without
supports) above the first layer.

All lengths in mm, areas in mm², volumes in mm³.
"""

from __future__ import annotations

import math

import numpy as np

SUPPORT_AREA_MM2 = 20.0   # overhangs below this are a few loose strands of a small hole's roof
OVERHANG_NZ = -math.cos(math.radians(45.0))  # a face's normal z below this overhangs more than 45°
BRIDGE_NZ = -0.999        # ... and below this it is horizontal: a bridge
FLAT_NZ = math.cos(math.radians(45.0))  # faces flatter than 45° get solid layers, steeper ones perimeters
FIRST_LAYER_MM = 0.3      # a face whose centroid is lower lies on the bed
LAYER_S = 2.0             # layer change, wipe and the first move of each layer, s
EXTRUSION_WIDTH = 1.125   # × nozzle: the slicers' default line width
M3_LENGTHS_MM = (6, 8, 10, 12, 16, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 80, 90, 100, 110, 120)
NUT_M3_MM = 2.4           # ISO 4032 M3 nut height
WASHER_M3_MM = 0.5        # ISO 7089 M3 washer thickness
STRING_TAIL_MM = 150.0    # string left at each end to hold and pull
AIR_TUBE_MM = 300.0       # air tube to each inlet fitting or manifold socket
ESTIMATE_RULE = ("Estimates: extruded volume = shell (steep faces × perimeters × line width, flat faces × solid "
                 f"layers) + infill × the rest, at the printing group's average speed plus {LAYER_S:g} s a layer; "
                 "`make slice` gives PrusaSlicer's figures.")


def mesh_figures(data: bytes) -> dict:
    """Surface, volume, bounding box and overhang areas of binary STL bytes, as printed.

    Every sum is :func:`math.fsum` (correctly rounded), and the per-triangle arithmetic is
    elementwise IEEE operations on the STL's float32 values, so the figures do not depend
    on the CPU. Returns ``area_mm2``, ``volume_mm3``, ``bbox_mm`` ((x, y, z) min and max),
    ``overhang_mm2`` and ``bridge_mm2``."""
    from pipeline.geom.meshcheck import stl_corners
    from pipeline.geom.volume import signed_volume_mm3

    tri = stl_corners(data).astype(np.float64)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    u, v = b - a, c - a
    n = np.stack([u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1], u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2],
                  u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]], axis=1)
    norm = np.sqrt(n[:, 0] * n[:, 0] + n[:, 1] * n[:, 1] + n[:, 2] * n[:, 2])
    nz = n[:, 2] / np.where(norm > 0, norm, 1.0)
    volume = signed_volume_mm3(tri)
    lifted = (a[:, 2] + b[:, 2] + c[:, 2]) / 3.0 > FIRST_LAYER_MM  # not the face on the bed
    over = (nz < OVERHANG_NZ) & (nz > BRIDGE_NZ) & lifted
    flat_up, flat_down = nz > FLAT_NZ, nz < -FLAT_NZ
    bridge = (nz <= BRIDGE_NZ) & lifted
    pts = tri.reshape(-1, 3)
    return {"area_mm2": math.fsum(norm.tolist()) / 2.0, "volume_mm3": volume,
            "bbox_mm": (tuple(float(x) for x in pts.min(axis=0)), tuple(float(x) for x in pts.max(axis=0))),
            "overhang_mm2": math.fsum(norm[over].tolist()) / 2.0,
            "bridge_mm2": math.fsum(norm[bridge].tolist()) / 2.0,
            "up_mm2": math.fsum(norm[flat_up].tolist()) / 2.0, "down_mm2": math.fsum(norm[flat_down].tolist()) / 2.0}


def print_figures(fig: dict, printing: dict, nozzle_mm: float) -> dict:
    """Estimated filament and time of one part from its :func:`mesh_figures`.

    Returns ``extruded_mm3``, ``filament_g``, ``filament_m``, ``time_min``, ``layers`` and
    ``supports`` (bool)."""
    volume = max(fig["volume_mm3"], 0.0)
    width, layer = EXTRUSION_WIDTH * nozzle_mm, float(printing.layer_height_mm)
    side = fig["area_mm2"] - fig["up_mm2"] - fig["down_mm2"]
    shell = min(volume, side * int(printing.perimeters) * width
                + (fig["up_mm2"] * int(printing.top_layers) + fig["down_mm2"] * int(printing.bottom_layers)) * layer)
    extruded = shell + float(printing.infill_percent) / 100.0 * (volume - shell)
    height = fig["bbox_mm"][1][2] - fig["bbox_mm"][0][2]
    layers = max(1, math.ceil(height / layer - 1e-9))
    r = float(printing.filament_diameter_mm) / 2.0
    return {"extruded_mm3": extruded,
            "filament_g": extruded * float(printing.density_g_cm3) / 1000.0,
            "filament_m": extruded / (math.pi * r * r) / 1000.0,
            "time_min": (extruded / (float(printing.speed_mm_s) * width * layer) + layers * LAYER_S) / 60.0,
            "layers": layers,
            "supports": fig["overhang_mm2"] > SUPPORT_AREA_MM2}


def settings_text(printing: dict, nozzle_mm: float, supports=None) -> str:
    """One line of print settings, e.g. ``PLA, 0.4 mm nozzle, 0.2 mm layers, 3 perimeters, 20 %
    infill, no supports``; ``supports`` None leaves the supports out (the settings all parts share)."""
    text = (f"{printing.filament}, {nozzle_mm:g} mm nozzle, {printing.layer_height_mm:g} mm layers, "
            f"{int(printing.perimeters)} perimeters, {printing.infill_percent:g} % infill")
    if supports is None:
        return text
    return text + (", supports from the bed" if supports else ", no supports")


def standard_m3(length_mm: float) -> int:
    """The shortest stocked M3 screw length (mm) at least ``length_mm`` long."""
    for n in M3_LENGTHS_MM:
        if n >= length_mm - 1e-9:
            return n
    raise ValueError(f"no stocked M3 screw is {length_mm:.1f} mm long: use M3 threaded rod")


def arrangement_hardware(arrangement, layout, material) -> list:
    """Bought parts of the arrangement fixture (or the spool plan): (item, quantity, spec).

    Clamp bolts pass the whole stack (block and manifold plates) with a washer under the
    head and a washer and nut below; the string is the loose layout's length plus a tail
    at each end per strand; the air tube reaches each inlet fitting and manifold socket."""
    a = arrangement
    d = float(material.string_diameter_mm)
    out = []
    strands = max(1, len(layout.loose_strands))
    string_len = layout.loose_length_mm + 2 * STRING_TAIL_MM * strands
    if a.variant == "spool":
        plan = a.spool
        out.append(("string", strands, f"⌀{d:g} mm braided nylon cord, {math.ceil(string_len / 50) * 50:g} mm "
                    f"(the loose layout and {STRING_TAIL_MM:g} mm tails)"))
        out.append(("spool (bobbin)", 1, f"⌀{plan.spool_diameter_mm:g} mm or thinner, to carry the string "
                    "through the threading plan"))
        return out
    from pipeline.fits import PLATE

    plates = len({p.piece for p in a.parts if p.role == "air-manifold"})
    stack = float(a.block_mm[2]) + plates * PLATE["thickness"]
    if a.bolts:
        screw = standard_m3(stack + 2 * WASHER_M3_MM + NUT_M3_MM + 1.0)
        out.append((f"M3 × {screw} socket head screw (ISO 4762)", len(a.bolts),
                    f"clamp bolts through the {stack:.1f} mm stack"))
        out.append(("M3 nut (ISO 4032)", len(a.bolts), "one per clamp bolt"))
        out.append(("M3 washer (ISO 7089)", 2 * len(a.bolts), "under each bolt head and nut"))
    out.append(("string", strands, f"⌀{d:g} mm braided nylon cord, {math.ceil(string_len / 50) * 50:g} mm "
                f"(the channel and {STRING_TAIL_MM:g} mm tails)"))
    ball = a.slider.diameter_mm if a.slider is not None else 0.0
    if ball:
        out.append(("leading slider", strands, f"⌀{ball:g} mm ball (steel or acetal), tied to the string's end; "
                    "the air pushes it through the channel"))
    fittings = sum(1 for p in a.parts if p.role == "inlet-fitting")
    if fittings:
        out.append(("PU air tube 6/4 mm", 1, f"{AIR_TUBE_MM * fittings:g} mm: {AIR_TUBE_MM:g} mm onto each inlet "
                    "fitting's barb (6.2 mm)"))
    if plates:
        out.append(("PU air tube 4/2.5 mm", 1, f"{AIR_TUBE_MM * plates:g} mm: {AIR_TUBE_MM:g} mm into each manifold "
                    "plate's 4 mm socket"))
        out.append(("push-in reducer 6 → 4 mm", plates, "joins a manifold's 4 mm tube to the 6 mm supply"))
    if fittings + plates > 1:
        out.append(("push-in tee, 6 mm", fittings + plates - 1, "splits the supply to every inlet and manifold"))
    if fittings or plates:
        out.append(("air supply", 1, "regulated 0.5–1 bar (a small compressor with a regulator), 6 mm push-in outlet"))
    return out


def hardware_list(arrangement, drive, layout, material) -> tuple:
    """Every bought item of the fixture: (item, quantity, spec, for), arrangement first,
    then the drive's (:mod:`pipeline.drive.stage`), identical items summed."""
    rows = [(i, q, s, "arrangement") for i, q, s in arrangement_hardware(arrangement, layout, material)]
    rows += [(i, q, s, "tightening") for i, q, s in drive.hardware]
    merged: dict = {}  # (item, spec, for) → quantity, in first-seen order
    for item, qty, spec, use in rows:
        merged[(item, spec, use)] = merged.get((item, spec, use), 0) + int(qty)
    return tuple((item, qty, spec, use) for (item, spec, use), qty in merged.items())
