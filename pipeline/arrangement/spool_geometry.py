"""The loose curve's geometry for the spool threading plan (:mod:`pipeline.arrangement.spool`,
thesis §4.3.1): its crossings labelled by the Gauss code, where the string passes each rod,
and its cells with the room each leaves for the spool (mm, layout frame)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.errors import KnotError

# Circles as 256-gons (rod discs, the round joins of the string-radius offset): they lie
# inside the true circles by r·(1 − cos(π/256)) ≤ 2.3e-4 mm at r = 3 mm, so a clearance is
# overstated by at most that.
QUAD_SEGMENTS = 64
PROBE_MM = 1e-3  # side probes of an edge: far below any string spacing, far above float noise
ROD_SAMPLE_MM = 0.5  # loose curve sampled this finely to place a rod pass on it
WRAP_CONE_DEG = 30.0  # a rod pass goes where the taut wrap's middle ray meets the loose curve, if this near
OUTSIDE = 0  # cell number of the unbounded face
SIDES = {"ccw": ("left", "counter-clockwise"), "cw": ("right", "clockwise")}


def curve_length(points) -> float:
    from pipeline.geom.polyline import polyline_length

    return polyline_length(points)


def loose_crossings(strands, reference):
    """Per strand the arc length (mm) of each visit along the loose curve, and each
    label's crossing point (mm), labelled by the input's code."""
    from pipeline.geom.topology import check_signed_code

    check = check_signed_code(strands, reference)
    if not check.ok:
        raise KnotError(f"the loose layout's string does not keep the knot ({check.reason})", where="fixture",
                        fix="report this knot: the layout stage should have refused this loose layout")
    return [list(vs) for vs in check.visit_s], check.positions


def taut_visit_s(diagram, paths, string_d):
    """Per strand the arc length (mm) of each visit along the taut string.

    The certified samples of the taut paths (:func:`pipeline.geom.taut.certify.certified_curves`,
    which separates passes stacked on one rod) are crossed; their arc lengths are mapped
    to the exact paths' by the ratio of the lengths (chords fall short of arcs by
    ≈ 0.1 %, so a visit moves by well under a millimetre).
    """
    from pipeline.geom.polyline import polyline_length
    from pipeline.geom.taut.certify import certified_curves

    expected = len(diagram.crossings) - len(diagram.strands) + 1
    found = certified_curves(list(paths), diagram.signed_code(), expected, string_d ** 2)
    if found is None:
        raise KnotError("the taut string around the loose rods does not keep the knot", where="fixture",
                        fix="report this knot: the layout stage should have refused this loose layout")
    curves, check = found
    return [[s * path.length / polyline_length(c) for s in vs] for vs, c, path in zip(check.visit_s, curves, paths)]


def rod_passes(strand, loose_s, taut_s, path, rod_ids, centres):
    """Rod passes of one strand, grouped by stretch (j: between visits j-1 and j).

    Each contact of the taut ``path`` falls in a stretch between two of its visits; on
    the loose curve it is placed in the same stretch, after the previous pass, among the
    samples with the rod on the contact's side: the one seen from the rod most nearly in
    the direction of the taut wrap's middle (the apex of the pass), when one lies within
    :data:`WRAP_CONE_DEG` of it, else the nearest to the rod. Returns
    ``[[{"rod", "side", "turn", "wrap_deg", "point", "s"}, ...] per stretch]``.
    """
    from pipeline.geom.polyline import cumulative_length

    pts = np.asarray(strand, dtype=np.float64)
    cum = cumulative_length(pts)
    # samples every ROD_SAMPLE_MM with their arc length and the direction of their segment
    s_samples = np.unique(np.concatenate([cum, np.arange(0.0, cum[-1], ROD_SAMPLE_MM)]))
    seg = np.clip(np.searchsorted(cum, s_samples, side="right") - 1, 0, len(pts) - 2)
    t = (s_samples - cum[seg]) / np.maximum(cum[seg + 1] - cum[seg], 1e-300)
    samples = pts[seg] + t[:, None] * (pts[seg + 1] - pts[seg])
    dirs = pts[seg + 1] - pts[seg]
    bounds = [0.0] + list(loose_s) + [float(cum[-1])]
    out = [[] for _ in range(len(loose_s) + 1)]
    floor = 0.0
    cone = math.cos(math.radians(WRAP_CONE_DEG))
    for c in path.contacts:
        j = int(np.searchsorted(np.asarray(taut_s), (c.s_start + c.s_end) / 2))
        rod = rod_ids[c.disc]
        centre = centres[rod]
        arc = path.pieces[c.piece]
        mid = arc.start_angle + arc.sweep / 2
        lo = max(bounds[j], floor) if out[j] else bounds[j]
        window = (s_samples >= lo) & (s_samples <= bounds[j + 1])
        rel = centre - samples
        dist = np.hypot(*rel.T)
        left = dirs[:, 0] * rel[:, 1] - dirs[:, 1] * rel[:, 0] > 0
        along = -(rel @ np.array([math.cos(mid), math.sin(mid)])) / np.maximum(dist, 1e-300)  # cos of deviation
        side = window & (left if c.side == "ccw" else ~left)
        if (side & (along >= cone)).any():  # where the wrap's middle ray meets the loose curve
            n = int(np.argmax(np.where(side, along, -np.inf)))
        else:
            pick = side if side.any() else window if window.any() else np.ones(len(dist), dtype=bool)
            n = int(np.argmin(np.where(pick, dist, np.inf)))
        floor = float(s_samples[n])
        out[j].append({"rod": rod, "side": SIDES[c.side][0], "turn": SIDES[c.side][1],
                       "wrap_deg": math.degrees(c.wrap), "point": samples[n], "s": floor})
    return out


def _edge_probes(strands, visit_s):
    """Two points per edge of the drawing, a hair to its left and right.

    An edge is the stretch of strand k between visits e-1 and e (e = 0 and e = n are the
    end tails). The probe sits at the middle of the longest segment piece of the edge,
    ``min(PROBE_MM, 1 % of that piece)`` off the string, so no other strand lies between
    the probe and its edge.

    Returns
    -------
    keys : list of (k, e, side), side +1 left, -1 right
    points : (m, 2) float, mm
    """
    from pipeline.geom.polyline import cumulative_length

    keys, points = [], []
    for k, pts in enumerate(strands):
        pts = np.asarray(pts, dtype=np.float64)
        cum = cumulative_length(pts)
        marks = [0.0] + list(visit_s[k]) + [float(cum[-1])]
        for e in range(len(marks) - 1):
            a, b = marks[e], marks[e + 1]
            lo, hi = np.maximum(cum[:-1], a), np.minimum(cum[1:], b)
            i = int(np.argmax(hi - lo))
            mid = (lo[i] + hi[i]) / 2
            d = pts[i + 1] - pts[i]
            d = d / np.hypot(*d)
            p = pts[i] + d * (mid - cum[i])
            eps = min(PROBE_MM, 0.01 * float(hi[i] - lo[i]))
            for side in (1, -1):
                keys.append((k, e, side))
                points.append(p + side * eps * np.array([-d[1], d[0]]))
    return keys, np.array(points)


def _face_signatures(faces, keys, points):
    """For each face the sorted tuple of edge sides whose probe lies inside it."""
    import shapely

    inside = [shapely.contains_xy(f, points[:, 0], points[:, 1]) for f in faces]
    return [tuple(keys[n] for n in np.flatnonzero(mask)) for mask in inside]


def loose_cells(diagram, strands, loose_s):
    """The bounded faces of the loose curve, numbered like the diagram's cells.

    A face is known by the edge sides that bound it (its signature); the loose curve has
    the diagram's code, so each of its faces has the signature of one diagram cell.

    Returns
    -------
    faces : list of shapely.Polygon
    numbers : list of int
        Diagram cell number of each face.
    edge_cell : dict (k, e, side) → cell number (:data:`OUTSIDE` for the unbounded face)
    """
    import shapely

    from pipeline.geom.planar import bounded_faces

    keys, points = _edge_probes(strands, loose_s)
    faces = bounded_faces(strands)
    loose_sig = _face_signatures(faces, keys, points)
    d_keys, d_points = _edge_probes([s.points for s in diagram.strands], [s.visit_s for s in diagram.strands])
    cell_polys = [shapely.Polygon(np.asarray(c.boundary)) for c in diagram.cells]
    number_of = {sig: c.index for sig, c in zip(_face_signatures(cell_polys, d_keys, d_points), diagram.cells)}
    numbers = []
    for sig in loose_sig:
        if sig not in number_of:
            raise KnotError("a cell of the loose layout matches no cell of the diagram", where="fixture",
                            fix="report this knot: the loose layout should keep the diagram's cells")
        numbers.append(number_of[sig])
    edge_cell = {key: OUTSIDE for key in keys}
    for sig, number in zip(loose_sig, numbers):
        for key in sig:
            edge_cell[key] = number
    return faces, numbers, edge_cell


def cell_room(faces, numbers, centres, rod_r, string_r, spool_r):
    """Per cell number: (clearance mm, spool centre (2,), rod ids inside). The room is the
    face shrunk by the string radius minus every rod's disc; :data:`OUTSIDE` has inf."""
    import shapely

    from pipeline.geom.planar import INSCRIBED_REL_TOL, inscribed_circle

    ids = sorted(centres)
    discs = shapely.union_all([shapely.Point(centres[i]).buffer(rod_r, quad_segs=QUAD_SEGMENTS) for i in ids])
    room = {OUTSIDE: (math.inf, (math.nan, math.nan), ())}
    for face, number in zip(faces, numbers):
        inside = tuple(i for i in ids if face.contains(shapely.Point(centres[i])))
        free = face.buffer(-string_r, quad_segs=QUAD_SEGMENTS).difference(discs)
        best, centre = 0.0, np.asarray(face.representative_point().coords[0])
        for part in shapely.get_parts(free):
            if part.is_empty or part.area <= 0:
                continue
            c, r = inscribed_circle(part, INSCRIBED_REL_TOL * math.sqrt(part.area))
            if r > best:
                best, centre = r, c
        room[number] = (best - spool_r, centre, inside)
    return room
