"""Stage ``diagram``: traced polylines + Gauss code → the knot diagram in mm.

Thesis §3 (knot diagrams, cells, Gauss code) and §6.1 (c-paths, knot units,
bridges, Lemma 2). Steps:

1. px → mm (x right, y up: ``y_mm = -y_px · mm_per_px``, so the mm frame looks down
   on the fixture with z up; a drawing keeps its handedness on the sheet). A dense
   trace (median point spacing below ``Tolerance.dense_spacing_mm``) is simplified to
   ``Tolerance.simplify_mm`` with its crossings kept (:mod:`pipeline.geom.simplify`);
   other traces are used exactly as traced.
2. Crossings: every proper intersection between non-adjacent segments, from an
   STRtree candidate search and exact orientation tests (:mod:`pipeline.geom.planar`).
   A regular projection is required: no crossing at a vertex, no overlapping or
   zero-length segments, no three strands through a point, crossing angles above
   ``Tolerance.min_crossing_angle_deg``.
3. Matching: along each strand the crossings met must follow the strand's code up
   to a bijection drawn crossing ↔ label; the first disagreement is reported in px.
   Handedness comes from the drawing: +1 when cross(d_over, d_under) > 0.
4. Cells: the bounded faces (noded union + polygonize), each with its boundary
   crossings and largest inscribed circle; their number is checked against Euler's
   formula: k − s + c bounded faces for k crossings, s open strands, c connected
   components (k for one strand, thesis Lemma 2; k − s + 1 for a connected link).
5. Knot units (stretches of one strand's code in which every label appears twice,
   §6.1), atomic or enclosing, and bridges (c-paths joining two atomic units).

Cost: O((n + m) log n) for n segments and m candidate pairs, plus the polygonize.
"""

from __future__ import annotations

import numpy as np

from pipeline.artifacts import Cell, CPath, Crossing, Diagram, KnotSpec, KnotUnit, Strand
from pipeline.errors import KnotError
from pipeline.geom import planar, simplify
from pipeline.geom.neighbours import close_pairs
from pipeline.geom.polyline import cumulative_length, frozen
from pipeline.geom.topology import plane_crossings
from pipeline.params import Tolerance


def diagram(knot: KnotSpec, tolerance: Tolerance) -> Diagram:
    """The knot diagram of a validated knot file (see the module docstring).

    Parameters
    ----------
    knot : KnotSpec
        From :func:`pipeline.loader.load_knot` (its drawing and codes).
    tolerance : Tolerance

    Returns
    -------
    Diagram

    Raises
    ------
    KnotError
        When the drawing is not a regular projection or disagrees with the code.
    """
    tol = tolerance
    scale = knot.mm_per_px
    px = _PxFormatter(scale)
    dense = [simplify.is_dense(_px_to_mm(knot, i), tol.dense_spacing_mm) for i in range(len(knot.strands))]
    polylines = [_strand_mm(knot, i, tol, dense[i]) for i in range(len(knot.strands))]
    _check_extent(polylines, knot)
    polylines, simplified = _simplify(polylines, dense, tol, knot, px)
    pc = plane_crossings(polylines, vertex_gap=tol.vertex_gap_mm, eps=tol.geom_eps_mm)
    crossings_raw = _crossings_from_hits(pc.hits, pc.table, knot, tol, px)
    cums = [cumulative_length(p) for p in polylines]
    passes = pc.passes  # indexes crossings_raw: every hit is a proper crossing once checked
    labels = _match_code(knot, passes, crossings_raw, px)
    crossings = _crossings(knot, crossings_raw, passes, labels, polylines, cums, px)
    strands = _strands(knot, polylines, cums, passes, labels)
    components = _components(len(polylines), crossings)
    if components > 1:
        raise KnotError(f"the drawing falls apart into {components} pieces that do not cross each other",
                        where="strands", fix="a knot or link diagram is one connected drawing; draw the strands "
                                             "so that they cross, or make separate knot files")
    cells = _cells(polylines, crossings, tol)
    expected = len(crossings) - len(polylines) + components
    if len(cells) != expected:
        raise KnotError(f"the drawing has {len(cells)} bounded cells, but {len(crossings)} crossings on "
                        f"{len(polylines)} open strand(s) make {expected} (Euler's formula)",
                        where="strands", fix="look for a strand that touches or retraces another without crossing")
    cpaths = _cpaths(strands)
    units = knot_units(strands)
    bridges = _bridges(cpaths, units, strands)
    return Diagram(name=knot.name, mm_per_px=scale, strands=tuple(strands), crossings=tuple(crossings),
                   cells=tuple(cells), cpaths=tuple(cpaths), units=tuple(units), bridges=tuple(bridges),
                   components=components, simplified=simplified)


class _PxFormatter:
    """Formats mm positions back in the tracing's px, as the user sees them."""

    def __init__(self, scale):
        self.scale = scale

    def __call__(self, point) -> str:
        x, y = point[0] / self.scale + 0.0, -point[1] / self.scale + 0.0
        return f"({x:.1f}, {y:.1f}) px".replace("-0.0,", "0.0,").replace("-0.0)", "0.0)")


def _px_to_mm(knot: KnotSpec, i: int) -> np.ndarray:
    pts = np.array(knot.strands[i].points_px, dtype=np.float64) * knot.mm_per_px
    pts[:, 1] *= -1.0
    return pts


def _strand_mm(knot: KnotSpec, i: int, tol: Tolerance, dense: bool = False) -> np.ndarray:
    strand = knot.strands[i]
    pts = _px_to_mm(knot, i)
    if dense:  # repeated points are what a dense trace's rounding makes; simplifying drops them anyway
        pts = simplify.drop_repeats(pts, tol.geom_eps_mm)
        if len(pts) >= 2:
            return pts
    steps = np.hypot(*(pts[1:] - pts[:-1]).T)
    zero = np.flatnonzero(steps <= tol.geom_eps_mm)
    if len(zero):
        k = int(zero[0])
        raise KnotError(f"points {k} and {k + 1} of strand {strand.id!r} coincide (a zero-length segment)",
                        where=f"strands[{i}].points[{k + 1}]", fix="delete the repeated point")
    return pts


def _simplify(polylines, dense, tol: Tolerance, knot: KnotSpec, px):
    try:
        return simplify.simplify_drawing(polylines, dense, tol)
    except simplify.SimplifyFailed as exc:
        strand = knot.strands[exc.strand]
        raise KnotError(f"strand {strand.id!r} is a dense trace ({len(strand.points_px)} points); simplified to "
                        f"within {tol.simplify_mm:g} mm or less, its crossings change near {px(exc.point)}: "
                        f"{exc.reason}", where=f"strands[{exc.strand}].points",
                        fix="the trace nearly touches or crosses itself there: smooth it, or trace fewer points "
                            "(one every 0.5–1 mm is plenty); tolerance.simplify_mm and "
                            "tolerance.dense_spacing_mm set how it is simplified") from None


def _check_extent(polylines, knot: KnotSpec) -> None:
    allpts = np.vstack(polylines)
    size = float(np.max(allpts.max(axis=0) - allpts.min(axis=0)))
    if size < 5.0 or size > 5000.0:
        raise KnotError(f"the drawing is {size:.3g} mm across at {knot.mm_per_px} mm/px",
                        where="source.mm_per_px",
                        fix="a knot drawing is 5 mm to 5 m across: check mm_per_px and the coordinates' unit (px)")


def _hit_where(table, h, knot) -> str:
    a, b = int(table.strand[h.i]), int(table.strand[h.j])
    ia, ib = int(table.index[h.i]), int(table.index[h.j])
    return (f"strand {knot.strands[a].id!r} segment {ia}-{ia + 1} and "
            f"strand {knot.strands[b].id!r} segment {ib}-{ib + 1}")


def _crossings_from_hits(hits, table, knot: KnotSpec, tol: Tolerance, px) -> list:
    """Proper crossings; any degenerate contact is an error."""
    crossings = []
    for h in hits:
        if h.kind == "overlap":
            raise KnotError(f"overlapping segments at {px(h.point)} ({_hit_where(table, h, knot)})",
                            where=f"strands[{int(table.strand[h.i])}].points",
                            fix="strands may cross but not run along each other; move one of them")
        if h.kind == "touch":
            raise KnotError(f"segments touch without crossing at {px(h.point)} ({_hit_where(table, h, knot)})",
                            where=f"strands[{int(table.strand[h.i])}].points", fix="separate them or make them cross")
        if h.kind == "vertex":
            raise KnotError(f"a crossing lies on a traced point at {px(h.point)} ({_hit_where(table, h, knot)})",
                            where=f"strands[{int(table.strand[h.i])}].points",
                            fix="move that point a little so the strands cross between points "
                                "(tolerance.vertex_gap_mm sets how near a point may be)")
        if h.angle_deg < tol.min_crossing_angle_deg:
            raise KnotError(f"the strands cross at only {h.angle_deg:.1f}° at {px(h.point)}; the minimum is "
                            f"{tol.min_crossing_angle_deg:g}°", where=f"strands[{int(table.strand[h.i])}].points",
                            fix="make the strands cross more steeply (or lower tolerance.min_crossing_angle_deg)")
        crossings.append(h)
    points = np.array([h.point for h in crossings]).reshape(-1, 2)
    close = close_pairs(points, tol.point_gap_mm)
    if len(close):
        h = crossings[int(close[0, 0])]
        raise KnotError(f"three or more strands pass through one point at {px(h.point)}",
                        where="strands", fix="move one strand so each crossing has exactly two passes")
    return crossings


def _match_code(knot: KnotSpec, passes, crossings, px) -> dict:
    """Map drawn crossing index → code label, or report the first disagreement."""
    traced = sum(len(p) for p in passes) // 2
    coded = sum(len(s.gauss) for s in knot.strands) // 2
    for i, (strand, ps) in enumerate(zip(knot.strands, passes)):
        if len(ps) != len(strand.gauss):
            more = "more" if len(ps) > len(strand.gauss) else "fewer"
            raise KnotError(f"strand {strand.id!r} passes {len(ps)} crossings in the drawing but its code lists "
                            f"{len(strand.gauss)} ({traced} crossings drawn in all, {coded} coded)",
                            where=f"strands[{i}].gauss",
                            fix=f"the drawing has {more} crossings than the code: fix the tracing or the code")
    label_of: dict = {}
    crossing_of: dict = {}
    for i, (strand, ps) in enumerate(zip(knot.strands, passes)):
        for n, ((s, c, _), visit) in enumerate(zip(ps, strand.gauss)):
            where = f"strands[{i}].gauss"
            pos = px(crossings[c].point)
            if c in label_of and label_of[c] != visit.label:
                raise KnotError(f"visit {n + 1} of strand {strand.id!r} is {visit.token} in the code, but the drawing "
                                f"passes crossing {label_of[c]} again here, at {pos}", where=where,
                                fix="the crossing order along the strand disagrees with the code from this visit on")
            if visit.label in crossing_of and crossing_of[visit.label] != c:
                first = px(crossings[crossing_of[visit.label]].point)
                raise KnotError(f"visit {n + 1} of strand {strand.id!r} is {visit.token} in the code, but crossing "
                                f"{visit.label} was drawn at {first} and the strand is now at another crossing, "
                                f"{pos}", where=where,
                                fix="the crossing order along the strand disagrees with the code from this visit on")
            label_of[c] = visit.label
            crossing_of[visit.label] = c
    return label_of


def _crossings(knot, crossings_raw, passes, labels, polylines, cums, px) -> list:
    over_of, under_of = {}, {}
    for k, (strand, ps) in enumerate(zip(knot.strands, passes)):
        for (s, c, d), visit in zip(ps, strand.gauss):
            (over_of if visit.over else under_of)[c] = (k, s, d, visit.hand)
    out = []
    for c, h in enumerate(crossings_raw):
        ko, so, do, hand_o = over_of[c]
        ku, su, du, hand_u = under_of[c]
        hand = 1 if do[0] * du[1] - do[1] * du[0] > 0 else -1
        given = hand_o or hand_u
        if given and given != hand:
            names = {1: "right-handed (r)", -1: "left-handed (l)"}
            raise KnotError(f"crossing {labels[c]} at {px(h.point)} is drawn {names[hand]} but the code says "
                            f"{names[given]}", where=f"strands[{ko}].gauss",
                            fix="fix the r/l letter, or check which strand is over")
        out.append(Crossing(label=labels[c], position=(float(h.point[0]), float(h.point[1])), over_strand=ko,
                            under_strand=ku, over_s=so, under_s=su, handedness=hand, angle_deg=h.angle_deg))
    out.sort(key=lambda x: x.label)
    return out


def _strands(knot, polylines, cums, passes, labels) -> list:
    out = []
    for strand, pts, cum, ps in zip(knot.strands, polylines, cums, passes):
        tokens = tuple(v.token for v in strand.gauss)
        out.append(Strand(id=strand.id, points=frozen(pts), length_mm=float(cum[-1]), visits=tokens,
                          visit_s=tuple(float(s) for s, _, _ in ps)))
    return out


def _components(n_strands: int, crossings) -> int:
    parent = list(range(n_strands))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for c in crossings:
        parent[find(c.over_strand)] = find(c.under_strand)
    return len({find(i) for i in range(n_strands)})


def _cells(polylines, crossings, tol: Tolerance) -> list:
    import shapely

    faces = planar.bounded_faces(polylines)
    points = shapely.points(np.array([c.position for c in crossings]).reshape(-1, 2))
    cells = []
    for face in faces:
        ring = face.exterior
        size = float(np.sqrt(face.area))
        on = np.flatnonzero(shapely.distance(ring, points) <= max(tol.geom_eps_mm, 1e-9 * size) * 10)
        order = np.argsort([ring.line_locate_point(points[k]) for k in on], kind="stable")
        centre, radius = planar.inscribed_circle(face, planar.INSCRIBED_REL_TOL * size)
        cells.append((face, tuple(crossings[int(on[k])].label for k in order), centre, radius))
    cells.sort(key=lambda c: (-round(float(c[2][1]), 6), round(float(c[2][0]), 6)))
    out = []
    for idx, (face, labels, centre, radius) in enumerate(cells, start=1):
        out.append(Cell(index=idx, boundary=frozen(np.asarray(face.exterior.coords)), area_mm2=float(face.area),
                        crossings=labels, inscribed_centre=(float(centre[0]), float(centre[1])),
                        inscribed_radius_mm=radius))
    return out


def _cpaths(strands) -> list:
    out = []
    for k, strand in enumerate(strands):
        marks = [("end", 0.0)] + list(zip(strand.visits, strand.visit_s)) + [("end", strand.length_mm)]
        for (a, sa), (b, sb) in zip(marks[:-1], marks[1:]):
            out.append(CPath(strand=k, start=a, end=b, s_start=sa, s_end=sb))
    return out


def knot_units(strands) -> list:
    """Knot units of each strand (thesis §6.1), O(n²) per strand of n visits.

    A unit is a stretch ``visits[first..last]`` in which every label occurs exactly
    twice; it is atomic when it contains no smaller unit. Multi-strand links whose
    strands share every crossing have no unit inside one strand; their whole code
    is then the only unit and none is reported.
    """
    found = []
    for k, strand in enumerate(strands):
        labels = [int(t[:-1]) for t in strand.visits]
        n = len(labels)
        for first in range(n):
            counts: dict = {}
            open_labels = 0
            for last in range(first, n):
                c = counts.get(labels[last], 0) + 1
                counts[labels[last]] = c
                open_labels += 1 if c == 1 else -1 if c == 2 else 0
                if c > 2:
                    break
                if open_labels == 0:
                    found.append((k, first, last, tuple(sorted(counts))))
    found.sort(key=lambda u: (u[0], u[1], u[2]))
    units = []
    for idx, (k, first, last, labels) in enumerate(found):
        inner = [j for j, (k2, f2, l2, _) in enumerate(found)
                 if j != idx and k2 == k and first <= f2 and l2 <= last]
        outer = [j for j, (k2, f2, l2, _) in enumerate(found)
                 if j != idx and k2 == k and f2 <= first and last <= l2]
        parent = min(outer, key=lambda j: found[j][2] - found[j][1]) if outer else -1
        units.append(KnotUnit(strand=k, first=first, last=last, labels=labels, atomic=not inner, parent=parent))
    return units


def _bridges(cpaths, units, strands) -> list:
    """Indices of c-paths that join two different atomic units (thesis §6.1)."""
    atomic = [u for u in units if u.atomic]

    def unit_of(strand, visit_index):
        for n, u in enumerate(atomic):
            if u.strand == strand and u.first <= visit_index <= u.last:
                return n
        return None

    out = []
    for idx, cp in enumerate(cpaths):
        if cp.start == "end" or cp.end == "end":
            continue
        visits = strands[cp.strand].visit_s
        i = visits.index(cp.s_start)
        a, b = unit_of(cp.strand, i), unit_of(cp.strand, i + 1)
        if a is not None and b is not None and a != b:
            out.append(idx)
    return out
