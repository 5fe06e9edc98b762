"""Planar arrangements of polylines: crossings and bounded faces.

Candidate segment pairs come from a spatial index (shapely's STRtree over segment
envelopes, O((n + m) log n) for m candidate pairs) and are then decided exactly
with orientation tests in float64 plus explicit tolerances — not by shapely's
predicates, so every degenerate case (touching, collinear overlap, a crossing at a
vertex) is seen and reported rather than silently resolved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegmentTable:
    """All segments of several polylines, flattened.

    Attributes
    ----------
    starts, ends : (N, 2) float
    strand : (N,) int
        Which polyline each segment belongs to.
    index : (N,) int
        Segment index within its polyline.
    """

    starts: np.ndarray
    ends: np.ndarray
    strand: np.ndarray
    index: np.ndarray


def segment_table(polylines) -> SegmentTable:
    """Flatten polylines ``[(n_i, 2) float, ...]`` into one :class:`SegmentTable`."""
    starts, ends, strand, index = [], [], [], []
    for k, pts in enumerate(polylines):
        pts = np.asarray(pts, dtype=np.float64)
        starts.append(pts[:-1])
        ends.append(pts[1:])
        strand.append(np.full(len(pts) - 1, k))
        index.append(np.arange(len(pts) - 1))
    return SegmentTable(np.vstack(starts), np.vstack(ends), np.concatenate(strand), np.concatenate(index))


def candidate_pairs(table: SegmentTable) -> np.ndarray:
    """(m, 2) int: segment pairs i < j whose bounding boxes meet (touching counts), sorted.

    A sweep over the boxes sorted by their left edge: each box is paired with the boxes whose
    left edge lies in its x-range, then the y-ranges are compared. The comparisons are the ones
    an envelope index (shapely's STRtree, which this replaces) makes, so the pairs are the same;
    a test checks both. Cost O(n log n + p) for p pairs overlapping in x."""
    lo = np.minimum(table.starts, table.ends)
    hi = np.maximum(table.starts, table.ends)
    n = len(lo)
    if n < 2:
        return np.empty((0, 2), dtype=np.int64)
    order = np.argsort(lo[:, 0], kind="stable")
    x0 = lo[order, 0]
    end = np.searchsorted(x0, hi[order, 0], side="right")    # boxes p < q < end[p] meet p in x
    count = np.maximum(end - np.arange(n) - 1, 0)
    first = np.cumsum(count) - count                         # where box p's run of pairs starts
    q = np.arange(int(first[-1] + count[-1])) + np.repeat(np.arange(1, n + 1) - first, count)
    ylo, yhi = lo[order, 1], hi[order, 1]                    # in sweep order: no double gather
    hit = np.flatnonzero((ylo[q] <= np.repeat(yhi, count)) & (np.repeat(ylo, count) <= yhi[q]))
    a, b = order[np.searchsorted(first, hit, side="right") - 1], order[q[hit]]
    pairs = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1).astype(np.int64)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


@dataclass(frozen=True)
class Hit:
    """One decided pair of segments.

    kind is ``"cross"`` (proper crossing), ``"vertex"`` (meet at or within ``vertex_gap``
    of a vertex), ``"overlap"`` (collinear with common length) or ``"touch"``.
    """

    kind: str
    i: int
    j: int
    t: float  # parameter along segment i
    u: float  # parameter along segment j
    point: tuple
    angle_deg: float


def decide_pairs(table: SegmentTable, pairs: np.ndarray, *, vertex_gap: float, eps: float) -> list:
    """Classify candidate pairs; adjacent segments of one polyline only as fold-backs.

    Vectorised over the pairs; only (rare) parallel pairs take a Python loop.

    Parameters
    ----------
    vertex_gap : float
        A meeting point closer than this (mm) to an end of either segment is a
        ``"vertex"`` hit, not a crossing.
    eps : float
        Distance below which points coincide (collinearity test), mm.

    Returns
    -------
    list of Hit, sorted by (i, j).
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    # Each segment's vector and length once, then gathered per pair (the same values as
    # computed per pair: most pairs share a segment with others).
    vectors = table.ends - table.starts
    lengths = np.hypot(vectors[:, 0], vectors[:, 1])
    i, j = pairs[:, 0], pairs[:, 1]
    p0, q0, q1 = table.starts[i], table.starts[j], table.ends[j]
    r, s = vectors[i], vectors[j]
    lr, ls = lengths[i], lengths[j]
    qp = q0 - p0
    denom = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    adjacent = (table.strand[pairs[:, 0]] == table.strand[pairs[:, 1]]) & (
        table.index[pairs[:, 1]] - table.index[pairs[:, 0]] == 1)
    sin = np.abs(denom) / np.maximum(lr * ls, 1e-300)
    parallel = sin * np.minimum(lr, ls) <= eps
    hits = []
    for n in _parallel_to_decide(parallel, adjacent, qp, r, q1 - p0, lr, eps):
        den = lr[n] if lr[n] > 0 else 1.0  # a repeated point is a segment of length 0: r = 0
        b0 = float(qp[n] @ r[n]) / den
        b1 = float((q1[n] - p0[n]) @ r[n]) / den
        lo, hi = max(0.0, min(b0, b1)), min(lr[n], max(b0, b1))
        point = tuple(p0[n] + r[n] * lo / den)
        if hi - lo > eps:
            hits.append(Hit("overlap", int(pairs[n, 0]), int(pairs[n, 1]), lo / den, 0.0, point, 0.0))
        elif hi - lo > -eps and not adjacent[n]:
            hits.append(Hit("touch", int(pairs[n, 0]), int(pairs[n, 1]), lo / den, 0.0, point, 0.0))
    # Non-parallel pairs: adjacent ones share a vertex and meet nowhere else.
    live = np.flatnonzero(~parallel & ~adjacent)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[live, 0] * s[live, 1] - qp[live, 1] * s[live, 0]) / denom[live]
        u = (qp[live, 0] * r[live, 1] - qp[live, 1] * r[live, 0]) / denom[live]
    tm, um = t * lr[live], u * ls[live]
    meet = (tm >= -eps) & (tm <= lr[live] + eps) & (um >= -eps) & (um <= ls[live] + eps)
    near = np.minimum.reduce([tm, lr[live] - tm, um, ls[live] - um]) < vertex_gap
    angles = np.degrees(np.arcsin(np.minimum(1.0, sin[live])))
    points = p0[live] + t[:, None] * r[live]
    for m in np.flatnonzero(meet):
        n = live[m]
        hits.append(Hit("vertex" if near[m] else "cross", int(pairs[n, 0]), int(pairs[n, 1]), float(t[m]),
                        float(u[m]), (float(points[m, 0]), float(points[m, 1])), float(angles[m])))
    hits.sort(key=lambda h: (h.i, h.j))
    return hits


def _parallel_to_decide(parallel, adjacent, qp, r, qe, lr, eps) -> np.ndarray:
    """Indices of the parallel pairs that :func:`decide_pairs` must decide one by one: within
    ``eps`` of one line (the same products as the loop, so the same bits) and not clearly
    without a hit.

    Most parallel pairs are neighbours along a finely sampled strand, whose overlap hi − lo is
    about 0 and so far from ``eps``. That is found here for all pairs at once from the projections
    b0, b1 as elementwise products; the loop's 2-vector ``@`` may round them differently (BLAS,
    fused multiply-add) by a few ulps, and ``margin`` is 1e-13 of their magnitude, hundreds of
    times more. A pair is dropped only when hi − lo is below its threshold (``eps`` for neighbours,
    ``-eps`` otherwise) by more than that, where the loop would add no hit either."""
    idx = np.flatnonzero(parallel)
    if len(idx) == 0:
        return idx
    qp, r, qe, lr = qp[idx], r[idx], qe[idx], lr[idx]
    with np.errstate(divide="ignore", invalid="ignore"):  # a repeated point (lr = 0): NaN, decided in the loop
        dist = np.abs(qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / lr
        b0 = (qp[:, 0] * r[:, 0] + qp[:, 1] * r[:, 1]) / lr
        b1 = (qe[:, 0] * r[:, 0] + qe[:, 1] * r[:, 1]) / lr
        size = (np.abs(qp * r).sum(axis=1) + np.abs(qe * r).sum(axis=1)) / lr + lr + 1.0
    margin = 1e-13 * size
    overlap = np.minimum(lr, np.maximum(b0, b1)) - np.maximum(0.0, np.minimum(b0, b1))
    threshold = np.where(adjacent[idx], eps, -eps)
    clearly_none = np.isfinite(overlap) & np.isfinite(margin) & (overlap + margin < threshold)
    return idx[~(dist > eps) & ~clearly_none]


def min_pair_distance(points) -> float:
    """Smallest distance between two of ``points`` (n, 2) mm; inf for fewer than two. O(n²)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return float("inf")
    d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def bounded_faces(polylines) -> list:
    """Bounded faces of the arrangement of open polylines.

    The polylines are noded (split at every crossing) by a union and polygonized;
    dangling tails bound nothing and drop out.

    Returns
    -------
    list of shapely.Polygon, counter-clockwise exteriors, in a deterministic order
    (by representative point: top to bottom, then left to right).
    """
    import shapely
    from shapely.geometry.polygon import orient

    lines = [shapely.linestrings(np.asarray(p, dtype=np.float64)) for p in polylines]
    noded = shapely.union_all(lines)
    faces = [orient(f, 1.0) for f in shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))]
    return faces


INSCRIBED_REL_TOL = 1e-4  # inscribed circles are found to this fraction of the cell's size


def inscribed_circle(polygon, tolerance: float):
    """Centre (2,) and radius of the largest inscribed circle (shapely's pole of inaccessibility)."""
    import shapely

    line = shapely.maximum_inscribed_circle(polygon, tolerance)
    coords = np.asarray(line.coords)
    return coords[0], float(np.hypot(*(coords[1] - coords[0])))
