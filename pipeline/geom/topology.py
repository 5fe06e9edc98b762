"""The topology certificate: the signed Gauss code of a set of planar curves.

Every later configuration of the string (taut curves, loose and tight layouts,
every step of the tightening motion, the top view of the 3D path) must have the
input's signed Gauss code — the same crossings in the same order along every
strand, up to relabelling, with the same handedness (DESIGN §5). Over/under is
not visible in a plane curve; it is carried over from the input code, so what a
plane curve can get wrong is the order of crossings and their handedness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geom import planar
from pipeline.geom.polyline import cumulative_length


@dataclass(frozen=True)
class PlaneCrossings:
    """Crossings of plane polylines.

    Attributes
    ----------
    table : planar.SegmentTable
    hits : list of planar.Hit
        Every decided pair (including degenerate kinds).
    passes : list of list of (s, crossing index, direction (2,))
        Per polyline, its passes through crossings sorted by arc length s (mm).
    rows : tuple of list of int
        Per polyline, which side of its crossing each pass is, as 2 × crossing index + side
        (side 0 is the hit's segment ``i``, 1 its segment ``j``), in the order of ``passes``.
    """

    table: planar.SegmentTable
    hits: list
    passes: list
    cums: tuple = ()   # per polyline, its cumulative arc lengths (mm), as the passes used them
    rows: tuple = ()

    @property
    def crossings(self) -> list:
        return [h for h in self.hits if h.kind == "cross"]

    @property
    def degenerate(self) -> list:
        return [h for h in self.hits if h.kind != "cross"]


def plane_crossings(polylines, *, vertex_gap: float, eps: float) -> PlaneCrossings:
    """All crossings of the polylines, with each strand's passes in order.

    Cost: O((n + m) log n) for n segments and m candidate pairs (STRtree).
    """
    table = planar.segment_table(polylines)
    hits = planar.decide_pairs(table, planar.candidate_pairs(table), vertex_gap=vertex_gap, eps=eps)
    return crossings_of(table, hits, polylines)


def crossings_of(table, hits, polylines, directions=None, cums=()) -> PlaneCrossings:
    """The :class:`PlaneCrossings` of decided ``hits``: their passes (:func:`_passes`), with the
    polylines' cumulative lengths (``cums`` where the caller has them)."""
    cums = tuple(cums) or tuple(cumulative_length(p) for p in polylines)
    passes, rows = _passes(table, hits, cums, directions)
    return PlaneCrossings(table, hits, passes, cums, rows)


def _passes(table, hits, cums, directions=None) -> tuple:
    """Per polyline (``cums``: its cumulative arc lengths), its passes (s, crossing index,
    unit direction) sorted by s (stably: crossing by crossing, side 0 then 1, where s ties),
    and their rows (:attr:`PlaneCrossings.rows`); a crossing's direction on a segment is the
    segment's, or ``directions[(hit, side)]`` where given. The arithmetic is element by
    element, as one pass at a time would do it."""
    passes, rows = [[] for _ in cums], [[] for _ in cums]
    crosses = [h for h in hits if h.kind == "cross"]
    if not crosses:
        return passes, tuple(rows)
    seg = np.array([(h.i, h.j) for h in crosses], dtype=np.int64).reshape(-1)   # row 2c + side
    t = np.array([(h.t, h.u) for h in crosses], dtype=np.float64).reshape(-1)
    k, i = table.strand[seg], table.index[seg]
    flat = np.concatenate([np.asarray(c, dtype=np.float64) for c in cums])
    at = np.cumsum([0] + [len(c) for c in cums[:-1]]).astype(np.int64)[k] + i
    s = flat[at] + t * (flat[at + 1] - flat[at])
    d = table.ends[seg] - table.starts[seg]
    if directions:
        for c, h in enumerate(crosses):
            for side in (0, 1):
                given = directions.get((h, side))
                if given is not None:
                    d[2 * c + side] = given
    unit = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    for row in np.lexsort((s, k)).tolist():
        passes[int(k[row])].append((float(s[row]), row // 2, unit[row]))
        rows[int(k[row])].append(row)
    return passes, tuple(rows)


def resolve_vertex_crossings(pc: PlaneCrossings, polylines, vertex_gap: float) -> PlaneCrossings:
    """``pc`` with every transversal crossing that falls on sample vertices made one crossing.

    Two sampled curves that cross exactly where one or both have a vertex (two straight
    tangent segments of equal length, crossing at their midpoints, sampled at a fixed
    spacing: a chain of overhands does it) meet in a cluster of ``"vertex"`` hits, which
    :func:`check_signed_code` rejects as a degenerate contact. Each cluster of hits between
    one point of curve A and one of curve B (a vertex, or a segment's interior) is decided
    exactly from the four rays leaving the point along A and B: when they alternate
    around it (A, B, A, B) and no two are collinear, the curves cross there, once, and the
    cluster becomes one ``"cross"`` hit at the vertex (arc length the vertex's own), with
    each curve's direction its chord through the point. Anything else (a curve's end, a
    point where three curves meet, a tangency, collinear rays) stays degenerate. A curve
    set without vertex hits is returned as it is."""
    if not any(h.kind == "vertex" for h in pc.hits):
        return pc
    table, pts = pc.table, [np.asarray(p, dtype=np.float64) for p in polylines]
    first = {int(table.strand[seg]): int(seg) for seg in np.flatnonzero(table.index == 0)}  # strand → its first segment

    def side_of(seg, t):
        k, i = int(table.strand[seg]), int(table.index[seg])
        length = float(np.hypot(*(table.ends[seg] - table.starts[seg])))
        if abs(t) * length < vertex_gap:
            return ("v", k, i)
        if abs(1.0 - t) * length < vertex_gap:
            return ("v", k, i + 1)
        return ("s", k, i)

    clusters: dict = {}
    for h in pc.hits:
        if h.kind == "vertex":
            clusters.setdefault((side_of(h.i, h.t), side_of(h.j, h.u)), []).append(h)
    used: dict = {}
    for a, b in clusters:
        for x in (a, b):
            used[x] = used.get(x, 0) + 1
    keep = [h for h in pc.hits if h.kind != "vertex"]
    directions = {}
    for (a, b), hs in clusters.items():
        found = _transversal(a, b, hs, pts, first) if used[a] == 1 and used[b] == 1 and a != b else None
        if found is None:
            keep += hs
            continue
        hit, da, db = found
        keep.append(hit)
        directions[(hit, 0)], directions[(hit, 1)] = da, db
    keep.sort(key=lambda h: (h.i, h.j))
    return crossings_of(table, keep, polylines, directions, pc.cums)


def _transversal(a, b, hs, pts, first):
    """The one crossing hit of a vertex cluster between points ``a`` and ``b`` (see
    :func:`resolve_vertex_crossings`) and each side's direction, or None."""
    vertices = [pts[k][i] for kind, k, i in (a, b) if kind == "v"]
    centre = vertices[0]
    rays, where = [], []
    for kind, k, i in (a, b):
        p = pts[k]
        if kind == "v":
            if i == 0 or i == len(p) - 1:
                return None  # a curve's end
            prev, nxt, seg, t = p[i - 1], p[i + 1], first[k] + i, 0.0
        else:
            prev, nxt, seg = p[i], p[i + 1], first[k] + i
            d = nxt - prev
            t = float((centre - prev) @ d / (d @ d))
        rays += [prev - centre, nxt - centre]
        where.append((seg, t, nxt - prev))
    if any(not np.any(v) for v in rays):
        return None
    for m in range(4):
        for n in range(m + 1, 4):
            if rays[m][0] * rays[n][1] - rays[m][1] * rays[n][0] == 0.0 and rays[m] @ rays[n] > 0:
                return None  # two rays along one line: a tangency or an overlap
    order = sorted(range(4), key=lambda m: float(np.arctan2(rays[m][1], rays[m][0])))
    if [m // 2 for m in order] not in ([0, 1, 0, 1], [1, 0, 1, 0]):
        return None  # B stays on one side of A: they touch, not cross
    (sa, ta, da), (sb, tb, db) = where
    if sa > sb:
        (sa, ta, da), (sb, tb, db) = (sb, tb, db), (sa, ta, da)
    sine = abs(da[0] * db[1] - da[1] * db[0]) / max(float(np.hypot(*da) * np.hypot(*db)), 1e-300)
    hit = planar.Hit("cross", int(sa), int(sb), float(ta), float(tb), (float(centre[0]), float(centre[1])),
                     float(np.degrees(np.arcsin(min(1.0, sine)))))
    return hit, da, db


@dataclass(frozen=True)
class CodeCheck:
    """Result of :func:`check_signed_code`: ``ok`` and, if not, the first reason.

    ``visit_s`` holds, per strand, the arc length (mm) of each visit along the
    checked curve (when ``ok``), so later stages can find stretches between visits.
    ``positions`` maps each label to its crossing point (mm).
    """

    ok: bool
    reason: str = ""
    crossings: int = 0
    visit_s: tuple = ()
    positions: dict = None


CODE_TOL_MM = 1e-9  # the code check's vertex gap and collinearity tolerance


def check_signed_code(polylines, reference, *, vertex_gap: float = CODE_TOL_MM, eps: float = CODE_TOL_MM,
                      resolve_vertices: bool = False, crossings: PlaneCrossings | None = None) -> CodeCheck:
    """Do these curves have the reference's signed Gauss code (up to relabelling)?

    Parameters
    ----------
    polylines : list of (n_i, 2) float, mm
        The curves, one per strand, oriented like the reference strands.
    reference : tuple of tuple of (label, over, handedness)
        Per strand, as :meth:`pipeline.artifacts.Diagram.signed_code` gives.
    crossings : PlaneCrossings, optional
        The curves' :func:`plane_crossings` (same ``vertex_gap`` and ``eps``), where the
        caller has them (:func:`pipeline.geom.crossing_update.updated_crossings`).

    Returns
    -------
    CodeCheck
    """
    pc = plane_crossings(polylines, vertex_gap=vertex_gap, eps=eps) if crossings is None else crossings
    if resolve_vertices:
        pc = resolve_vertex_crossings(pc, polylines, vertex_gap)
    if pc.degenerate:
        h = pc.degenerate[0]
        return CodeCheck(False, f"degenerate contact ({h.kind}) at ({h.point[0]:.3f}, {h.point[1]:.3f}) mm")
    found = sum(len(p) for p in pc.passes) // 2
    wanted = sum(len(r) for r in reference) // 2
    if found != wanted:
        return CodeCheck(False, f"{found} crossings instead of {wanted}", found)
    label_of, crossing_of = {}, {}
    over_dir, under_dir = {}, {}
    for k, (ps, ref) in enumerate(zip(pc.passes, reference)):
        if len(ps) != len(ref):
            return CodeCheck(False, f"strand {k} passes {len(ps)} crossings instead of {len(ref)}", found)
        for n, ((s, c, d), (label, over, _)) in enumerate(zip(ps, ref)):
            if label_of.get(c, label) != label or crossing_of.get(label, c) != c:
                return CodeCheck(False, f"strand {k}, visit {n + 1}: crossing order differs from the code", found)
            label_of[c], crossing_of[label] = label, c
            (over_dir if over else under_dir)[label] = d
    hand_ref = {label: hand for ref in reference for (label, _, hand) in ref}
    for label, hand in hand_ref.items():
        do, du = over_dir[label], under_dir[label]
        got = 1 if do[0] * du[1] - do[1] * du[0] > 0 else -1
        if got != hand:
            return CodeCheck(False, f"crossing {label} changed handedness", found)
    crossings = pc.crossings
    positions = {label: tuple(crossings[c].point) for label, c in crossing_of.items()}
    visit_s = tuple(tuple(s for s, _, _ in ps) for ps in pc.passes)
    return CodeCheck(True, "", found, visit_s, positions)
