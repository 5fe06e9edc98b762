"""Dense traces: simplify before the diagram checks, keeping every crossing.

An SVG import or a fine hand trace gives points a few hundredths of a mm apart. Then
every crossing lies within ``Tolerance.vertex_gap_mm`` of a traced point and the
regular-projection check cannot pass, whatever the user moves; and every later stage
would pay for 10^4 segments. So a strand whose median point spacing is below
``Tolerance.dense_spacing_mm`` (0.25 mm; the library's traces are 0.95–1.8 mm apart
and are never touched) is simplified:

1. repeated points (spacing ≤ ``geom_eps_mm``) are dropped;
2. the drawing's crossings are found on the dense trace itself (at ``geom_eps_mm``, not
   at the vertex gap): this is the reference. Where the trace meets itself on its own
   coordinate grid (a crossing exactly on a point, two runs along one grid line:
   rounded coordinates make that common), its points on the contact, then within a
   point spacing or two of it, are dropped first;
3. Douglas–Peucker to ``Tolerance.simplify_mm`` (0.02 mm; every traced point stays
   within it of the simplified line), never keeping a point within two vertex gaps
   (along the strand) of a crossing, so each crossing ends up in the middle of a
   segment;
4. Douglas–Peucker does not protect a self-crossing line's crossings, so the
   simplified drawing is checked against the reference: the same crossings in the
   same order along every strand (up to relabelling), the same handedness, nothing
   degenerate. When that fails the tolerance is halved (four times at most), and
   then the trace is refused with the place where it changed.

The diagram stage then runs its usual checks (Gauss code, angles, vertex gaps, cells)
on the simplified drawing, and ``Diagram.simplified`` records, per strand, the
tolerance used and the largest distance of a traced point from the result: at most
``simplify_mm`` unless grid contacts were smoothed (integer-px traces: ~0.05–0.2 mm,
still far below a string's diameter; ``knotfix check`` prints it). Cost: O(n log n)
for n traced points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geom.polyline import cumulative_length
from pipeline.geom.topology import plane_crossings

HALVINGS = 4  # simplify_mm, /2, /4, /8, /16
WINDOW_GAPS = 2.0  # no simplified point within this many vertex gaps of a crossing, along the strand


@dataclass(frozen=True)
class Simplified:
    """What simplification did to one strand (``Diagram.simplified``).

    Attributes
    ----------
    strand : int
    points_before, points_after : int
    tolerance_mm : float
        The Douglas–Peucker tolerance that kept the crossings.
    deviation_mm : float
        The largest distance of a traced point from the simplified line.
    """

    strand: int
    points_before: int
    points_after: int
    tolerance_mm: float
    deviation_mm: float


class SimplifyFailed(Exception):
    """Simplifying at every tolerance changed the drawing's crossings near ``point`` (mm)."""

    def __init__(self, strand: int, point, reason: str):
        super().__init__(reason)
        self.strand, self.point, self.reason = strand, point, reason


def is_dense(points, dense_spacing_mm: float) -> bool:
    """True when the median spacing of ``points`` (n, 2) mm is below ``dense_spacing_mm``."""
    pts = np.asarray(points, dtype=np.float64)
    if dense_spacing_mm <= 0 or len(pts) < 8:
        return False
    return bool(np.median(np.hypot(*(pts[1:] - pts[:-1]).T)) < dense_spacing_mm)


def drop_repeats(points, eps: float) -> np.ndarray:
    """``points`` without points within ``eps`` of the previous kept one (the last point stays)."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 2 or np.all(np.hypot(*(pts[1:] - pts[:-1]).T) > eps):
        return pts
    keep = [0]
    for i in range(1, len(pts)):
        if np.hypot(*(pts[i] - pts[keep[-1]])) > eps:
            keep.append(i)
    if keep[-1] != len(pts) - 1:
        keep[-1] = len(pts) - 1
    if len(keep) >= 2 and np.hypot(*(pts[keep[-1]] - pts[keep[-2]])) <= eps:
        keep.pop(-2)
    return pts[keep]


def simplify_drawing(polylines, dense, tol):
    """Simplify the dense strands of a drawing (see the module docstring).

    Parameters
    ----------
    polylines : list of (n_i, 2) float, mm
        Every strand (dense ones already without repeated points).
    dense : list of bool
        Which strands to simplify.
    tol : Tolerance

    Returns
    -------
    (list of (m_i, 2) float, tuple of Simplified)
        The polylines (the same arrays where nothing was dense) and a record per
        simplified strand.

    Raises
    ------
    SimplifyFailed
        When no tolerance keeps the crossings.
    """
    if not any(dense):
        return list(polylines), ()
    traced = [np.asarray(p, dtype=np.float64) for p in polylines]
    found = _reference(traced, dense, tol)
    if found is None:  # overlaps, touches: the diagram's own checks report them on the trace as it is
        return traced, ()
    reference, polylines, index = found
    cums = [cumulative_length(p) for p in polylines]
    allowed = [_allowed(cums[k], [s for s, _, _ in reference.passes[k]], WINDOW_GAPS * tol.vertex_gap_mm)
               if dense[k] else None for k in range(len(polylines))]
    eps = tol.simplify_mm
    failure = None
    for _ in range(HALVINGS + 1):
        out, report = [], []
        for k, pts in enumerate(polylines):
            if not dense[k]:
                out.append(pts)
                continue
            keep = douglas_peucker(pts, eps, allowed[k])
            simple = pts[keep]
            out.append(simple)
            report.append(Simplified(k, len(traced[k]), len(simple), eps, _deviation(traced[k], index[k][keep])))
        failure = _compare(reference, plane_crossings(out, vertex_gap=tol.vertex_gap_mm, eps=tol.geom_eps_mm),
                           dense)
        if failure is None:
            return out, tuple(report)
        eps /= 2.0
    raise failure


def _reference(traced, dense, tol, rounds: int = 5):
    """The crossings of the traced drawing, clear of its traced points.

    A dense trace with rounded coordinates meets itself on its own grid: a crossing
    exactly on a point, two runs along one grid line. There the dense strands' points
    at the contact are dropped (first only those on it, then within 1.5 point spacings,
    doubling each round): a transversal crossing stays one crossing, a touch becomes no
    crossing or two, which the Gauss-code check then judges.

    Returns (PlaneCrossings, polylines, index) — ``index[k]`` maps the points of
    ``polylines[k]`` to ``traced[k]`` — or None when a degenerate contact remains.
    """
    from pipeline.geom.neighbours import near_any

    work, index = list(traced), [np.arange(len(p)) for p in traced]
    spacing = [float(np.median(np.hypot(*(p[1:] - p[:-1]).T))) for p in traced]
    for round_ in range(rounds):
        pc = plane_crossings(work, vertex_gap=tol.geom_eps_mm, eps=tol.geom_eps_mm)
        if not pc.degenerate:
            return pc, work, index
        table = pc.table
        contacts = [h.point for h in pc.degenerate]
        for h in pc.degenerate:
            if h.kind == "overlap":  # the whole shared run, not only where it starts
                contacts.extend(map(tuple, (table.starts[h.i], table.ends[h.i], table.starts[h.j], table.ends[h.j])))
        contacts = np.array(contacts, dtype=np.float64)
        changed = False
        for k, pts in enumerate(work):
            if not dense[k]:
                continue
            radius = 100.0 * tol.geom_eps_mm if round_ == 0 else 1.5 * spacing[k] * 2 ** (round_ - 1)
            drop = near_any(pts, contacts, radius)
            drop[0] = drop[-1] = False
            if drop.any() and not drop[1:-1].all():
                work[k], index[k], changed = pts[~drop], index[k][~drop], True
        if not changed:
            return None
    return None


def _allowed(cum, crossing_s, window: float) -> np.ndarray:
    """(n,) bool: points that may be kept (not within ``window`` of a crossing along the strand)."""
    ok = np.ones(len(cum), dtype=bool)
    for s in crossing_s:
        ok[(cum > s - window) & (cum < s + window)] = False
    ok[0] = ok[-1] = True
    return ok


def douglas_peucker(points, eps: float, allowed=None) -> np.ndarray:
    """Indices of the points Douglas–Peucker keeps at tolerance ``eps`` (distance to the
    chord *segment*, so hairpins are kept), splitting only at ``allowed`` points.

    Iterative (no recursion depth), O(n log n) on a smooth curve.
    """
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    allowed = np.ones(n, dtype=bool) if allowed is None else allowed
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        dist = _segment_distances(pts[i + 1:j], pts[i], pts[j])
        if dist.max() <= eps:
            continue
        candidates = np.where(allowed[i + 1:j], dist, -1.0)
        k = int(np.argmax(candidates))
        if candidates[k] < 0:  # only points near a crossing deviate: the span stays (the check decides)
            continue
        k += i + 1
        keep[k] = True
        stack.append((i, k))
        stack.append((k, j))
    return np.flatnonzero(keep)


def _segment_distances(p, a, b) -> np.ndarray:
    ab = b - a
    denom = float(ab @ ab)
    if denom <= 0.0:
        return np.hypot(*(p - a).T)
    t = np.clip((p - a) @ ab / denom, 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * ab - p).T)


def _deviation(pts, keep) -> float:
    worst = 0.0
    for i, j in zip(keep[:-1], keep[1:]):
        if j - i >= 2:
            worst = max(worst, float(_segment_distances(pts[i + 1:j], pts[i], pts[j]).max()))
    return worst


def _compare(reference, simplified, dense):
    """None when the two drawings have the same crossings in the same order along every
    strand and the same handedness; else a SimplifyFailed at the first difference."""
    first_dense = next(k for k, d in enumerate(dense) if d)
    if simplified.degenerate:
        h = simplified.degenerate[0]
        return SimplifyFailed(int(simplified.table.strand[h.i]), h.point,
                              f"a {h.kind} contact appears once simplified")
    ref_hits, new_hits = reference.crossings, simplified.crossings
    mapping, back = {}, {}
    for k, (ref, new) in enumerate(zip(reference.passes, simplified.passes)):
        if len(ref) != len(new):
            where = _first_extra(ref, new, ref_hits, new_hits)
            return SimplifyFailed(k, where, f"{len(new)} crossings instead of {len(ref)} on the strand")
        for (_, c_ref, _), (_, c_new, _) in zip(ref, new):
            if mapping.setdefault(c_ref, c_new) != c_new or back.setdefault(c_new, c_ref) != c_ref:
                return SimplifyFailed(k, ref_hits[c_ref].point, "the order of the crossings along the strand changed")
    hands_ref, hands_new = _hands(reference), _hands(simplified)
    for c_ref, c_new in mapping.items():
        if hands_ref[c_ref] != hands_new[c_new]:
            return SimplifyFailed(first_dense, ref_hits[c_ref].point, "a crossing changed handedness")
    return None


def _first_extra(ref, new, ref_hits, new_hits):
    """A point near where two pass lists differ (for the message)."""
    for (s_ref, c_ref, _), (s_new, c_new, _) in zip(ref, new):
        if abs(s_ref - s_new) > 1.0:
            return ref_hits[c_ref].point
    longer, hits = (ref, ref_hits) if len(ref) > len(new) else (new, new_hits)
    return hits[longer[min(len(ref), len(new))][1]].point if longer else (0.0, 0.0)


def _hands(pc) -> dict:
    """Crossing index → sign of cross(first pass direction, second pass direction), passes
    ordered by (strand, arc length)."""
    dirs: dict = {}
    for k, passes in enumerate(pc.passes):
        for s, c, d in passes:
            dirs.setdefault(c, []).append(d)
    return {c: (1 if ds[0][0] * ds[1][1] - ds[0][1] * ds[1][0] > 0 else -1) for c, ds in dirs.items() if len(ds) == 2}
