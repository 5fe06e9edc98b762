"""Deformations of the layout that keep its topology: per-unit scalings and ramps.

A compound knot is scaled about one centre per atomic knot unit so that units
keep their spacing (DESIGN §2): a strand point in a unit's stretch of string moves
with that unit; between units (bridges) and along the tails the displacement is
interpolated linearly in arc length, so the strand stays continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geom.polyline import cumulative_length


@dataclass(frozen=True)
class UnitScaling:
    """Scaling by ``factor`` about ``centre`` of the strand stretch [s0, s1] (mm)."""

    strand: int
    s0: float
    s1: float
    centre: tuple
    factor: float

    def apply(self, points) -> np.ndarray:
        c = np.asarray(self.centre)
        return c + (np.asarray(points, dtype=np.float64) - c) * self.factor


def displacements(points, spans) -> np.ndarray:
    """(n, 2) displacement of every strand point under per-unit scalings.

    Parameters
    ----------
    points : (n, 2) float, mm
    spans : list of UnitScaling for this strand, any order (non-overlapping).

    Inside a span a point moves with its unit; between spans, and beyond the
    first and last, the displacement is linear in arc length between the
    neighbouring spans' end displacements (constant past the ends).
    """
    pts = np.asarray(points, dtype=np.float64)
    if not spans:
        return np.zeros_like(pts)
    cum = cumulative_length(pts)
    spans = sorted(spans, key=lambda u: u.s0)
    # Knots of a piecewise-linear (in s) displacement field, plus exact inside spans.
    out = np.empty_like(pts)
    inside = np.zeros(len(pts), dtype=bool)
    for u in spans:
        m = (cum >= u.s0) & (cum <= u.s1)
        out[m] = u.apply(pts[m]) - pts[m]
        inside |= m
    knots_s, knots_d = [], []
    for u in spans:
        for s in (u.s0, u.s1):
            p = _point_at(pts, cum, s)
            knots_s.append(s)
            knots_d.append(u.apply(p) - p)
    knots_s = np.asarray(knots_s)
    knots_d = np.asarray(knots_d)
    rest = ~inside
    for axis in range(2):
        out[rest, axis] = np.interp(cum[rest], knots_s, knots_d[:, axis])
    return out


def _point_at(pts, cum, s):
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pts) - 2))
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 0 else (s - cum[i]) / seg
    return pts[i] + t * (pts[i + 1] - pts[i])


def ramp_translation(points, s0: float, s1: float, offset) -> np.ndarray:
    """The strand with every point past arc length ``s1`` moved by ``offset`` (2,) mm,
    the stretch [s0, s1] ramped linearly from 0 to ``offset``."""
    pts = np.asarray(points, dtype=np.float64)
    cum = cumulative_length(pts)
    w = np.clip((cum - s0) / max(s1 - s0, 1e-12), 0.0, 1.0)
    return pts + w[:, None] * np.asarray(offset, dtype=np.float64)
