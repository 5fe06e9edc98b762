"""Bends of a centreline judged by turning angle, and smoothing that honours them.

A channel's bends must honour the bend radius R (DESIGN §5 "The channel can be
filled": a string blown by air snags on kinks). For a polyline the honest measure is
turning, not a circumradius read off three samples: over any stretch of length ℓ the
centreline may turn by at most what a circle of radius R turns over the same chords.
At a vertex i, between segments of lengths Lᵢ₋₁ and Lᵢ, that is

    |θᵢ| ≤ 2·asin(min(1, ℓᵢ / 2R)) + ε,    ℓᵢ = (Lᵢ₋₁ + Lᵢ) / 2,

and since the ℓᵢ of consecutive vertices tile a stretch from one segment's midpoint to
another's, the vertex bound gives the stretch bound (turning ≤ ℓ/R + ε per vertex in
it). Verify (:func:`bend_excess`) judges every stretch between two vertices, not just
every vertex, as the issue of a polyline's concentrated turns demands: over a stretch
of length ℓ the centreline may turn by ℓ / 0.99R + ε. A polyline sampling a radius-R
circle at chords c turns by ℓ/R plus one vertex's 2·asin(c/2R) over any stretch
(both end vertices count), so ε is that one vertex's turn at the written sampling
(:func:`sample_turn`; 0.083 rad for 0.5 mm chords at R = 6 mm), and the 1 %
(``CHORD_SLACK``) covers 2·asin(c/2R) > c/R for chords up to 0.49 R. A kink is a
vertex that turns more than one sample of a radius-R bend would.

:func:`bend_limited` smooths a plan polyline until every vertex meets the bound, by
local Laplacian steps (Taubin 1995's λ step, applied only where the bound fails and
around it), so kinks of a traced drawing become arcs of radius ≥ R and the rest of the
curve stays where it was. Cost: O(n) once, then per sweep O(m log m) for the m vertices
around the failing ones (only their segments and turns are recomputed), O(k²) sweeps for
a kink spread over k samples (k ≈ θR/h); a sweep that moves nothing (a failing vertex
held between pins) ends the smoothing, since every later sweep would be the same.
"""

from __future__ import annotations

import math

import numpy as np

CHORD_SLACK = 0.99  # judge at 0.99 R: covers chords up to 0.49 R of a radius-R circle


def vertex_turns(points) -> tuple:
    """Signed turning angle (rad) at each interior vertex and its share ℓ (mm) of the
    curve; zero-length segments are dropped first.

    Parameters
    ----------
    points : (n, 2) or (n, 3) float, mm

    Returns
    -------
    turns : (k,) float, rad — unsigned for 3D polylines
    shares : (k,) float, mm — (Lᵢ₋₁ + Lᵢ) / 2
    at : (k, d) float — the vertices
    """
    p = np.asarray(points, dtype=np.float64)
    d = np.diff(p, axis=0)
    length = np.sqrt((d * d).sum(axis=1))
    keep = np.r_[True, length > 1e-9]
    p = p[keep]
    d = np.diff(p, axis=0)
    length = np.sqrt((d * d).sum(axis=1))
    if len(d) < 2:
        return np.zeros(0), np.zeros(0), p[:0]
    u = d / length[:, None]
    a, b = u[:-1], u[1:]
    dot = np.clip((a * b).sum(axis=1), -1.0, 1.0)
    if p.shape[1] == 2:
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        turns = np.arctan2(cross, dot)
    else:
        c = np.cross(a, b)
        turns = np.arctan2(np.sqrt((c * c).sum(axis=1)), dot)
    shares = (length[:-1] + length[1:]) / 2
    return turns, shares, p[1:-1]


def allowed_turn(shares, radius_mm: float) -> np.ndarray:
    """Largest turning (rad) a radius-``radius_mm`` circle makes over chords ``shares``."""
    x = np.minimum(1.0, np.asarray(shares, dtype=np.float64) / (2.0 * radius_mm))
    return 2.0 * np.arcsin(x)


def bend_excess(points, radius_mm: float) -> tuple:
    """How far a polyline's worst stretch turns beyond what radius ``radius_mm`` allows.

    Over the stretch from vertex i to vertex j (i ≤ j, both included) the centreline
    turns by Cⱼ₊₁ − Cᵢ (C: the running sum of vertex turns, signed in plan, absolute
    in 3D) over the length Sⱼ − Sᵢ between them. With g = Cⱼ₊₁ − Sⱼ/R′ and
    h = Cᵢ − Sᵢ/R′ the stretch's excess is gⱼ − hᵢ, so the worst of all O(n²)
    stretches is one pass with a running minimum: O(n). R′ = ``CHORD_SLACK`` · R.

    Compare the result with :func:`sample_turn` of the polyline's sample spacing: a
    polyline that samples a radius-R circle at chords c turns by ℓ/R plus one vertex's
    2·asin(c/2R) over any stretch, however it is subdivided.

    Returns
    -------
    excess : float, rad
        max over stretches of (turning − length / R′).
    at : (d,) float or None
        The vertex in the middle of the worst stretch.
    radius : float, mm
        The worst stretch's length over its turning (0 for a kink at one vertex).
    """
    turns, shares, at = vertex_turns(points)
    if not len(turns):
        return 0.0, None, math.inf
    p = np.asarray(points, dtype=np.float64)
    d = np.diff(p, axis=0)
    length = np.sqrt((d * d).sum(axis=1))
    length = length[length > 1e-9]
    s = np.cumsum(length)[:-1]  # arc position of each interior vertex
    limit = CHORD_SLACK * radius_mm
    best = (-math.inf, 0, 0)
    for sense in ((turns, -turns) if p.shape[1] == 2 else (turns,)):
        c = np.concatenate([[0.0], np.cumsum(sense)])
        g = c[1:] - s / limit
        h = c[:-1] - s / limit
        low, arg = np.minimum.accumulate(h), _running_argmin(h)
        gain = np.rint((g - low) * 1e9) / 1e9  # ties on a 1e-9 rad grid: noise cannot pick another stretch
        j = int(np.argmax(gain))
        if gain[j] > best[0]:
            best = (float(gain[j]), int(arg[j]), j)
    excess, i, j = best
    turn = abs(float(np.sum(turns[i:j + 1])))
    radius = float((s[j] - s[i]) / turn) if turn > 0 else math.inf
    return excess, at[(i + j) // 2], radius


def sample_turn(spacing_mm: float, radius_mm: float) -> float:
    """The turning (rad) of one vertex of a radius-``radius_mm`` circle sampled at
    chords ``spacing_mm``: the ε of :func:`bend_excess` for that sampling."""
    return 2.0 * math.asin(min(1.0, spacing_mm / (2.0 * radius_mm)))


def _running_argmin(f):
    """Index of the running minimum of ``f`` at each position."""
    out = np.zeros(len(f), dtype=np.int64)
    best = 0
    for k in range(1, len(f)):
        if f[k] < f[best]:
            best = k
        out[k] = best
    return out


def _over_turned(p, at, radius_mm: float) -> np.ndarray:
    """(len(at),) bool: whether interior vertex ``at`` of polyline ``p`` turns by more than
    a radius-``radius_mm`` circle over its share of the curve (:func:`allowed_turn`)."""
    a, b = p[at] - p[at - 1], p[at + 1] - p[at]
    la, lb = np.sqrt((a * a).sum(axis=1)), np.sqrt((b * b).sum(axis=1))
    ua, ub = a / la[:, None], b / lb[:, None]
    cross = ua[:, 0] * ub[:, 1] - ua[:, 1] * ub[:, 0]
    dot = (ua * ub).sum(axis=1)
    return np.abs(np.arctan2(cross, dot)) > allowed_turn((la + lb) / 2, radius_mm)


def bend_limited(points, radius_mm: float, *, fixed=2, pins=(), margin=1.03, max_sweeps=4000) -> np.ndarray:
    """The polyline with its kinks smoothed to bends of radius ≥ ``radius_mm``.

    Parameters
    ----------
    points : (n, 2) float, mm
        Densely sampled (≈ 0.5 mm); the first and last ``fixed`` points stay put.
    radius_mm : float
        The bend radius R to honour.
    pins : sequence of (2,) float, mm
        Points the curve must pass through (vertical sections): the nearest sample to
        each moves onto it and stays put.
    margin : float
        Smooth to ``margin`` × R, so the result meets R with room for the grid.

    Returns
    -------
    (n, 2) float, mm
        Meeting :func:`bend_excess` ≤ ``TURN_EPS_RAD`` at ``radius_mm``, unless a
        stretch turns more than a circle of that radius could in its length (a loop
        too tight for the channel); the caller checks.
    """
    p = np.array(points, dtype=np.float64)
    n = len(p)
    if n < 2 * fixed + 3:
        return p
    target = radius_mm * margin
    frozen_at = np.zeros(n, dtype=bool)
    frozen_at[:fixed] = frozen_at[n - fixed:] = True
    for q in pins:
        k = int(np.argmin(np.hypot(p[:, 0] - q[0], p[:, 1] - q[1])))
        p[k] = q  # through the pin itself, not just near it
        frozen_at[k] = True
    d = np.diff(p, axis=0)
    if np.any(np.sqrt((d * d).sum(axis=1)) < 1e-9):
        return p
    bad = np.zeros(n, dtype=bool)  # per vertex: its turn exceeds the bound (interior vertices only)
    interior = np.arange(1, n - 1)
    bad[interior] = _over_turned(p, interior, target)
    for _ in range(max_sweeps):
        if not bad.any():
            break
        move = np.zeros(n, dtype=bool)
        idx = np.flatnonzero(bad)
        for off in (-2, -1, 0, 1, 2):
            j = idx + off
            move[j[(j >= 0) & (j < n)]] = True
        move &= ~frozen_at
        if not move.any():
            break
        k = np.flatnonzero(move)
        # the midpoints of the neighbours, as of before the sweep (0 at the two ends)
        mid = np.zeros((len(k), 2))
        inner = (k > 0) & (k < n - 1)
        mid[inner] = (p[k[inner] - 1] + p[k[inner] + 1]) / 2
        before = p[k]
        p[k] += 0.5 * (mid - p[k])
        if np.array_equal(p[k], before):
            break  # a fixed point (a bad vertex between pins): every later sweep is this one
        # only the segments and turns next to a moved vertex change
        seg = np.unique(np.concatenate([k - 1, k]))
        seg = seg[(seg >= 0) & (seg < n - 1)]
        d = p[seg + 1] - p[seg]
        if np.any(np.sqrt((d * d).sum(axis=1)) < 1e-9):
            break
        near = np.unique(np.concatenate([k - 1, k, k + 1]))
        near = near[(near >= 1) & (near <= n - 2)]
        bad[near] = _over_turned(p, near, target)
    return p
