"""Stage ``verify``: the checks of DESIGN §5 on the arrangement fixture; nothing is
written unless they pass.

Every check works from the artifact's output data — the parts as meshes in print
pose with their ``assembly_transform``, the string path, the rods, the declared voids
and the removal moves — so it certifies what is written, not how it was made:

* **printable** — each part's mesh (the fit-test coupon's too, :func:`coupon_checks`) is closed and consistently oriented (every directed
  edge once, its reverse once), one connected volume, positive volume, resting flat
  (a face on z = 0) and inside the print bed; no two triangles intersect; walls
  between opposing faces are at least the minimum, measured exactly between every pair
  of nearly opposed faces (:func:`pipeline.geom.meshcheck.min_wall_thickness`);
* **assembled** — pieces do not overlap pairwise; block − pieces = declared voids
  (channel, holes, clearances), and no piece fills a declared void;
* **the string's place** — the string (a tube of its diameter around the path) and the
  rods lie in no piece; the path's top view has the input's signed Gauss code with
  every over pass on the top layer; channels on one layer keep a channel and a wall
  apart, rods keep clear of them; the written centreline turns no tighter than the
  bend radius in plan, nor than the leading slider's radius in 3D (:func:`written_bends`);
* **separation** — removing the pieces in order by their moves never makes a piece
  meet the string, a rod or a piece still in place. Against the string and the rods
  the sweep is exact: in a moving piece's frame every string capsule and rod cylinder
  moves by −v, sweeping hull(K ∪ (K − v)), and one boolean against the resting piece
  covers the move. Piece against piece is sampled every quarter string diameter,
  cropped to where their swept boxes meet. Six-piece: pieces stay above the base plane
  at ``free_below_mm`` under the block.

Speed (issue #11) without changing an answer: a boolean is skipped only where an exact
certificate (:mod:`pipeline.geom.clearance`) shows its result is 0.0 — a piece whose
triangles keep a positive distance from every string or rod hull, with no hull inside
it (winding number) nor it inside a hull, is disjoint from their union; and where an
axis-parallel move's whole sweep (the piece and the prisms its front faces sweep)
overlaps the other piece by far less than ``VOLUME_EPS_MM3``, so does every sample.
Otherwise the boolean runs as before, so every recorded number is the boolean's own.

A failed check raises :class:`~pipeline.errors.CandidateRejected` naming it.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.artifacts import Verification
from pipeline.geom.grid import GRID_MM, snap_float
from pipeline.errors import CandidateRejected

VOLUME_EPS_MM3 = 1e-3
# Parts come back from float32 print-pose vertices (STL), so faces in contact overlap or
# part by ~1e-5 mm over their whole area, and coplanar faces triangulated two ways leave
# slivers. Such residue is measured by its mean thickness 2V/A (volume over half its
# surface), which a real defect — a missing hole, a piece in a channel — far exceeds.
SLIVER_MM = 0.005
WALL_REACH = 2.5  # walls are measured exactly up to this many minimum walls thick
# Walls are planned from true circles and cut around polygons on the grid: a rod hole's
# 128-gon and its snapped corners reach ≤ 3 µm past the circle. The gate allows 5 µm.
WALL_GRACE_MM = 0.005


def verify(arrangement, export, diagram, material, tolerance, printer, drive=None, plates=True) -> Verification:
    """Run every check (module docstring) on an arrangement and its encoded parts.

    Parameters
    ----------
    arrangement : Arrangement
        Poses, moves, string path, rods and declared voids.
    export : Encoded
        The STL bytes as they will be written: every mesh check reads them back
        (vertices merged by identical float32 coordinates, as a slicer does).
    diagram : Diagram
    material : dict
    tolerance : Tolerance
    printer : dict
    drive : Drive, optional
        Its mechanism and parts (:func:`pipeline.drive.readback.verify_drive`).
    plates : bool
        Also check the 3MF plates (:func:`pipeline.plates.check_plates`).

    Raises
    ------
    CandidateRejected
        With the first check that fails.
    """
    arr = arrangement
    if drive is not None or plates:
        from dataclasses import replace

        from pipeline.plates import check_plates

        rows = ()
        if drive is not None and drive.mechanism != "none":
            from pipeline.drive.readback import verify_drive

            rows = tuple(verify_drive(drive, export, printer, tolerance))
        done = verify(arrangement, export, diagram, material, tolerance, printer, plates=False)
        rows += tuple(coupon_checks(export, tolerance, printer))
        return replace(done, checks=tuple(done.checks) + rows + tuple(check_plates(export, printer)))
    if arr.variant == "spool":
        return _verify_spool(arr, export, diagram, material)
    from pipeline.geom import solid as so

    s = float(material["string_diameter_mm"])
    wall = tolerance.min_wall_mm
    checks = []

    def fail(what, fix="report this knot; try another fixture.arrangement or channel_mm"):
        raise CandidateRejected(f"the {arr.variant} fixture fails verify: {what}", where="fixture.arrangement",
                                variant=arr.variant, channel_mm=arr.channel_mm, fix=fix)

    def record(name, value, limit, unit, ok):
        checks.append((name, _r(value), _r(limit), unit))
        if not ok:
            fail(f"{name} = {value:.4g} {unit} (limit {limit:.4g} {unit})")

    # printable
    placed = {}
    for part in arr.parts:
        vertices, triangles = printable(part.name, export.file(f"parts/{part.name}.stl"), wall, printer, record, fail,
                                        part.assembly_transform)
        placed[part.name] = so.apply(so.from_arrays(vertices, triangles), np.asarray(part.assembly_transform))

    # assembled (tiles of one piece are glued into it: removal takes the piece). Parts
    # come back from float32 print-pose vertices, so faces in contact may overlap by
    # ~1e-5 mm; slivers of coplanar faces stay far below any real feature's 1 mm³.
    X, Y, H = arr.block_mm
    worst, names_p = 0.0, sorted(placed)
    boxes = {n: np.asarray(placed[n].bounding_box()) for n in names_p}
    for i, a in enumerate(names_p):
        for b in names_p[i + 1:]:
            if _boxes_overlap(boxes[a], boxes[b], SLIVER_MM):  # else their overlap is at most a sliver
                worst = max(worst, _thickness(placed[a] ^ placed[b]))
    record("overlap of two parts, mean thickness", worst, SLIVER_MM, "mm", worst <= SLIVER_MM)
    by_piece = {}
    for part in arr.parts:
        by_piece.setdefault(part.piece, []).append(placed[part.name])
    pieces = {name: so.union(tiles) for name, tiles in by_piece.items()}
    # the block is the fixture's pieces; the air accessories sit outside it
    block_pieces = sorted({p.piece for p in arr.parts if p.role.startswith("arrangement-")})
    for name, tiles in by_piece.items():  # its tiles meet at their joints (a chain)
        if len(tiles) > 1:
            far = max(min(a.min_gap(b, 1.0) for j, b in enumerate(tiles) if j != i) for i, a in enumerate(tiles))
            record(f"{name}: gap at a tile joint", far, 0.01, "mm", far <= 0.01)
    names = sorted(pieces)
    block = so.box(0, 0, 0, X, Y, H)
    together = so.union([pieces[n] for n in block_pieces])
    declared = so.union([so.from_arrays(v, t) for _, v, t in arr.voids]) ^ block
    gap = _thickness((block - together) - declared)
    record("block not filled by pieces or declared voids, mean thickness", gap, SLIVER_MM, "mm", gap <= SLIVER_MM)
    filled = _thickness(together ^ declared)
    record("declared voids filled by a piece, mean thickness", filled, SLIVER_MM, "mm", filled <= SLIVER_MM)

    # the string's place
    capsules = string_capsules(arr, s)
    rods = rod_bodies(arr)
    rod_solid = so.swept_union(rods) if rods else None
    for name in names:
        near = _near(capsules, pieces[name].bounding_box())
        hit = _hull_overlap(pieces[name], near)
        record(f"{name}: string inside it", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
        if rod_solid is not None:
            hit = _hull_overlap(pieces[name], rods, union=rod_solid)
            record(f"{name}: rods inside it", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
    from pipeline.geom.channel import top_view_fault

    fault = top_view_fault([p for _, p in arr.string_path], diagram.signed_code(),
                           [st.visits for st in diagram.strands],
                           {"top": arr.heights["zt"], "bottom": arr.heights["zb"]}, [st.id for st in diagram.strands])
    if fault:
        fail(f"the string path's {fault}")
    checks.append(("top view keeps the signed Gauss code, over passes on top", 1, 1, "bool"))
    off = _bends_off_the_middle(arr)
    record("string in the middle slab off a vertical hole's axis", off, 1e-6, "mm", off <= 1e-6)
    spacing = channel_spacing(arr, wall, tolerance.clearance_mm)
    for name, value, limit in spacing:  # planned exactly, then snapped: a cell's grace
        record(name, value, limit, "mm", value >= limit - 2 * GRID_MM)
    record("bend radius over the slider's least", arr.bend_radius_mm - arr.slider["min_bend_radius_mm"], 0.0, "mm",
           arr.bend_radius_mm >= arr.slider["min_bend_radius_mm"] - 1e-9)
    for name, value, limit in written_bends(export, arr):  # on the centreline as written
        record(name, value, limit, "rad", value <= limit)

    # separation
    order = sorted({p.piece: p for p in arr.parts}.values(), key=lambda p: p.removal_order)
    remaining = dict(pieces)
    base = arr.rod_z_mm[0] if arr.rods else -math.inf
    step = s / 4
    for part in order:
        moving = remaining.pop(part.piece)
        for k, mv in enumerate(part.moves):
            mv = np.asarray(mv, dtype=np.float64)
            back = -mv
            near = _near(capsules, moving.bounding_box(), back)
            hit = _hull_overlap(moving, near, back)
            record(f"removal {part.removal_order}.{k + 1} ({part.piece}): sweeps the string", hit, VOLUME_EPS_MM3,
                   "mm³", hit <= VOLUME_EPS_MM3)
            if rods:
                hit = _hull_overlap(moving, rods, back)
                record(f"removal {part.removal_order}.{k + 1} ({part.piece}): sweeps a rod", hit, VOLUME_EPS_MM3,
                       "mm³", hit <= VOLUME_EPS_MM3)
                low = moving.bounding_box()[2] + min(0.0, float(mv[2]))
                record(f"removal {part.removal_order}.{k + 1} ({part.piece}): height over the base plane", low - base,
                       0.0, "mm", low >= base - 1e-9)
            for other_name in sorted(remaining):
                hit = sampled_collision(moving, remaining[other_name], mv, step)
                record(f"removal {part.removal_order}.{k + 1} ({part.piece}): meets {other_name}", hit,
                       SLIVER_MM, "mm", hit <= SLIVER_MM)
            moving = so.translate(moving, mv)
    min_gap = min_axis_gap(arr)
    thinnest = min(c[1] for c in checks if c[0].endswith("thinnest wall"))
    return Verification(variant=arr.variant, checks=tuple(checks), min_wall_mm=_r(thinnest),
                        min_axis_gap_mm=_r(min_gap))


def printable(name, data, wall, printer, record, fail, assembly_transform=None):
    """The printable checks of one part's STL bytes read back (module docstring): closed,
    consistently oriented, no degenerate triangles or fins, one volume, positive volume,
    no self-intersections, resting flat on the bed and inside it, and no wall thinner
    than ``wall`` mm (exact, :func:`pipeline.geom.meshcheck.min_wall_thickness`; a thin
    wall is reported in the assembly frame when ``assembly_transform`` is given, else
    in print pose). ``record(name, value, limit, unit, ok)`` keeps each row and
    ``fail(what)`` raises. Returns the mesh read back: (vertices, triangles)."""
    from pipeline.geom import meshcheck as mc, selfcross

    bed = sorted(float(b) for b in printer["bed_mm"][:2]) + [float(printer["bed_mm"][2])]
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

    rows = []

    def fail(what):
        raise KnotError(f"the fit-test coupon fails verify: {what}", where="tolerance",
                        fix="check tolerance.clearance_mm and min_wall_mm, or report this knot")

    def record(name, value, limit, unit, ok):
        rows.append((name, _r(value), _r(limit), unit))
        if not ok:
            fail(f"{name} = {value:.4g} {unit} (limit {limit:.4g} {unit})")

    for part in getattr(export, "coupon", ()):
        printable(part.name, export.file(f"parts/{part.name}.stl"), tolerance.min_wall_mm, printer, record, fail)
    return rows


def written_bends(export, arr) -> list:
    """(name, worst excess turning rad, ε rad) for the centreline as written in
    ``string-path.json``: its top view against the bend radius R, and the 3D path
    (where a vertical bend's own radius R combines with the plan's curvature) against
    the least radius the leading slider passes (:func:`pipeline.geom.bends.bend_excess`:
    over any stretch of length ℓ the centreline turns at most ℓ / 0.99R + ε, ε one
    sample's turn on a circle of that radius: the plan is written at ≤ ``PLAN_SAMPLE_MM``
    chords, the vertical bends at 10° steps, whose chords reach ``BEND_CHORD`` · R)."""
    import json

    from pipeline.geom.bends import bend_excess, sample_turn

    doc = json.loads(export.file("string-path.json"))
    R, r_slider = arr.bend_radius_mm, arr.slider["min_bend_radius_mm"]
    out = []
    for strand in doc["strands"]:
        p = np.asarray(strand["points"], dtype=np.float64)
        # the top view of the horizontal stretches: where the string rises through a
        # vertical section its plan direction may change, which is no bend in plan
        # (the 3D check below covers it)
        worst = [bend_excess(p[a:b, :2], R) for a, b in _horizontal_stretches(p)]
        plan, _, r_plan = max(worst, key=lambda w: w[0]) if worst else (0.0, None, math.inf)
        out.append((f"strand {strand['id']}: top-view turning beyond the bend radius {R:g} mm "
                    f"(worst stretch {r_plan:.2f} mm)", plan, sample_turn(max(PLAN_SAMPLE_MM, BEND_CHORD * R), R)))
        if r_slider <= 0:  # the slider passes any bend
            continue
        space, _, r_3d = bend_excess(p, r_slider)
        out.append((f"strand {strand['id']}: 3D turning beyond the slider's least radius {r_slider:.3g} mm "
                    f"(worst stretch {r_3d:.2f} mm)", space,
                    sample_turn(max(PLAN_SAMPLE_MM, BEND_CHORD * R), r_slider)))
    return out


def _horizontal_stretches(p, steep_deg: float = 60.0) -> list:
    """(start, stop) index ranges of a 3D polyline between its steep parts: a run of
    segments rising steeper than ``steep_deg`` splits it (a vertical section's hole and
    the steep half of its bends), and each range keeps one point into either side."""
    d = np.diff(p, axis=0)
    plan = np.hypot(d[:, 0], d[:, 1])
    steep = np.abs(d[:, 2]) > plan * math.tan(math.radians(steep_deg))
    out, start = [], 0
    for i, s in enumerate(steep):
        if s:
            if i + 1 - start >= 2:
                out.append((start, i + 1))
            start = i + 1
    if len(p) - start >= 2:
        out.append((start, len(p)))
    return out


PLAN_SAMPLE_MM = 0.5  # the channel's plan sampling (pipeline.geom.channel.densify)
BEND_CHORD = 2 * math.sin(math.radians(5.0))  # a vertical bend's chord over R (10° steps)


def _near(point_sets, box, move=(0.0, 0.0, 0.0)) -> list:
    """The convex bodies (point sets) whose sweep by ``move`` can meet ``box`` (x0, y0, z0,
    x1, y1, z1): the others are disjoint from anything inside it, so leaving them out of a
    boolean changes no overlap (and the tube a piece is tested against stays small)."""
    b = np.asarray(box, dtype=np.float64)
    mv = np.asarray(move, dtype=np.float64)
    out = []
    for pts in point_sets:
        p = np.asarray(pts, dtype=np.float64)
        lo = np.minimum(p.min(axis=0), p.min(axis=0) + mv)
        hi = np.maximum(p.max(axis=0), p.max(axis=0) + mv)
        if np.all(lo <= b[3:]) and np.all(hi >= b[:3]):
            out.append(pts)
    return out


def _hull_overlap(solid, point_sets, move=(0.0, 0.0, 0.0), union=None) -> float:
    """``overlap_volume(solid, swept_union(point_sets, move))`` (mm³; ``union``: that
    union if already made), with the boolean skipped where the solid is certainly
    disjoint from every hull (:func:`pipeline.geom.clearance.hulls_clear`), whose
    overlap is then exactly 0.0."""
    from pipeline.geom import clearance
    from pipeline.geom import solid as so

    if not point_sets:
        return 0.0
    if clearance.hulls_clear(solid, *clearance.swept_hulls(point_sets, move)):
        return 0.0
    return so.overlap_volume(solid, union if union is not None else so.swept_union(point_sets, move))


def _boxes_overlap(a, b, by: float) -> bool:
    """Whether boxes (x0, y0, z0, x1, y1, z1) overlap by more than ``by`` mm on every axis:
    solids whose boxes do not can share no volume thicker than that."""
    return bool(np.all(np.minimum(a[3:], b[3:]) - np.maximum(a[:3], b[:3]) > by))


def _thickness(solid) -> float:
    """Mean thickness 2V/A of a solid (mm); 0 when empty or below 1e-3 mm³."""
    if solid.is_empty():
        return 0.0
    v = float(solid.volume())
    if v < VOLUME_EPS_MM3:
        return 0.0
    return 2.0 * v / max(float(solid.surface_area()), 1e-12)


def _mm1(x) -> str:
    """A length to 0.1 mm for a message, snapped first and never "-0.0"."""
    text = f"{snap_float(x):.1f}"
    return "0.0" if text == "-0.0" else text


def _r(x):
    return round(float(x), 6)


def _verify_spool(arr, export=None, diagram=None, material=None) -> Verification:
    """The spool plan has steps, and the written ``string-path.json`` (read back from its
    bytes) ties the knot: its top view has the signed Gauss code with every visit at its
    layer's height (:mod:`pipeline.spool_path`)."""
    import json

    plan = arr.spool
    checks = (("threading steps", len(getattr(plan, "steps", ())), 1, "steps"),)
    if not getattr(plan, "steps", ()):
        raise CandidateRejected("the spool plan has no steps", where="fixture.arrangement", variant="spool",
                                channel_mm=0.0, fix="report this knot")
    if export is not None and diagram is not None:
        from pipeline.geom.channel import top_view_fault
        from pipeline.spool_path import layer_heights

        doc = json.loads(export.file("string-path.json"))
        paths = [np.asarray(st["points"], dtype=np.float64) for st in doc["strands"]]
        fault = top_view_fault(paths, diagram.signed_code(), [st.visits for st in diagram.strands],
                               layer_heights(float(material["string_diameter_mm"])), [st.id for st in diagram.strands])
        if fault:
            raise CandidateRejected(f"the spool plan's string path: {fault}", where="fixture.arrangement",
                                    variant="spool", channel_mm=0.0, fix="report this knot")
        checks += (("string path's top view keeps the signed Gauss code, over passes raised", 1, 1, "bool"),)
    return Verification(variant="spool", checks=checks, min_wall_mm=0.0, min_axis_gap_mm=0.0)


# ------------------------------------------------------------------- geometry


def string_capsules(arr, string_d: float, tol: float = 0.05) -> list:
    """Point sets of capsules (radius string_d / 2) covering the string path, simplified
    within ``tol`` mm (Douglas–Peucker) so straight stretches take one capsule."""
    from pipeline.geom import solid as so

    out = []
    for _, path in arr.string_path:
        p = _simplify(np.asarray(path, dtype=np.float64), tol)
        for a, b in zip(p[:-1], p[1:]):
            out.append(so.capsule_points(a, b, string_d / 2 + tol))
    return out


def rod_bodies(arr) -> list:
    from pipeline.geom import solid as so

    z0, z1 = arr.rod_z_mm
    return [so.cylinder_points(p, arr.rod_radius_mm, z0, z1) for _, p in arr.rods]


def _simplify(p, tol):
    keep = np.zeros(len(p), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(p) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        d = b - a
        ll = float(d @ d)
        seg = p[i + 1:j] - a
        if ll > 0:
            u = np.clip(seg @ d / ll, 0.0, 1.0)
            dist = np.linalg.norm(seg - u[:, None] * d, axis=1)
        else:
            dist = np.linalg.norm(seg, axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return p[keep]


def sampled_collision(moving, other, move, step: float) -> float:
    """Largest overlap (mean thickness, mm; see SLIVER_MM) of ``moving`` translated along
    ``move`` (sampled every ``step`` mm, both ends included) with ``other``, cropped to
    where they can meet."""
    from pipeline.geom import solid as so

    a0 = np.array(moving.bounding_box())
    lo = np.minimum(a0[:3], a0[:3] + move)
    hi = np.maximum(a0[3:], a0[3:] + move)
    b = np.array(other.bounding_box())
    clo, chi = np.maximum(lo, b[:3]) - 0.01, np.minimum(hi, b[3:]) + 0.01
    if np.any(chi <= clo + 0.02):
        return 0.0
    other_c = other ^ so.box(*clo, *chi)
    if other_c.is_empty():
        return 0.0
    # the part of the moving piece that ever enters the crop box
    mlo, mhi = np.minimum(clo, clo - move), np.maximum(chi, chi - move)
    moving_c = moving ^ so.box(*mlo, *mhi)
    if moving_c.is_empty():
        return 0.0
    n = max(1, int(math.ceil(float(np.linalg.norm(move)) / step)))
    if _sweep_certified(moving_c, other_c, move, n):
        return 0.0
    worst = 0.0
    for i in range(n + 1):
        worst = max(worst, _thickness(so.translate(moving_c, move * (i / n)) ^ other_c))
        if worst > SLIVER_MM:
            break
    return worst


def _sweep_certified(moving_c, other_c, move, samples: int) -> bool:
    """Whether the whole move is certainly clear (:func:`pipeline.geom.clearance.sweep_clear`:
    every sample then overlaps by far less than VOLUME_EPS_MM3, so each sample's
    thickness is 0.0 and so is the loop's answer). Tried where it is cheaper than the
    samples: no more prisms than samples (a prism costs about what a sample does)."""
    from pipeline.geom import clearance
    from pipeline.geom.grid import snap

    w = snap(move)
    if not clearance.axis_parallel(w):
        return False
    faces = clearance.front_faces(moving_c, w, other_c.bounding_box())
    if len(faces) > samples:
        return False
    return clearance.sweep_clear(moving_c, other_c, move, faces)


def _area_on_bed(v, tris) -> float:
    t = np.asarray(tris, dtype=np.int64)
    on = np.all(np.abs(v[t][:, :, 2]) < 1e-4, axis=1)
    a, b, c = v[t[on, 0]], v[t[on, 1]], v[t[on, 2]]
    return float(0.5 * np.abs(np.cross(b - a, c - a)[:, 2]).sum())


def _bends_off_the_middle(arr) -> float:
    """Largest plan distance (mm) from a hole's axis of the string path where it passes
    through the middle slab: every segment reaching into the slab must run up a vertical
    hole's axis, so 0 means each bend lies wholly in its grooved piece and the slab holds
    only straight vertical runs (DESIGN §5)."""
    h1, h2 = arr.heights["h1"], arr.heights["h2"]
    axes = np.array([s["q"] for s in arr.sections]).reshape(-1, 2)
    worst = 0.0
    for _, path in arr.string_path:
        p = np.asarray(path)
        a, b = p[:-1], p[1:]
        into = (np.maximum(a[:, 2], b[:, 2]) > h1 + 1e-9) & (np.minimum(a[:, 2], b[:, 2]) < h2 - 1e-9)
        ends = np.vstack([a[into], b[into]])[:, :2]
        if not len(ends):
            continue
        if not len(axes):
            return math.inf
        d = np.hypot(ends[:, None, 0] - axes[None, :, 0], ends[:, None, 1] - axes[None, :, 1]).min(axis=1)
        worst = max(worst, float(d.max()))
    return worst


def channel_spacing(arr, wall: float, clearance: float) -> list:
    """(name, smallest distance, limit) for the planned spacings: runs on one layer,
    rods against runs, vertical holes against each other and against rods (mm)."""
    from shapely.geometry import LineString, Point

    c = arr.channel_mm
    out = []
    for layer in ("top", "bottom"):
        runs = [LineString(p) for _, ly, p in arr.plan_runs if ly == layer]
        best = math.inf
        for i in range(len(runs)):
            for j in range(i + 1, len(runs)):
                best = min(best, runs[i].distance(runs[j]))
        for _, ly, p in arr.plan_runs:  # a run against itself, beyond half a turn of its own
            if ly == layer:
                best = min(best, _self_distance(np.asarray(p), math.pi * (c + wall) / 2))
        if math.isfinite(best):
            out.append((f"{layer} layer: channel axes apart", best, c + wall))
    runs = [LineString(p) for _, _, p in arr.plan_runs]
    holes = [Point(s["q"]) for s in arr.sections]
    if arr.rods:
        rods = [Point(p) for _, p in arr.rods]
        d = min(r.distance(x) for r in rods for x in runs + holes)
        out.append(("rods from channels and holes", d, arr.rod_radius_mm + clearance + c / 2 + wall))
    if len(holes) > 1:
        d = min(holes[i].distance(holes[j]) for i in range(len(holes)) for j in range(i + 1, len(holes)))
        out.append(("vertical holes apart", d, c + wall))
    return out


def _self_distance(points, min_arc: float) -> float:
    """Least distance between two points of a polyline more than ``min_arc`` apart along it."""
    from scipy.spatial import cKDTree

    from pipeline.geom.polyline import cumulative_length, resample

    p = resample(points, 0.5)
    cum = cumulative_length(p)
    tree = cKDTree(p)
    best = math.inf
    for i, j in tree.query_pairs(min_arc, output_type="ndarray"):
        if abs(cum[j] - cum[i]) > min_arc:
            best = min(best, float(np.hypot(*(p[i] - p[j]))))
    return best


def min_axis_gap(arr) -> float:
    """Smallest distance along the cut axis (x) between two vertical elements' centres
    less their half-widths — the separation the staircase has to work with (mm)."""
    xs = sorted([s["q"][0] for s in arr.sections] + [p[0] for _, p in arr.rods])
    if len(xs) < 2:
        return 0.0
    return float(min(b - a for a, b in zip(xs, xs[1:])))
