"""Self-intersections of a mesh as written: pairs of triangles that meet other than at
the vertices and edges they share, decided with exact orientation predicates
(:mod:`pipeline.geom.meshcheck`'s). Used by verify on every part's read-back bytes, and
by the writer (:func:`pipeline.geom.solid.canonical_mesh`) to find folded slivers.

Deterministic (stable sorts, ties broken by index) and vectorised: no Python loop over
triangles. Vertices ``(n, 3)`` are rounded to float32 (the STL's precision), triangles
``(m, 3)`` integer indices.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pipeline.geom.meshcheck import (_all3, _dominant, _dot, _drop_axis, _max3, _max3s, _min3, _min3s, _overlap_pairs,
                                     _same, orient2d, orient3d)


def self_intersections(vertices, triangles, limit: int = 1000, *, chunk: int = 200_000, among=None) -> np.ndarray:
    """Pairs of triangles that meet anywhere other than at the vertices and edges they share.

    Two triangles with no common vertex intersect when they share any point (touching
    counts). Two that share one vertex intersect when they share another point too; two
    that share an edge, only when they are coplanar with their third corners on the same
    side of it (folded flat onto each other); two with the same three vertices always do.
    Triangles whose corners are collinear have no plane and are skipped
    (:func:`pipeline.geom.meshcheck.mesh_report` counts them).

    Parameters
    ----------
    vertices : (n, 3) float
        Rounded to float32 (the STL's own precision); the decisions are then exact.
    triangles : (m, 3) int
    limit : int
        Return at most this many pairs; the search stops once it has them.
    chunk : int
        Candidate pairs tested per vectorised batch (bounds memory).
    among : (m,) bool, optional
        Only pairs with one of these triangles: the same pairs, filtered, at their cost.

    Returns
    -------
    (k, 2) int64
        Triangle index pairs (i < j) in lexicographic order, k ≤ ``limit`` — the first
        ``limit`` of all such pairs in that order.

    Notes
    -----
    Broad phase: overlapping bounding boxes, found by a bounding-volume hierarchy
    (:func:`_overlap_pairs`). Narrow phase: the
    orientation-predicate formulation of Guigue & Devillers, "Fast and robust
    triangle-triangle overlap test using orientation predicates", J. Graphics Tools
    8(1), 2003: a triangle whose three corners lie strictly on one side of the other's
    plane misses it; otherwise two non-coplanar triangles meet exactly when an edge of
    one meets the other, and segment pq meets triangle abc exactly when p and q are not
    strictly on one side of abc's plane and the signs of [pqab], [pqbc], [pqca] agree
    (zeros allowed) — a segment lying in the other's plane is left to the remaining
    edges, which then decide. Coplanar pairs are decided in 2D (edge crossings and
    containment). Every sign is exact (:func:`orient3d`, :func:`orient2d`), so touching,
    shared and coplanar cases are decided without tolerance, unlike Möller's interval
    test (1997), which needs an epsilon there. Before them, a float separating-axis test
    (:func:`_clearly_apart`) and a corner test (:func:`_wedges_apart`) that only ever
    answer "apart" when rounding cannot matter settle most pairs — coplanar neighbours on
    flat faces among them, which would otherwise need exact arithmetic.

    Cost: O(m log m) for the hierarchy plus about 2 µs (one core) per candidate pair.
    Parts have 10–25 candidate pairs per triangle (flat faces cut into slivers have many):
    0.4 s for the figure-eight's 6k-triangle pieces, 5 s for 100k triangles.
    """
    v32 = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    v = v32.astype(np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(t) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    p0, p1, p2 = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    rep = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 2] == t[:, 0])
    flat = rep.copy()
    live = np.flatnonzero(~rep)
    if len(live):
        q0, q1, q2 = p0[live], p1[live], p2[live]
        col = np.ones(len(live), dtype=bool)
        for ax in range(3):
            keep = np.full(len(live), ax)
            col &= orient2d(_drop_axis(q0, keep), _drop_axis(q1, keep), _drop_axis(q2, keep)) == 0
        flat[live[col]] = True
    ci, cj = _candidates(np.minimum(np.minimum(p0, p1), p2), np.maximum(np.maximum(p0, p1), p2),
                         np.flatnonzero(~flat), among)
    planes = _planes(v, t)
    found = []
    count = 0
    for s in range(0, len(ci), chunk):
        i, j = ci[s:s + chunk], cj[s:s + chunk]
        # most candidates lie clearly apart: a cheap float test that is safe (see _planes)
        near = np.flatnonzero(~_clearly_apart(planes, v, t, i, j))
        i, j = i[near], j[near]
        hit = _meet(v, t[i], t[j])
        if hit.any():
            found.append(np.column_stack([i[hit], j[hit]]))
            count += int(hit.sum())
            if count >= limit:
                break
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    return np.ascontiguousarray(np.vstack(found)[:limit])


def _candidates(lo, hi, ok, among):
    """Pairs (i < j, sorted) of the triangles ``ok`` whose boxes (lo, hi) overlap; with
    ``among``, only those with a marked triangle (its boxes against every box)."""
    if among is None:
        ci, cj = _overlap_pairs(lo[ok], hi[ok])
        ci, cj = ok[ci], ok[cj]
    else:
        few = ok[np.asarray(among, dtype=bool)[ok]]
        fi, fj = _overlap_pairs(lo[few], hi[few], other=(lo[ok], hi[ok]))
        fi, fj = few[fi], ok[fj]
        keep = fi != fj
        ci, cj = np.minimum(fi, fj)[keep], np.maximum(fi, fj)[keep]
    n = np.int64(max(len(lo), 1))
    key = np.unique(ci * n + cj)  # sorted (the pairs are distinct without among)
    return key // n, key % n


class _Planes(NamedTuple):
    n: np.ndarray  # (m, 3) normal (b − a) × (c − a)
    off: np.ndarray  # (m,) n · a
    edge: np.ndarray  # (m, 3, 3) edge k's outward normal in the plane, e_k × n
    edge_off: np.ndarray  # (m, 3) its value on the edge
    tol_n: np.ndarray  # (m,) margins that exceed any rounding of a projection
    tol_e: np.ndarray  # (m, 3)


def _planes(v, t) -> _Planes:
    """Per triangle: its plane and its three edge lines as separating axes."""
    p = v[t]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    edge = np.stack([np.cross(p[:, (k + 1) % 3] - p[:, k], n) for k in range(3)], axis=1)
    size = float(np.abs(v).max()) if len(v) else 1.0
    off = _dot(n, p[:, 0])
    edge_off = np.stack([_dot(edge[:, k], p[:, k]) for k in range(3)], axis=1)
    tol_n = 1e-12 * size * np.sqrt(_dot(n, n))
    tol_e = 1e-12 * size * np.sqrt(np.einsum("mkj,mkj->mk", edge, edge))
    return _Planes(n, off, edge, edge_off, tol_n, tol_e)


def _clearly_apart(pl: _Planes, v, t, i, j) -> np.ndarray:
    """(k,) bool, a float test that is only ever True when it is safe: triangles i and j
    share no vertex and lie apart beyond rounding along one of their planes' normals or
    one of their edges' outward normals in their planes (separating axes; an axis need
    not be exact to separate, only the projections must be beyond their error)."""
    ti, tj = t[i], t[j]
    adjacent = np.zeros(len(i), dtype=bool)
    for a in range(3):
        for b in range(3):
            adjacent |= ti[:, a] == tj[:, b]
    out = np.zeros(len(i), dtype=bool)
    live = np.flatnonzero(~adjacent)
    # corners as (x, y, z) columns of each triangle, for the live pairs
    cp = [[v[ti[live, c], d] for d in range(3)] for c in range(3)]
    cq = [[v[tj[live, c], d] for d in range(3)] for c in range(3)]
    tests = [(0, None), (1, None)] + [(0, k) for k in range(3)] + [(1, k) for k in range(3)]
    for side, k in tests:
        own = (i if side == 0 else j)[live]
        other = cq if side == 0 else cp
        if k is None:
            ax, off, tol = pl.n[own], pl.off[own], pl.tol_n[own]
        else:
            ax, off, tol = pl.edge[own, k], pl.edge_off[own, k], pl.tol_e[own, k]
        h = [ax[:, 0] * c[0] + ax[:, 1] * c[1] + ax[:, 2] * c[2] - off for c in other]
        sep = _min3s(h) > tol
        if k is None:
            sep |= _max3s(h) < -tol
        out[live[sep]] = True
        keep = ~sep
        live = live[keep]
        if not len(live):
            break
        cp = [[x[keep] for x in c] for c in cp]
        cq = [[x[keep] for x in c] for c in cq]
    return out


def _meet(v, ti, tj) -> np.ndarray:
    """(k,) bool: do triangles ti[k] and tj[k] ((k, 3) indices) meet other than at
    shared vertices and edges (see :func:`self_intersections`)."""
    eq = ti[:, :, None] == tj[:, None, :]
    shared = eq.sum(axis=(1, 2))
    out = shared == 3
    for n, fn in ((2, _meet_edge), (1, _meet_vertex), (0, _meet_apart)):
        g = np.flatnonzero(shared == n)
        if len(g):
            out[g] = fn(v, ti[g], tj[g], eq[g])
    return out


def _meet_edge(v, ti, tj, eq):
    r = np.arange(len(ti))
    k1 = np.argmin(eq.any(axis=2), axis=1)  # the corner of ti that tj lacks
    k2 = np.argmin(eq.any(axis=1), axis=1)
    a, b, c = v[ti[r, (k1 + 1) % 3]], v[ti[r, (k1 + 2) % 3]], v[ti[r, k1]]
    d = v[tj[r, k2]]
    out = np.zeros(len(ti), dtype=bool)
    # only a fold (d on c's side of ab, the dihedral angle under 60°) can be coplanar with
    # both on one side; a plain float test is safe for the rest, as coplanar same-side
    # triangles have (b − a)×(c − a) and (b − a)×(d − a) exactly parallel
    n1, n2 = np.cross(b - a, c - a), np.cross(b - a, d - a)
    fold = np.einsum("ij,ij->i", n1, n2) > 0.5 * np.linalg.norm(n1, axis=1) * np.linalg.norm(n2, axis=1)
    g = np.flatnonzero(fold)
    cop = g[orient3d(a[g], b[g], c[g], d[g]) == 0]
    if len(cop):
        ax = _dominant(np.cross(b[cop] - a[cop], c[cop] - a[cop]))
        pa, pb, pc, pd = (_drop_axis(x[cop], ax) for x in (a, b, c, d))
        s1, s2 = orient2d(pa, pb, pc), orient2d(pa, pb, pd)
        out[cop] = (s1 == s2) & (s1 != 0)
    return out


def _meet_vertex(v, ti, tj, eq):
    r = np.arange(len(ti))
    flat = eq.reshape(len(ti), 9).argmax(axis=1)
    i1, j1 = flat // 3, flat % 3
    o, a, b = v[ti[r, i1]], v[ti[r, (i1 + 1) % 3]], v[ti[r, (i1 + 2) % 3]]
    c, d = v[tj[r, (j1 + 1) % 3]], v[tj[r, (j1 + 2) % 3]]
    out = np.zeros(len(ti), dtype=bool)
    live = np.flatnonzero(~_wedges_apart(o, a, b, c, d))
    if not len(live):
        return out
    res = _meet_vertex_exact(o[live], a[live], b[live], c[live], d[live])
    out[live] = res
    return out


def _meet_vertex_exact(o, a, b, c, d):
    out = np.zeros(len(o), dtype=bool)
    sc, sd = orient3d(o, a, b, c), orient3d(o, a, b, d)
    cop = (sc == 0) & (sd == 0)
    # not coplanar: the triangles meet beyond o exactly when edge ab meets the other
    # triangle or edge cd meets this one (the intersection is a segment from o whose
    # far end lies on one of those two edges)
    g = np.flatnonzero(~cop & ~(sc * sd > 0))
    if len(g):
        sa, sb = orient3d(o[g], c[g], d[g], a[g]), orient3d(o[g], c[g], d[g], b[g])
        keep = ~(sa * sb > 0)
        g, sa, sb = g[keep], sa[keep], sb[keep]
        if len(g):
            O, A, B, C, D = o[g], a[g], b[g], c[g], d[g]
            abcd = orient3d(A, B, C, D)
            ab = (sa * sb <= 0) & _same(orient3d(A, B, O, C), abcd, orient3d(A, B, D, O))
            cd = (sc[g] * sd[g] <= 0) & _same(orient3d(C, D, O, A), abcd, orient3d(C, D, B, O))
            out[g] = ab | cd
    # coplanar: the two corners' wedges at o overlap beyond o exactly when a side of one
    # lies in the other (closed wedges, each narrower than a half-plane)
    g = np.flatnonzero(cop)
    if len(g):
        ax = _dominant(np.cross(a[g] - o[g], b[g] - o[g]))
        O, A, B, C, D = (_drop_axis(x[g], ax) for x in (o, a, b, c, d))
        w1, w2 = orient2d(O, A, B), orient2d(O, C, D)
        x1, x2, x3, x4 = orient2d(O, A, C), orient2d(O, C, B), orient2d(O, A, D), orient2d(O, D, B)
        c_in = (x1 * w1 >= 0) & (x2 * w1 >= 0)
        d_in = (x3 * w1 >= 0) & (x4 * w1 >= 0)
        a_in = (-x1 * w2 >= 0) & (x3 * w2 >= 0)
        b_in = (x2 * w2 >= 0) & (-x4 * w2 >= 0)
        out[g] = c_in | d_in | a_in | b_in
    return out


def _wedges_apart(o, a, b, c, d) -> np.ndarray:
    """(k,) bool, a float test that is only ever True when it is safe: seen along the
    dominant axis of triangle oab's normal, the corners of oab and ocd at o (both
    narrower than a half-plane) are apart by a clear margin, so the triangles share no
    point but o. (A direction common to both triangles would be seen inside both.)"""
    ax = _dominant(np.cross(a - o, b - o))
    O, A, B, C, D = (_drop_axis(x, ax) - _drop_axis(o, ax) for x in (o, a, b, c, d))

    def cr(p, q):
        return p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]

    def norm(p):
        return np.hypot(p[:, 0], p[:, 1])

    def outside(p, e1, e2):  # p clearly outside the corner (e1, e2), or in its opposite
        w = cr(e1, e2)
        s1, s2 = cr(e1, p) * np.sign(w), cr(p, e2) * np.sign(w)
        tol = 1e-9 * norm(p) * np.maximum(norm(e1), norm(e2))
        return (s1 < -tol) | (s2 < -tol)

    w2 = cr(C, D)
    ok2 = np.abs(w2) > 1e-9 * norm(C) * norm(D)  # ocd seen as a proper corner
    return (np.abs(cr(A, B)) > 0) & ok2 & outside(C, A, B) & outside(D, A, B) & outside(A, C, D) & outside(B, C, D)


def _separated(P, Q) -> np.ndarray:
    """(k,) bool, a float test that is only ever True when it is safe: triangles P and Q
    ((k, 3, 3)) lie apart along one of the axes n_P, n_Q, n_P × (edges of P), n_Q ×
    (edges of Q) by more than any rounding (any axis separates when the intervals do; the
    axes need not be exact). Decides coplanar neighbours on flat faces, which would
    otherwise need exact arithmetic."""
    o = P[:, 0]
    p, q = P - o[:, None, :], Q - o[:, None, :]
    size = np.maximum(np.abs(p).reshape(-1, 9).max(axis=1), np.abs(q).reshape(-1, 9).max(axis=1))
    size = np.maximum(size, _max3(np.abs(o)))
    n1 = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n2 = np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])
    out = np.zeros(len(P), dtype=bool)
    live = np.arange(len(P))
    specs = [(n1, None, 0), (n2, None, 0)] + [(n, x, k) for n, x in ((n1, p), (n2, q)) for k in range(3)]
    for n, x, k in specs:
        a = n[live] if x is None else np.cross(n[live], x[live, (k + 1) % 3] - x[live, k])
        pp, qq = p[live], q[live]
        sp = pp[:, :, 0] * a[:, None, 0] + pp[:, :, 1] * a[:, None, 1] + pp[:, :, 2] * a[:, None, 2]
        sq = qq[:, :, 0] * a[:, None, 0] + qq[:, :, 1] * a[:, None, 1] + qq[:, :, 2] * a[:, None, 2]
        tol = 1e-12 * size[live] * np.sqrt(a[:, 0] ** 2 + a[:, 1] ** 2 + a[:, 2] ** 2)
        sep = (_max3(sp) < _min3(sq) - tol) | (_max3(sq) < _min3(sp) - tol)
        out[live[sep]] = True
        live = live[~sep]
        if not len(live):
            break
    return out


def _meet_apart(v, ti, tj, eq=None):
    out = np.zeros(len(ti), dtype=bool)
    live = np.flatnonzero(~_separated(v[ti], v[tj]))
    if len(live):
        out[live] = _meet_apart_exact(v[ti[live]], v[tj[live]])
    return out


def _meet_apart_exact(P, Q):
    out = np.zeros(len(P), dtype=bool)
    sp = np.column_stack([orient3d(Q[:, 0], Q[:, 1], Q[:, 2], P[:, e]) for e in range(3)])
    live = ~(_all3(sp > 0) | _all3(sp < 0))
    g = np.flatnonzero(live)
    if not len(g):
        return out
    P, Q, sp = P[g], Q[g], sp[g]
    sq = np.column_stack([orient3d(P[:, 0], P[:, 1], P[:, 2], Q[:, f]) for f in range(3)])
    live = ~(_all3(sq > 0) | _all3(sq < 0))
    cop = _all3(sq == 0)
    nc = np.flatnonzero(live & ~cop)
    if len(nc):
        p, q, a, b = P[nc], Q[nc], sp[nc], sq[nc]
        M = np.empty((len(nc), 3, 3), dtype=np.int8)
        for e in range(3):
            for f in range(3):
                M[:, e, f] = orient3d(p[:, e], p[:, (e + 1) % 3], q[:, f], q[:, (f + 1) % 3])
        hit = np.zeros(len(nc), dtype=bool)
        for e in range(3):
            s0, s1 = a[:, e], a[:, (e + 1) % 3]
            hit |= ~((s0 == 0) & (s1 == 0)) & (s0 * s1 <= 0) & _same(M[:, e, 0], M[:, e, 1], M[:, e, 2])
            s0, s1 = b[:, e], b[:, (e + 1) % 3]
            hit |= ~((s0 == 0) & (s1 == 0)) & (s0 * s1 <= 0) & _same(M[:, 0, e], M[:, 1, e], M[:, 2, e])
        out[g[nc]] = hit
    cp = np.flatnonzero(cop)
    if len(cp):
        p, q = P[cp], Q[cp]
        ax = _dominant(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))
        p2 = [_drop_axis(p[:, k], ax) for k in range(3)]
        q2 = [_drop_axis(q[:, k], ax) for k in range(3)]
        A = np.empty((len(cp), 3, 3), dtype=np.int8)  # A[e, k]: q_k against edge e of p
        B = np.empty((len(cp), 3, 3), dtype=np.int8)  # B[f, k]: p_k against edge f of q
        for e in range(3):
            for k in range(3):
                A[:, e, k] = orient2d(p2[e], p2[(e + 1) % 3], q2[k])
                B[:, e, k] = orient2d(q2[e], q2[(e + 1) % 3], p2[k])
        hit = np.zeros(len(cp), dtype=bool)
        for k in range(3):
            hit |= _same(A[:, 0, k], A[:, 1, k], A[:, 2, k]) | _same(B[:, 0, k], B[:, 1, k], B[:, 2, k])
        for e in range(3):
            for f in range(3):
                o1, o2 = A[:, e, f], A[:, e, (f + 1) % 3]
                o3, o4 = B[:, f, e], B[:, f, (e + 1) % 3]
                hit |= (o1 * o2 <= 0) & (o3 * o4 <= 0) & ~((o1 == 0) & (o2 == 0))
        out[g[cp]] = hit
    return out
