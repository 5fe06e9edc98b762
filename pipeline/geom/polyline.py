"""Polylines: arc length, sub-curves, resampling. Pure numpy.

A polyline is ``points : (n, 2) float`` (mm unless stated), n ≥ 2, open.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.grid import steps


def frozen(array) -> np.ndarray:
    """A read-only float64 copy (artifacts are immutable)."""
    out = np.array(array, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


def segment_lengths(points) -> np.ndarray:
    """(n - 1,) float: length of each segment."""
    pts = np.asarray(points, dtype=np.float64)
    return np.hypot(*(pts[1:] - pts[:-1]).T)


def cumulative_length(points) -> np.ndarray:
    """(n,) float: arc length at each vertex, starting at 0."""
    return np.concatenate(([0.0], np.cumsum(segment_lengths(points))))


def polyline_length(points) -> float:
    """Total length of the polyline."""
    return float(segment_lengths(points).sum())


def point_at(points, cum, s: float) -> np.ndarray:
    """(2,) float: the point at arc length ``s`` (clamped to the ends)."""
    pts = np.asarray(points, dtype=np.float64)
    s = float(np.clip(s, 0.0, cum[-1]))
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pts) - 2))
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 0 else (s - cum[i]) / seg
    return pts[i] + t * (pts[i + 1] - pts[i])


def sub_polyline(points, cum, s0: float, s1: float) -> np.ndarray:
    """(k, 2) float: the part of the polyline between arc lengths ``s0 < s1``."""
    pts = np.asarray(points, dtype=np.float64)
    s0, s1 = max(0.0, s0), min(float(cum[-1]), s1)
    if s1 <= s0:
        return np.empty((0, 2))
    inner = pts[(cum > s0) & (cum < s1)]
    return np.vstack([point_at(pts, cum, s0), inner, point_at(pts, cum, s1)])


def cut_intervals(points, cum, gaps) -> list:
    """The polyline with arc-length intervals removed.

    Parameters
    ----------
    gaps : iterable of (s0, s1)
        Intervals to leave out (e.g. around under-crossings for a drawing).

    Returns
    -------
    list of (k, 2) float arrays, in order along the curve.
    """
    pieces, start = [], 0.0
    for s0, s1 in sorted(gaps):
        if s0 > start:
            pieces.append(sub_polyline(points, cum, start, s0))
        start = max(start, s1)
    if start < cum[-1]:
        pieces.append(sub_polyline(points, cum, start, float(cum[-1])))
    return [p for p in pieces if len(p) >= 2]


def direction_at(points, cum, s: float) -> np.ndarray:
    """(2,) float unit tangent of the segment containing arc length ``s``."""
    pts = np.asarray(points, dtype=np.float64)
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pts) - 2))
    d = pts[i + 1] - pts[i]
    return d / np.hypot(*d)


def polyline_distance(points, point) -> float:
    """Distance from ``point`` (2,) to the polyline ``points`` (n, 2), mm."""
    pts = np.asarray(points, dtype=np.float64)
    p = np.asarray(point, dtype=np.float64)
    a = pts[:-1]
    ab = pts[1:] - a
    return _least_distance(a, ab, np.einsum("ij,ij->i", ab, ab), p)


def _least_distance(a, ab, denom, p) -> float:
    """Least distance (mm) from ``p`` to the segments a[j] → a[j] + ab[j] (``denom``: their
    squared lengths): :func:`polyline_distance` and :meth:`Segments.distance` alike."""
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * ab - p).T)))


class Segments:
    """The segments of several polylines, for many distance tests near given points.

    ``within(lo, hi, reach)`` picks the segments whose bounding boxes come within ``reach``
    (mm, per axis) of the box [lo, hi]; every other segment is farther than ``reach`` from
    any point of that box. ``distance(point, picked)`` is then the least distance to the
    picked segments (inf if none), each segment's the one :func:`polyline_distance` computes,
    so a test ``distance ≥ d`` with ``reach`` above ``d`` decides as over all the segments
    does, at the cost of the segments near the box."""

    def __init__(self, polylines):
        pts = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines]
        self.a = np.vstack([p[:-1] for p in pts] + [np.zeros((0, 2))])   # a lone point has no segment
        b = np.vstack([p[1:] for p in pts] + [np.zeros((0, 2))])
        self.ab = b - self.a
        self.denom = np.einsum("ij,ij->i", self.ab, self.ab)
        self.lo, self.hi = np.minimum(self.a, b), np.maximum(self.a, b)

    def within(self, lo, hi, reach: float) -> np.ndarray:
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        return np.flatnonzero(np.all((self.lo <= hi + reach) & (self.hi >= lo - reach), axis=1))

    def distance(self, point, picked) -> float:
        if not len(picked):
            return math.inf
        return _least_distance(self.a[picked], self.ab[picked], self.denom[picked],
                               np.asarray(point, dtype=np.float64))


def resample(points, spacing: float) -> np.ndarray:
    """(k, 2) the polyline with points inserted so no two neighbours are more than
    ``spacing`` apart (the original vertices kept)."""
    pts = np.asarray(points, dtype=np.float64)
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = steps(math.sqrt(float((b - a) @ (b - a))), spacing)  # counts decided on the grid
        out.append(a + np.arange(1, n + 1)[:, None] / n * (b - a))
    return np.vstack(out)
