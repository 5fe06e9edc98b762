"""Verify's checks of **the string's place** (DESIGN §5): the string (a tube of its
diameter around the path) and the rods lie in no piece; the path's top view has the
input's signed Gauss code with every over pass on the top layer; the string crosses the
middle slab only up a vertical hole's axis; channels on one layer keep a channel and a
wall apart, rods keep clear of them; the written centreline turns no tighter than the
bend radius in plan, nor than the leading slider's radius in 3D (:func:`written_bends`).

Takes the arrangement (``string_path``, ``plan_runs``, ``sections``, ``rods``,
``heights``, ``channel_mm``, ``bend_radius_mm``, ``slider``), piece name → solid in the
assembly frame, the string and rods as convex bodies
(:func:`pipeline.verify.measure.string_capsules`, :func:`~pipeline.verify.measure.rod_bodies`)
and the written ``string-path.json``; gives check rows (mm, mm³, rad).
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.grid import GRID_MM
from pipeline.verify.measure import VOLUME_EPS_MM3, bodies_near, hull_overlap, hulls_clear

PLAN_SAMPLE_MM = 0.5  # the channel's plan sampling (pipeline.geom.channel.densify)
BEND_CHORD = 2 * math.sin(math.radians(5.0))  # a vertical bend's chord over R (10° steps)


def string_in_place(arr, pieces, capsules, rods, export, diagram, tolerance, checks) -> None:
    """The checks of the string's place (module docstring) for ``pieces`` (piece name →
    solid), the string's ``capsules`` and the ``rods`` (point sets), recorded in
    ``checks`` (:class:`~pipeline.verify.measure.Checks`)."""
    from pipeline.geom import solid as so
    from pipeline.geom.channel import top_view_fault

    record = checks.record
    rod_solid = so.swept_union(rods) if rods else None
    first = {p.piece: -np.asarray(p.moves[0], dtype=np.float64) for p in arr.parts if p.moves}
    for name in sorted(pieces):
        piece, back = pieces[name], first.get(name)
        # Where the string (or the rods) swept back along the piece's first removal move
        # certainly misses the piece, so does the string itself, which that sweep holds:
        # one certificate answers this check and the move's (pipeline.verify.separation,
        # which finds it in the bodies' memo).
        if back is not None and hulls_clear(piece, bodies_near(capsules, piece.bounding_box(), back), back):
            hit = 0.0
        else:
            hit = hull_overlap(piece, bodies_near(capsules, piece.bounding_box()))
        record(f"{name}: string inside it", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
        if rod_solid is not None:
            if back is not None and hulls_clear(piece, rods, back):
                hit = 0.0
            else:
                hit = hull_overlap(piece, rods, union=rod_solid)
            record(f"{name}: rods inside it", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
    fault = top_view_fault([p for _, p in arr.string_path], diagram.signed_code(),
                           [st.visits for st in diagram.strands],
                           {"top": arr.heights.zt, "bottom": arr.heights.zb}, [st.id for st in diagram.strands])
    if fault:
        checks.fail(f"the string path's {fault}")
    checks.rows.append(("top view keeps the signed Gauss code, over passes on top", 1, 1, "bool"))
    off = _bends_off_the_middle(arr)
    record("string in the middle slab off a vertical hole's axis", off, 1e-6, "mm", off <= 1e-6)
    spacing = channel_spacing(arr, tolerance.min_wall_mm, tolerance.clearance_mm)
    for name, value, limit in spacing:  # planned exactly, then snapped: a cell's grace
        record(name, value, limit, "mm", value >= limit - 2 * GRID_MM)
    record("bend radius over the slider's least", arr.bend_radius_mm - arr.slider.min_bend_radius_mm, 0.0, "mm",
           arr.bend_radius_mm >= arr.slider.min_bend_radius_mm - 1e-9)
    for name, value, limit in written_bends(export, arr):  # on the centreline as written
        record(name, value, limit, "rad", value <= limit)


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
    R, r_slider = arr.bend_radius_mm, arr.slider.min_bend_radius_mm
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


def _bends_off_the_middle(arr) -> float:
    """Largest plan distance (mm) from a hole's axis of the string path where it passes
    through the middle slab: every segment reaching into the slab must run up a vertical
    hole's axis, so 0 means each bend lies wholly in its grooved piece and the slab holds
    only straight vertical runs (DESIGN §5)."""
    h1, h2 = arr.heights.h1, arr.heights.h2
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
    from pipeline.geom.neighbours import close_pairs
    from pipeline.geom.polyline import cumulative_length, resample

    p = resample(points, 0.5)
    cum = cumulative_length(p)
    best = math.inf
    for i, j in close_pairs(p, min_arc):
        if abs(cum[j] - cum[i]) > min_arc:
            best = min(best, float(np.hypot(*(p[i] - p[j]))))
    return best
