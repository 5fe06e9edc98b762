"""Stage ``export``: encode every output file's bytes before ``verify`` (DESIGN §2, §5).

Verify must judge what is written, so the bytes are made here, once: each part's
binary STL (its mesh is already on the grid and in canonical order,
:func:`pipeline.geom.solid.canonical_mesh`) — the fit-test coupon's too — the 3MF
plates, ``string-path.json`` and the stage previews. ``verify`` reads the STLs back as a slicer would; ``files`` adds the
manifest and the runner only writes.
"""

from __future__ import annotations

import json

import numpy as np

from pipeline.artifacts import Encoded
from pipeline.geom.grid import snap
from pipeline import previews

JSON_DECIMALS = 4  # string-path.json: 1e-4 mm, 10⁶ × the noise on those values


def export(knot, diagram, rods, curve, layout, arrangement, drive, material, printer, fixture, tolerance) -> Encoded:
    """The encoded output files of one candidate.

    Parameters
    ----------
    knot : KnotSpec
        Its title captions the previews.
    diagram, rods, curve, layout : the stages' artifacts, drawn in their previews.
    arrangement : Arrangement
        Its parts become ``parts/<name>.stl`` and its string path ``string-path.json``;
        the spool variant gives ``previews/spool.svg`` instead.
    drive : Drive
        Its parts become ``parts/<name>.stl`` too, with ``previews/drive.svg``.
    material : Material (pipeline.params)
        ``string_diameter_mm``: the spool plan's string path lies on the plate
        (:mod:`pipeline.spool_path`).
    printer : Printer (pipeline.params)
        ``bed_mm``: every printed part is packed onto plates of it, one 3MF per plate
        (:mod:`pipeline.plates`).
    fixture : Fixture (pipeline.params)
    tolerance : Tolerance
        The fits the fit-test coupon (:mod:`pipeline.coupon`) tries. A knot that prints
        anything — arrangement pieces, air accessories or only the drive (a spool plan's)
        — gets the coupon, packed with its parts; the channel piece is left out when the
        knot prints no channel (the spool plan). A knot that prints nothing gets none.

    Returns
    -------
    Encoded
    """
    values = {"diagram": diagram, "rods": rods, "curve": curve, "layout": layout, "arrangement": arrangement,
              "drive": drive}
    out = {}
    for stage in previews.PREVIEWS:
        out.update(previews.draw(stage, values, knot.title))
    names = ()
    if arrangement.variant == "spool":
        from pipeline.spool_path import spool_string_path

        out["string-path.json"] = path_bytes(spool_string_path(layout, diagram, material))
    else:
        from pipeline.geom.solid import binary_stl

        for part in arrangement.parts:
            out[f"parts/{part.name}.stl"] = binary_stl(part.vertices, part.triangles)
        out["string-path.json"] = string_path_bytes(arrangement)
        names = tuple(p.name for p in arrangement.parts)
    if drive.mechanism != "none":
        from pipeline.geom.solid import binary_stl

        for part in drive.parts:
            out[f"parts/{part.name}.stl"] = binary_stl(part.vertices, part.triangles)
    printed = {p.name: p.colour for p in tuple(arrangement.parts) + tuple(drive.parts)}
    coupon = ()
    if printed:
        from pipeline import __version__
        from pipeline.plates import plate_file, plate_files

        coupon = coupon_files(out, printed, fixture, tolerance, arrangement.channel_mm, printer)

        plates, placements = plate_files(knot.name, knot.title, f"knotfix {__version__}", printed,
                                         {n: out[f"parts/{n}.stl"] for n in printed}, printer.bed_mm)
        out.update(plates)
        on = tuple(sorted((p.part, plate_file(knot.name, p.plate, len(plates))) for p in placements))
    else:
        on = ()
    return Encoded(files=tuple(sorted(out.items())), parts=names, plates=on, coupon=coupon)


def coupon_files(out: dict, printed: dict, fixture, tolerance, channel_mm, printer=None) -> tuple:
    """The fit-test coupon's parts (:func:`pipeline.coupon.coupon_parts`), their STLs
    added to ``out`` and their colours to ``printed`` (both changed in place)."""
    from pipeline.coupon import coupon_parts
    from pipeline.geom.solid import binary_stl

    coupon = coupon_parts(fixture, tolerance, channel_mm, printer)
    for part in coupon:
        out[f"parts/{part.name}.stl"] = binary_stl(part.vertices, part.triangles)
        printed[part.name] = part.colour
    return coupon


def encoded_parts(arrangement) -> Encoded:
    """What ``verify`` reads of an arrangement — the parts' STL bytes and
    ``string-path.json`` — for callers that check an arrangement without its previews."""
    from pipeline.geom.solid import binary_stl

    files = [(f"parts/{p.name}.stl", binary_stl(p.vertices, p.triangles)) for p in arrangement.parts]
    files = tuple(sorted(files + [("string-path.json", string_path_bytes(arrangement))]))
    return Encoded(files=files, parts=tuple(p.name for p in arrangement.parts))


MIN_STEP_MM = 0.01  # string-path.json: points closer than this to the last one kept are merged


def string_path_bytes(arrangement) -> bytes:
    """``string-path.json`` (DESIGN §4): the centreline from inlet to outlet, mm, on the
    grid and then to 1e-4 mm, with points closer than ``MIN_STEP_MM`` merged (where two
    pieces of the route meet; a micrometre step's direction is noise, a false kink)."""
    return path_bytes(arrangement.string_path)


def path_bytes(strands) -> bytes:
    """``string-path.json`` of ((strand id, (n, 3) points mm), ...) (:func:`string_path_bytes`)."""
    doc = {"units": "mm", "strands": [{"id": sid, "points": [[round(float(v), JSON_DECIMALS) for v in p]
                                                             for p in _thinned(snap(pts))]}
                                      for sid, pts in strands]}
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode()


def _thinned(points) -> np.ndarray:
    """Points with each one closer than ``MIN_STEP_MM`` to the last kept dropped; the last
    point replaces the kept one before it when they are that close (the ends stay)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        return p
    keep = [0]
    for i in range(1, len(p)):
        if np.linalg.norm(p[i] - p[keep[-1]]) >= MIN_STEP_MM:
            keep.append(i)
    if keep[-1] != len(p) - 1:
        if len(keep) > 1:
            keep[-1] = len(p) - 1
        else:
            keep.append(len(p) - 1)
    return p[keep]
