"""Point-obstacle combinatorics for :mod:`pipeline.geom.taut.path`.

Three pieces, all exact in their decisions (every branch is taken on the sign
of an orientation determinant that is certified or recomputed in rationals):

* :func:`orient` / :func:`orient_many` -- the orientation predicate with
  Shewchuk's static float filter (``|det| > CCW_ERRBOUND * (|l| + |r|)``,
  Shewchuk 1997, "Adaptive precision floating-point arithmetic and fast robust
  geometric predicates") and an exact :class:`fractions.Fraction` fallback.
* :func:`pipeline.geom.taut.word.homotopy_word` (its own module) -- the reduced word
  of a path in the free group on the punctures, read from crossings with upward rays.
  Cost O((n + m) log m + w log w) for ``n`` vertices, ``m`` punctures and ``w`` raw
  crossings, plus O(w) free reduction (:func:`free_reduce`, here).
* :func:`point_geodesic` -- the shortest path homotopic to a polyline in the
  plane minus finitely many points: walk the polyline through a Delaunay
  triangulation of the points (plus a far frame), freely reduce the crossed
  edges to a *sleeve* (a triangulated disc immersed in the plane, i.e. the
  relevant part of the universal cover), and run the funnel algorithm of
  Lee & Preparata (1984, "Euclidean shortest paths in the presence of
  rectilinear barriers", Networks 14) on it, as in Hershberger & Snoeyink
  (1994, "Computing minimum length paths of a given homotopy class", CGTA 4).
  Cost O(E) for the walk (E = triangle edges crossed by the polyline, at most
  O(n*m), typically O(n + m)), O(K) for the funnel over the K-triangle sleeve.
  The funnel only uses local orientation tests between consecutive chain
  edges, so it is correct on immersed sleeves, which is what makes windings
  (a sleeve that fans around one point more than 2 pi) work.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

__all__ = ["CCW_ERRBOUND", "orient", "orient_many", "free_reduce", "point_geodesic"]

#: Shewchuk's ccwerrboundA: if |det| exceeds this times (|l| + |r|) the float
#: sign of ``l - r`` is the exact sign of the orientation determinant.
CCW_ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53

_P_ID, _Q_ID = -1, -2  # vertex ids of the path's endpoints in the funnel


def _orient_exact(ax, ay, bx, by, cx, cy) -> float:
    """Exact sign (-1.0, 0.0, 1.0) of the orientation determinant (rationals)."""
    fax, fay = Fraction(ax), Fraction(ay)
    det = (Fraction(bx) - fax) * (Fraction(cy) - fay) - (Fraction(by) - fay) * (Fraction(cx) - fax)
    return float((det > 0) - (det < 0))


def orient(ax, ay, bx, by, cx, cy) -> float:
    """Orientation of the triangle (a, b, c), with a certified sign.

    Parameters
    ----------
    ax, ay, bx, by, cx, cy : float
        Coordinates, mm.

    Returns
    -------
    float
        Positive if c lies left of the directed line a->b (ccw turn), negative
        if right, 0.0 if collinear.  The magnitude is twice the signed area
        when the float filter certifies it, else +-1.0 / 0.0 from the exact
        rational evaluation; only the sign is meaningful to callers.
    """
    l = (bx - ax) * (cy - ay)
    r = (by - ay) * (cx - ax)
    det = l - r
    if abs(det) > CCW_ERRBOUND * (abs(l) + abs(r)):
        return det
    return _orient_exact(ax, ay, bx, by, cx, cy)


def orient_many(a, b, c) -> np.ndarray:
    """Vectorised :func:`orient` over broadcast ``(..., 2)`` float arrays (mm).

    Returns a float array of the broadcast shape whose signs are exact;
    uncertified entries (rare) are redone one by one in rationals.
    """
    a, b, c = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float))
    l = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
    r = (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
    det = l - r
    unsure = ~(np.abs(det) > CCW_ERRBOUND * (np.abs(l) + np.abs(r)))
    if unsure.any():
        det = det.copy()
        # Two equal points make the determinant exactly 0 (what the rationals give), as when a
        # loop is routed through the centre it winds about: no Fraction needed for those.
        same = (np.all(a == b, axis=-1) | np.all(b == c, axis=-1) | np.all(a == c, axis=-1)) & unsure
        det[same] = 0.0
        for idx in zip(*np.nonzero(unsure & ~same)):
            det[idx] = _orient_exact(*a[idx], *b[idx], *c[idx])
    return det


def free_reduce(letters) -> tuple:
    """Freely reduce a word of ``(generator, +-1)`` letters (cancel x x^-1). O(len)."""
    out: list = []
    for g, e in letters:
        if out and out[-1][0] == g and out[-1][1] == -e:
            out.pop()
        else:
            out.append((g, e))
    return tuple(out)


# --------------------------------------------------------------------------- #
# Triangulation, walk, sleeve                                                  #
# --------------------------------------------------------------------------- #


def _mesh(centres: np.ndarray, points: np.ndarray):
    """Delaunay triangulation of the centres plus a far square frame.

    Returns ``(X, simplices, neighbours)`` (nested lists) with simplices made ccw (their
    neighbour columns permuted alike), X the list of vertex coordinates.  The
    frame keeps every polyline point strictly inside the hull; its corners
    are ids ``m .. m+3``; :func:`pipeline.geom.taut.triangulation.frame_triangulation`
    (GEOS's, checked, else Qhull's) with every triangle's orientation checked exactly.
    """
    from pipeline.geom.taut.triangulation import frame_triangulation

    allpts = np.vstack([points, centres]) if len(centres) else points
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    mid = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) + 1.0
    corners = mid + 8.0 * half * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    pts = np.vstack([centres, corners]) if len(centres) else corners
    simp, neigh = frame_triangulation(pts)
    return pts.tolist(), simp.tolist(), neigh.tolist()


def _inside_closed(X, tri_v, p) -> bool:
    a, b, c = (X[v] for v in tri_v)
    return (orient(*a, *b, *p) >= 0 and orient(*b, *c, *p) >= 0 and orient(*c, *a, *p) >= 0)


def _locate(X, S, p) -> int:
    """Index of a triangle whose closure contains p (float prefilter, exact check).

    Vectorised over all triangles (O(T)); cheaper than Qhull's point location,
    whose first call pays a large one-off set-up cost.
    """
    V = np.asarray(X)[np.asarray(S)]  # (T, 3, 2)
    q = np.asarray(p, dtype=float)
    e0, e1 = V, np.roll(V, -1, axis=1)
    o = (e1[..., 0] - e0[..., 0]) * (q[1] - e0[..., 1]) - (e1[..., 1] - e0[..., 1]) * (q[0] - e0[..., 0])
    order = np.argsort(-o.min(axis=1), kind="stable")  # most clearly inside first
    for t in order.tolist():
        if _inside_closed(X, S[t], p):
            return t
    raise RuntimeError(f"point {tuple(p)} not inside the triangulation frame")


def _certain_in(V, pts, guess) -> np.ndarray:
    """(n,) int: ``guess[i]`` where point i certainly lies inside that triangle of ``V`` (T, 3, 2)
    — all three orientations against its edges pass the float filter of :func:`orient` and are
    positive — else -1 (a guess of -1 gives -1)."""
    valid = guess >= 0
    W = V[np.where(valid, guess, 0)]                                     # (n, 3, 2)
    ok = valid.copy()
    for u, v in ((1, 2), (2, 0), (0, 1)):
        ax, ay, bx, by = W[:, u, 0], W[:, u, 1], W[:, v, 0], W[:, v, 1]
        l = (bx - ax) * (pts[:, 1] - ay)
        r = (by - ay) * (pts[:, 0] - ax)
        det = l - r
        ok &= (det > 0) & (np.abs(det) > CCW_ERRBOUND * (np.abs(l) + np.abs(r)))
    return np.where(ok, guess, -1)


def _certain_any(V, pts) -> np.ndarray:
    """(n,) int: a triangle of ``V`` that certainly holds each point (as :func:`_certain_in`),
    testing every triangle, or -1."""
    out = np.full(len(pts), -1, dtype=np.int64)
    step = max(1, 200_000 // max(1, len(V)))
    for lo in range(0, len(pts), step):
        q = pts[lo:lo + step]
        ok = np.ones((len(q), len(V)), dtype=bool)
        for u, v in ((1, 2), (2, 0), (0, 1)):
            ax, ay, bx, by = V[:, u, 0], V[:, u, 1], V[:, v, 0], V[:, v, 1]
            l = (bx - ax)[None, :] * (q[:, 1, None] - ay[None, :])
            r = (by - ay)[None, :] * (q[:, 0, None] - ax[None, :])
            det = l - r
            ok &= (det > 0) & (np.abs(det) > CCW_ERRBOUND * (np.abs(l) + np.abs(r)))
        hit = ok.any(axis=1)
        out[lo:lo + step][hit] = ok[hit].argmax(axis=1)
    return out


def _certain_triangles(X, S, pts, every: int = 8) -> np.ndarray:
    """(n,) int: for each point of ``pts`` (n, 2), a triangle of ``S`` that certainly holds it in its
    interior (:func:`_certain_in`), or -1 — a -1 only costs the walk a step, so not every such
    triangle need be found.

    Every ``every``-th point is tested against all triangles; each point then tries the triangle
    of the sampled point before it and, failing that, of the one after (a string runs through
    few triangles), so the cost is O(n·T/every + n) rather than O(n·T)."""
    V = np.asarray(X, dtype=np.float64)[np.asarray(S, dtype=np.int64)]   # (T, 3, 2)
    n = len(pts)
    if n <= 4 * every:
        return _certain_any(V, pts)
    sampled = _certain_any(V, pts[::every])
    before = np.repeat(sampled, every)[:n]
    after = np.repeat(np.r_[sampled[1:], sampled[-1:]], every)[:n]
    out = _certain_in(V, pts, before)
    miss = np.flatnonzero(out < 0)
    out[miss] = _certain_in(V, pts[miss], after[miss])
    return out


def _sleeve(X, S, N, points) -> list[int]:
    """Freely reduced sequence of triangles the polyline passes through.

    Straight-line walk (visibility walk along each segment, exact predicates).
    A segment leaving triangle t through edge j is pushed as the neighbour;
    stepping straight back across the edge just crossed pops it instead, which
    is free reduction of the edge-crossing word.

    A segment whose end is certainly inside the current triangle changes nothing (the walk's
    first three orientations are positive and certified), and most segments of a finely sampled
    string are such: each end point's certain triangle is found for all points at once
    (:func:`_certain_triangles`, the same filtered signs) and such segments are skipped; only
    the others walk.

    Nor are such segments visited one by one: a segment whose two ends are certainly in one
    triangle starts where the walk left the one before it — the only triangle whose closure
    holds its start — so it is skipped, and only the segments where the certain triangle
    changes or is unknown are looked at (a few per triangle crossed, not every sample).
    """
    arr = np.asarray(points, dtype=np.float64)
    t = _locate(X, S, arr[0].tolist())
    stack = [t]
    cap = 4 * len(S) + 16
    tri = _certain_triangles(X, S, arr)
    certain = tri.tolist()
    changes = np.flatnonzero((tri[1:] != tri[:-1]) | (tri[1:] < 0) | (tri[:-1] < 0))
    for k in changes.tolist():
        if certain[k + 1] == t:
            continue
        a, b = arr[k].tolist(), arr[k + 1].tolist()
        for _ in range(cap):
            v = S[t]
            x0, x1, x2 = X[v[0]], X[v[1]], X[v[2]]
            o = (orient(*x1, *x2, *b), orient(*x2, *x0, *b), orient(*x0, *x1, *b))
            out = [j for j in range(3) if o[j] < 0]
            if not out:
                break  # b is in the closed triangle: the half-open rule keeps it here
            if len(out) == 1:
                j = out[0]
            else:
                # Beyond two edges: they share vertex kk; the ray passes on one side of it.
                kk = 3 - out[0] - out[1]
                s = orient(*a, *b, *X[v[kk]])
                if s == 0:
                    raise ValueError("polyline passes exactly through a disc centre")
                j = (kk + 1) % 3 if s > 0 else (kk + 2) % 3
            nt = N[t][j]
            if nt < 0:
                raise RuntimeError("walk left the triangulation frame")
            if len(stack) >= 2 and stack[-2] == nt:
                stack.pop()
            else:
                stack.append(nt)
            t = nt
        else:
            raise RuntimeError("triangulation walk did not terminate")
    return stack


def _portals(S, N, sleeve) -> list:
    """Portal i (1..K) = (left, right) vertex ids of the edge between sleeve[i-1], sleeve[i]."""
    portals = [None]
    for t0, t1 in zip(sleeve[:-1], sleeve[1:]):
        j = N[t0].index(t1)
        v = S[t0]
        # Leaving a ccw triangle through the edge opposite v[j]: v[j+1] is on the right.
        portals.append((v[(j + 2) % 3], v[(j + 1) % 3]))
    return portals


def _funnel(xy, portals, n_portals):
    """Funnel algorithm (deque form) on the sleeve's portals.

    Chains hold ``(vertex id, portal index where it was added)``; the apex is
    ``left[0] == right[0]``.  Collinear vertices are kept as (zero-turn) bends,
    so the side on which the class passes them is never lost.

    Returns ``[(vid, portal_index, sigma)]`` from P to Q; sigma = +1 for a
    vertex on the left of the path (ccw bend), -1 on the right.
    """
    path = [(_P_ID, 0, 0)]
    left = [(_P_ID, 0)]
    right = [(_P_ID, 0)]

    def o3(u, v, w):
        return orient(*xy(u), *xy(v), *xy(w))

    def add_left(v, i):
        nonlocal left, right
        while len(left) >= 2 and o3(left[-2][0], left[-1][0], v) < 0:
            left.pop()
        if len(left) == 1:
            k = 0  # the apex walks along the right chain while v is not strictly left of it
            while k + 1 < len(right) and o3(right[k][0], right[k + 1][0], v) <= 0:
                k += 1
                path.append((right[k][0], right[k][1], -1))
            if k:
                right = right[k:]
            left = [right[0]]
        left.append((v, i))

    def add_right(v, i):
        nonlocal left, right
        while len(right) >= 2 and o3(right[-2][0], right[-1][0], v) > 0:
            right.pop()
        if len(right) == 1:
            k = 0
            while k + 1 < len(left) and o3(left[k][0], left[k + 1][0], v) >= 0:
                k += 1
                path.append((left[k][0], left[k][1], 1))
            if k:
                left = left[k:]
            right = [left[0]]
        right.append((v, i))

    for i in range(1, n_portals + 1):
        l, r = portals[i]
        if l != left[-1][0]:
            add_left(l, i)
        if r != right[-1][0]:
            add_right(r, i)
    add_left(_Q_ID, n_portals + 1)
    path.extend((vid, idx, 1) for vid, idx in left[1:-1])
    path.append((_Q_ID, n_portals + 1, 0))
    return path


def _angle(ax, ay, bx, by) -> float:
    """Signed angle (rad, in (-pi, pi]) rotating vector a onto vector b."""
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)


def point_geodesic(points, centres):
    """Shortest path homotopic to ``points`` in the plane minus ``centres``.

    Parameters
    ----------
    points : (n, 2) float, mm
        Polyline; must avoid the centres (endpoints fixed).
    centres : (m, 2) float, mm
        Point obstacles.

    Returns
    -------
    list of (int, int, float)
        The bends in path order, ``(centre index, sigma, theta)``: sigma = +1
        when the path passes with the centre on its left (turns left / ccw),
        -1 on its right; theta is the signed total turning angle (rad) at the
        bend, including whole extra turns when the path winds around it
        (|theta| may exceed 2 pi; theta = 0 for a collinear pass-through, whose
        sigma still records the side required by the homotopy class).

    Notes
    -----
    The turning is measured through the fan of sleeve triangles around the
    bend vertex: the direction from the vertex rotates from "towards the
    previous bend" to "towards the next bend" through that fan by Phi
    (|Phi| >= pi), each step within one triangle's corner (< pi, so atan2 is
    unambiguous), and theta = Phi - sigma*pi.
    """
    P = np.asarray(points, dtype=float)
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    m = len(C)
    X, S, N = _mesh(C, P)
    sleeve = _sleeve(X, S, N, P)
    portals = _portals(S, N, sleeve)
    p0, q0 = tuple(P[0].tolist()), tuple(P[-1].tolist())

    def xy(vid):
        if vid == _P_ID:
            return p0
        if vid == _Q_ID:
            return q0
        return X[vid]

    path = _funnel(xy, portals, len(sleeve) - 1)
    tris = [set(S[t]) for t in sleeve]
    bends = []
    for q in range(1, len(path) - 1):
        c, i, sigma = path[q]
        if c >= m:
            raise RuntimeError("point geodesic bent around the triangulation frame")
        e = i - 1
        while e > 0 and c in tris[e - 1]:
            e -= 1
        f = i
        while f + 1 < len(tris) and c in tris[f + 1]:
            f += 1
        cx, cy = X[c]
        dirs = [xy(path[q - 1][0])]
        for j in range(e + 1, f + 1):
            lj, rj = portals[j]
            dirs.append(X[rj] if lj == c else X[lj])
        dirs.append(xy(path[q + 1][0]))
        phi = 0.0
        for (ax, ay), (bx, by) in zip(dirs[:-1], dirs[1:]):
            phi += _angle(ax - cx, ay - cy, bx - cx, by - cy)
        bends.append((c, sigma, phi - sigma * math.pi))
    return bends
