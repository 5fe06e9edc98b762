"""The speed-ups of issue #11 give the very floats of the code they replaced.

Each test keeps the replaced code as a reference (copied from before the change) and
compares bit for bit on random and adversarial inputs: ties, signed zeros, fold-backs,
collinear neighbours, elements whose whole path is forbidden.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from pipeline.geom import occlusion as occ
from pipeline.geom import planar
from pipeline.geom.taut import sleeve as ts
from pipeline.geom.taut import word


def same_bits(a, b) -> bool:
    return pickle.dumps(a) == pickle.dumps(b)


# ------------------------------------------------------------------ occlusion windows


def reference_merge(intervals) -> np.ndarray:
    iv = np.array(sorted((min(a, b), max(a, b)) for a, b in intervals), dtype=np.float64).reshape(-1, 2)
    out = []
    for lo, hi in iv:
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def reference_unit_window(pieces, u):
    return reference_merge(zip((pieces[:, 0] @ u).tolist(), (pieces[:, 1] @ u).tolist()))


@pytest.mark.parametrize("seed", range(40))
def test_window_of_is_the_old_merge(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 30))
    values = np.array([0.0, -0.0, 1.0, -1.0, 2.5, 1e-300, -1e-300])
    qa = rng.choice(values, n) if seed % 3 == 0 else np.round(rng.normal(0, 3, n), int(rng.integers(0, 3)))
    qb = rng.choice(values, n) if seed % 4 == 0 else qa + np.round(rng.normal(0, 1, n), 1) * (seed % 2)
    got, want = occ._window_of(qa, qb), reference_merge(zip(qa.tolist(), qb.tolist()))
    assert got.shape == want.shape and got.dtype == want.dtype
    assert got.tobytes() == want.tobytes()   # bits: signed zeros included
    if n:
        lo, hi = occ._hull_of(qa, qb)
        assert (float(lo), float(hi)) == (want[0, 0], want[-1, 1])
        assert math.copysign(1, lo) == math.copysign(1, want[0, 0])
        assert math.copysign(1, hi) == math.copysign(1, want[-1, 1])


def reference_best_attempt(elements, shown, pieces, w, angles, units, c, k):
    best = None
    for ci in range(len(angles)):
        uc = float(c @ units[ci])
        wins = [occ._scale(reference_unit_window(pc, units[ci]), uc, k) for pc in shown]
        mid = np.array([(v[0, 0] + v[-1, 1]) / 2 for v in wins])
        order = np.lexsort((np.arange(len(w)), mid))
        bound = occ._slack_bound(np.array([v[0, 0] for v in wins])[order],
                                 np.array([v[-1, 1] for v in wins])[order], w[order])
        if best is not None and bound <= best[0]:
            continue
        slack, cent = occ._max_slack(wins, w, order)
        if best is None or slack > best[0]:
            best = (slack, ci, cent)
    slack, ci, cent = best
    uc = float(c @ units[ci])
    wins = [occ._scale(reference_unit_window(pc, units[ci]), uc, k) if len(pc) else np.zeros((0, 2))
            for pc in pieces]
    return occ._finish(False, elements, shown, pieces, w, angles[ci], units[ci], k, c, cent, slack, wins)


def crowded_elements(rng, n, blocked):
    """n sections in a small square (so no axis fits them) and ``blocked`` of them wholly forbidden."""
    out = []
    for i in range(n):
        a = rng.uniform(-10, 10, 2)
        path = a + np.cumsum(rng.normal(0, 2, (int(rng.integers(2, 9)), 2)), axis=0)
        path = np.round(path, 1)   # ties between projections
        discs = [(*rng.uniform(-10, 10, 2), rng.uniform(0.5, 3)) for _ in range(int(rng.integers(0, 3)))]
        if i < blocked:
            discs.append((*path.mean(axis=0), 100.0))
        out.append(occ.Element(f"e{i}", float(rng.choice([4.0, 6.0, 9.0])), path, tuple(discs)))
    for j in range(int(rng.integers(0, 3))):
        out.append(occ.Element(f"rod{j}", 5.0, np.round(rng.uniform(-10, 10, (1, 2)), 1)))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_best_attempt_is_the_old_one(seed):
    rng = np.random.default_rng(100 + seed)
    elements = crowded_elements(rng, int(rng.integers(2, 12)), int(rng.integers(0, 3)))
    c = np.round(rng.uniform(-5, 5, 2), 1)
    w = np.array([e.width_mm for e in elements])
    fixed = np.array([e.fixed for e in elements])
    pieces = [occ._allowed_pieces(e) for e in elements]
    shown = [pc if len(pc) else occ._allowed_pieces(occ.Element(e.key, e.width_mm, e.path))
             for pc, e in zip(pieces, elements)]
    pts = [np.unique(pc.reshape(-1, 2), axis=0) for pc in shown]
    owner = np.concatenate([np.full(len(p), i) for i, p in enumerate(pts)])
    angles = occ.candidate_angles(np.vstack(pts), owner, fixed, 1.0, 600, occ._GEOM_TOL)
    units = np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], axis=1)
    k = float(rng.choice([1.0, 2.0, 8.0]))
    want = reference_best_attempt(elements, shown, pieces, w, angles, units, c, k)
    assert same_bits(occ._best_attempt(elements, shown, pieces, w, angles, units, c, k), want)
    if any(len(pc) == 0 for pc in pieces):   # plan_occlusion goes straight to it, as its search would
        assert same_bits(occ.plan_occlusion(elements, c, max_stretch=k, max_candidates=600), want)


def test_rough_bounds_cover_the_exact_bound():
    rng = np.random.default_rng(7)
    elements = crowded_elements(rng, 9, 1)
    c = np.zeros(2)
    w = np.array([e.width_mm for e in elements])
    shown = [occ._allowed_pieces(occ.Element(e.key, e.width_mm, e.path)) for e in elements]
    angles = np.arange(0.0, 180.0, 0.5)
    units = np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], axis=1)
    rough, unsure, margin = occ._rough_bounds(shown, w, units, c, 3.0)
    assert 0 < margin < 1e-4 and not unsure.all()
    for ci in np.flatnonzero(~unsure):
        wins = [occ._scale(reference_unit_window(pc, units[ci]), float(c @ units[ci]), 3.0) for pc in shown]
        mid = np.array([(v[0, 0] + v[-1, 1]) / 2 for v in wins])
        order = np.lexsort((np.arange(len(w)), mid))
        exact = occ._slack_bound(np.array([v[0, 0] for v in wins])[order],
                                 np.array([v[-1, 1] for v in wins])[order], w[order])
        assert abs(exact - rough[ci]) < margin


# ------------------------------------------------------------------ parallel pairs


def reference_parallel_hits(table, pairs, eps):
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    p0, p1 = table.starts[pairs[:, 0]], table.ends[pairs[:, 0]]
    q0, q1 = table.starts[pairs[:, 1]], table.ends[pairs[:, 1]]
    r, s = p1 - p0, q1 - q0
    lr, ls = np.hypot(*r.T), np.hypot(*s.T)
    qp = q0 - p0
    denom = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    adjacent = (table.strand[pairs[:, 0]] == table.strand[pairs[:, 1]]) & (
        table.index[pairs[:, 1]] - table.index[pairs[:, 0]] == 1)
    sin = np.abs(denom) / np.maximum(lr * ls, 1e-300)
    parallel = sin * np.minimum(lr, ls) <= eps
    hits = []
    for n in np.flatnonzero(parallel):
        dist = abs(qp[n, 0] * r[n, 1] - qp[n, 1] * r[n, 0]) / lr[n]
        if dist > eps:
            continue
        b0 = float(qp[n] @ r[n]) / lr[n]
        b1 = float((q1[n] - p0[n]) @ r[n]) / lr[n]
        lo, hi = max(0.0, min(b0, b1)), min(lr[n], max(b0, b1))
        point = tuple(p0[n] + r[n] * lo / lr[n])
        if hi - lo > eps:
            hits.append(planar.Hit("overlap", int(pairs[n, 0]), int(pairs[n, 1]), lo / lr[n], 0.0, point, 0.0))
        elif hi - lo > -eps and not adjacent[n]:
            hits.append(planar.Hit("touch", int(pairs[n, 0]), int(pairs[n, 1]), lo / lr[n], 0.0, point, 0.0))
    return hits


@pytest.mark.parametrize("seed", range(20))
def test_parallel_pairs_are_decided_as_before(seed):
    rng = np.random.default_rng(seed)
    strands = []
    for _ in range(3):   # straight runs sampled finely, with fold-backs, touches and exact overlaps
        a, d = rng.uniform(-50, 50, 2), rng.normal(0, 1, 2)
        d /= np.hypot(*d)
        t = np.cumsum(rng.choice([0.5, 0.5, 0.25, -0.25, 0.0 + 1e-10], int(rng.integers(5, 40))))
        strands.append(a + np.outer(t, d) + (rng.normal(0, 1e-10, (len(t), 2)) if seed % 2 else 0.0))
    strands.append(strands[0][::-1] + (0.0 if seed % 3 else 1e-9))   # lies along strand 0
    table = planar.segment_table(strands)
    pairs = planar.candidate_pairs(table)
    eps = 1e-9
    hits = planar.decide_pairs(table, pairs, vertex_gap=0.0, eps=eps)
    want = reference_parallel_hits(table, pairs, eps)
    got = [h for h in hits if h.kind in ("overlap", "touch")]
    assert same_bits(sorted(got, key=lambda h: (h.i, h.j)), sorted(want, key=lambda h: (h.i, h.j)))
    if seed == 0:
        assert want, "the instances must include overlaps or touches"


# ------------------------------------------------------------------ triangulation walk


def reference_sleeve(X, S, N, points):
    pts = [tuple(p) for p in points.tolist()]
    t = ts._locate(X, S, pts[0])
    stack = [t]
    cap = 4 * len(S) + 16
    for a, b in zip(pts[:-1], pts[1:]):
        for _ in range(cap):
            v = S[t]
            x0, x1, x2 = X[v[0]], X[v[1]], X[v[2]]
            o = (ts.orient(*x1, *x2, *b), ts.orient(*x2, *x0, *b), ts.orient(*x0, *x1, *b))
            out = [j for j in range(3) if o[j] < 0]
            if not out:
                break
            if len(out) == 1:
                j = out[0]
            else:
                k = 3 - out[0] - out[1]
                s = ts.orient(*a, *b, *X[v[k]])
                if s == 0:
                    raise ValueError("polyline passes exactly through a disc centre")
                j = (k + 1) % 3 if s > 0 else (k + 2) % 3
            nt = N[t][j]
            if len(stack) >= 2 and stack[-2] == nt:
                stack.pop()
            else:
                stack.append(nt)
            t = nt
    return stack


@pytest.mark.parametrize("seed", range(20))
def test_sleeve_walk_is_the_old_one(seed):
    rng = np.random.default_rng(seed)
    C = np.round(rng.uniform(0, 100, (int(rng.integers(1, 25)), 2)), 0) + 0.5   # points on the grid: edges
    n = int(rng.integers(2, 400))
    if seed % 2:   # a fine, winding walk with points exactly on triangle edges
        t = np.linspace(0, 6 * math.pi, n)
        P = np.stack([50 + 40 * np.cos(t) * t / 19, 50 + 40 * np.sin(t) * t / 19], axis=1)
        P = np.round(P * 2) / 2
    else:
        P = np.cumsum(rng.normal(0, 3, (n, 2)), axis=0) + 50
    P = P[np.min(np.hypot(*(P[:, None] - C[None]).transpose(2, 0, 1)), axis=1) > 1e-6]
    if len(P) < 2:
        return
    X, S, N = ts._mesh(C, P)
    try:
        want = reference_sleeve(X, S, N, P)
    except ValueError:
        with pytest.raises(ValueError):
            ts._sleeve(X, S, N, P)
        return
    assert ts._sleeve(X, S, N, P) == want
    V = np.asarray(X)[np.asarray(S)]
    full = ts._certain_any(V, P)
    found = ts._certain_triangles(X, S, P)
    assert np.all((found == full) | (found == -1))   # never a wrong triangle (a -1 only walks)


# ------------------------------------------------------------------ candidate pairs


def reference_candidate_pairs(table):
    import shapely

    lines = shapely.linestrings(np.stack([table.starts, table.ends], axis=1))
    a, b = shapely.STRtree(lines).query(lines)
    keep = a < b
    pairs = np.stack([a[keep], b[keep]], axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


@pytest.mark.parametrize("seed", range(25))
def test_candidate_pairs_are_the_envelope_index_pairs(seed):
    rng = np.random.default_rng(seed)
    strands = []
    for _ in range(int(rng.integers(1, 4))):
        n = int(rng.integers(2, 300))
        steps = rng.normal(0, [0.5, 5.0, 30.0][seed % 3], (n, 2))
        pts = np.cumsum(steps, axis=0)
        if seed % 2:   # on a grid: shared edges, touching boxes, vertical and horizontal segments
            pts = np.round(pts)
        strands.append(pts)
    table = planar.segment_table(strands)
    got, want = planar.candidate_pairs(table), reference_candidate_pairs(table)
    assert got.shape == want.shape and np.array_equal(got, want)


def test_orient_many_signs_are_exact_with_repeated_points():
    rng = np.random.default_rng(3)
    pts = np.round(rng.uniform(-3, 3, (400, 3, 2)), 1)
    pts[::4, 2] = pts[::4, 0]       # c == a
    pts[1::4, 1] = pts[1::4, 2]     # b == c
    pts[2::8, 1] = pts[2::8, 0]     # a == b
    pts[3::8, 2] = 2 * pts[3::8, 1] - pts[3::8, 0]   # collinear, distinct
    got = ts.orient_many(pts[:, 0], pts[:, 1], pts[:, 2])
    want = [ts._orient_exact(*p[0], *p[1], *p[2]) for p in pts]
    assert np.array_equal(np.sign(got), want) and (np.array(want) == 0).sum() > 100


# ------------------------------------------------------------------ bend smoothing


def reference_bend_limited(points, radius_mm, *, fixed=2, pins=(), margin=1.03, max_sweeps=4000):
    """pipeline.geom.bends.bend_limited before it recomputed only the moved neighbourhood
    and stopped at a fixed point: every turn recomputed in every sweep."""
    from pipeline.geom.bends import allowed_turn

    p = np.array(points, dtype=np.float64)
    n = len(p)
    if n < 2 * fixed + 3:
        return p
    target = radius_mm * margin
    frozen_at = np.zeros(n, dtype=bool)
    frozen_at[:fixed] = frozen_at[n - fixed:] = True
    for q in pins:
        k = int(np.argmin(np.hypot(p[:, 0] - q[0], p[:, 1] - q[1])))
        p[k] = q
        frozen_at[k] = True
    for _ in range(max_sweeps):
        d = np.diff(p, axis=0)
        length = np.sqrt((d * d).sum(axis=1))
        if np.any(length < 1e-9):
            break
        u = d / length[:, None]
        cross = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]
        dot = (u[:-1] * u[1:]).sum(axis=1)
        turn = np.abs(np.arctan2(cross, dot))
        bad = turn > allowed_turn((length[:-1] + length[1:]) / 2, target)
        if not bad.any():
            break
        move = np.zeros(n, dtype=bool)
        idx = np.flatnonzero(bad) + 1
        for off in (-2, -1, 0, 1, 2):
            j = idx + off
            move[j[(j >= 0) & (j < n)]] = True
        move &= ~frozen_at
        if not move.any():
            break
        mid = np.zeros_like(p)
        mid[1:-1] = (p[:-2] + p[2:]) / 2
        p[move] += 0.5 * (mid[move] - p[move])
    return p


@pytest.mark.parametrize("seed", range(3))
def test_bend_smoothing_gives_the_floats_of_the_full_recompute(seed):
    from pipeline.geom.bends import bend_limited

    rng = np.random.default_rng(seed)
    for trial in range(20):
        n = int(rng.integers(5, 120))
        pts = np.cumsum(rng.normal(size=(n, 2)) * 0.5, axis=0)
        if trial % 5 == 0:  # a sharp corner on a 0.5 mm grid, the drawing's kind of kink
            pts = np.vstack([np.column_stack([np.arange(20) * 0.5, np.zeros(20)]),
                             np.column_stack([np.full(20, 9.5), np.arange(1, 21) * 0.5])])
        if trial % 7 == 0:  # a repeated point: the smoothing stops at once
            pts[n // 2 if trial % 5 else 10] = pts[(n // 2 if trial % 5 else 10) - 1]
        radius = float(rng.uniform(0.5, 6.0))
        pins = [pts[int(rng.integers(0, len(pts)))] for _ in range(int(rng.integers(0, 4)))]
        fixed = int(rng.integers(0, 3))
        sweeps = int(rng.integers(1, 120))
        a = bend_limited(pts, radius, fixed=fixed, pins=pins, max_sweeps=sweeps)
        b = reference_bend_limited(pts, radius, fixed=fixed, pins=pins, max_sweeps=sweeps)
        assert same_bits(a, b), (seed, trial)


def test_bend_smoothing_stops_at_a_fixed_point_between_pins(monkeypatch):
    """A pinned corner between straight runs sampled evenly: every vertex the sweep may
    move is already the midpoint of its neighbours, so the sweep moves nothing and the
    smoothing returns instead of repeating it a million times."""
    from pipeline.geom import bends

    corner = np.vstack([np.column_stack([np.arange(200) * 0.5, np.zeros(200)]),
                        np.column_stack([np.full(200, 99.5), np.arange(1, 201) * 0.5])])
    pins = [corner[199]]  # the corner itself; its neighbours already sit at their midpoints
    calls = []
    real = bends._over_turned
    monkeypatch.setattr(bends, "_over_turned", lambda *a: calls.append(1) or real(*a))
    out = bends.bend_limited(corner, 3.0, pins=pins, max_sweeps=10**6)
    assert same_bits(out, reference_bend_limited(corner, 3.0, pins=pins, max_sweeps=5))
    assert bends.bend_excess(out, 3.0)[0] > 1.0  # the corner is still there: nothing could move
    assert len(calls) == 1  # the first look only: the one sweep moved nothing


# ------------------------------------------------------------------ fin flags


def reference_fin_flags(geoms, regions, wall, directions, close=None):
    """pipeline.geom.fins.fin_flags before the nearest-segment tree: GEOS' distance and
    shortest line to each region's whole boundary."""
    import shapely

    flags = [np.zeros(len(geoms), dtype=bool) for _ in directions]
    for region in regions:
        boundary = region.boundary
        near = np.flatnonzero(shapely.dwithin(boundary, geoms, wall))
        dist = shapely.distance(geoms[near], boundary)
        cand = near[(dist < wall) & (dist > 1e-9)]
        if not len(cand):
            continue
        cand = cand[~shapely.contains(region, geoms[cand])]
        if not len(cand):
            continue
        if close is not None:
            close[cand] = True
        coords = shapely.get_coordinates(shapely.shortest_line(geoms[cand], boundary)).reshape(-1, 2, 2)
        v = coords[:, 0] - coords[:, 1]
        norm = np.linalg.norm(v, axis=1)
        norm = np.where(norm > 0, norm, 1.0)
        for bad, d in zip(flags, directions):
            bad[cand[np.abs(v @ np.asarray(d, dtype=np.float64)) / norm < 0.42]] = True
    return flags


@pytest.mark.parametrize("seed", range(4))
def test_fin_flags_give_the_flags_of_the_whole_boundary_distance(seed):
    """Grooves (buffered random walks, with holes where they loop) and points on a 0.5 mm
    raster, so that points tie between two edges and sit on edges and vertices."""
    import shapely
    from shapely.geometry import LineString

    from pipeline.geom.fins import fin_flags

    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(size=(60, 2)) * 2.0, axis=0)
    regions = [LineString(walk).buffer(1.75, quad_segs=4), LineString(walk[::-1] + 3.0).buffer(1.25, quad_segs=2),
               shapely.box(-2.0, -2.0, 2.0, 2.0)]  # a square: points tie between its edges
    lo, hi = walk.min(axis=0) - 6.0, walk.max(axis=0) + 6.0
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], 0.5), np.arange(lo[1], hi[1], 0.5))
    pts = shapely.points(np.round(gx.ravel() * 2) / 2, np.round(gy.ravel() * 2) / 2)
    dirs = [(0.0, 1.0), (1.0, 0.0), (0.6, 0.8)]
    for wall in (0.8, 1.2):
        c1, c2 = np.zeros(len(pts), dtype=bool), np.zeros(len(pts), dtype=bool)
        got = fin_flags(pts, regions, wall, dirs, close=c1)
        want = reference_fin_flags(pts, regions, wall, dirs, close=c2)
        assert all(np.array_equal(a, b) for a, b in zip(got, want))
        assert np.array_equal(c1, c2)
        assert c1.any() and not c1.all()


# ------------------------------------------------------------------ two-step stairs


def reference_two_steps(ha, hb, ph, pv, corner, ia, ib, m, g, tooth):
    """pipeline.arrangement.stairs.stair_between's two-step search before the suffix
    minimum: the whole (k1, k2) table of one level, its first least entry."""
    n = len(ha)
    k1, k2 = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    ok = k2 - k1 >= tooth
    up = np.abs(pv[max(ia, m) + 1] - pv[min(ia, m)])
    down = np.abs(pv[max(ib, m) + 1] - pv[min(ib, m)])
    mid = ph[m, k2 + 1] - ph[m, k1]
    turns = (corner[ia, k1] + corner[m, k1] + corner[m, k2] + corner[ib, k2]) * g
    cost = ha[k1] + up[k1] + mid + down[k2] + hb[k2] + turns
    cost = np.where(ok, np.rint(cost * 1e6) / 1e6, np.inf)
    j = int(np.argmin(cost))
    return int(k1.flat[j]), int(k2.flat[j]), float(cost.flat[j])


@pytest.mark.parametrize("seed", range(5))
def test_two_step_stairs_give_the_pair_of_the_whole_table(seed):
    """Random fault rasters, sparse and dense (many ties), every level."""
    from pipeline.arrangement.stairs import _best_two_steps

    rng = np.random.default_rng(seed)
    g = 0.5
    for trial in range(12):
        rows, n = int(rng.integers(3, 12)), int(rng.integers(6, 40))
        density = (0.05, 0.3, 0.7)[trial % 3]
        bad_h, bad_v = rng.random((rows, n)) < density, rng.random((rows, n)) < density
        corner = rng.random((rows, n)) < density
        ph = np.concatenate([np.zeros((rows, 1)), np.cumsum(bad_h, axis=1)], axis=1) * g
        pv = np.concatenate([np.zeros((1, n)), np.cumsum(bad_v, axis=0)], axis=0) * g
        ia, ib = (int(x) for x in rng.choice(rows, 2, replace=False))
        ha = np.array([ph[ia, k + 1] - ph[ia, 0] for k in range(n)])
        hb = np.array([ph[ib, n] - ph[ib, k] for k in range(n)])
        tooth = int(rng.integers(1, n - 1))
        first = np.arange(n - tooth)
        for m in range(rows):
            if m in (ia, ib):
                continue
            got = _best_two_steps(ha, hb, ph, pv, corner, ia, ib, m, g, tooth, first)
            assert got == reference_two_steps(ha, hb, ph, pv, corner, ia, ib, m, g, tooth), (seed, trial, m)


# ------------------------------------------------------------------ distances near a box


@pytest.mark.parametrize("seed", range(30))
def test_segments_near_a_box_decide_as_the_whole_polylines(seed):
    """polyline.Segments (only the segments whose boxes come near the query box) decides
    every ``distance ≥ d`` as the least polyline_distance over whole polylines does, and
    gives its very float whenever the nearest segment is within reach; points on the
    query box's segment, at rods' distances from wiggly strands, ties on a grid."""
    from pipeline.geom.polyline import Segments, polyline_distance

    rng = np.random.default_rng(seed)
    grid = float(rng.choice([0.5, 1.0]))
    strands = [np.cumsum(np.round(rng.normal(0, 3, (int(rng.integers(2, 80)), 2)) / grid) * grid, axis=0)
               for _ in range(int(rng.integers(1, 4)))]
    segments = Segments(strands)
    for _ in range(20):
        p, q = np.round(rng.uniform(-20, 20, (2, 2)) / grid) * grid
        d = float(rng.choice([0.5, 2.0, 5.0, 10.0]))
        near = segments.within(np.minimum(p, q), np.maximum(p, q), d + 1e-3)
        for x in [p, q] + [p + f * (q - p) for f in rng.uniform(0, 1, 5)]:
            whole = min(polyline_distance(s, x) for s in strands)
            got = segments.distance(x, near)
            assert (got >= d) == (whole >= d)
            if whole <= d:
                assert got == whole


# ------------------------------------------------------------------ a polyline entering a disc


def reference_intrusion(P, C, R, allowed):
    """The block scan _validate made before the discs were found by binary search."""
    from pipeline.geom.taut.discs import seg_dist

    step = max(1, 200_000 // len(C))
    for s0 in range(0, len(P) - 1, step):
        a, b = P[s0:s0 + step + 1][:-1], P[s0:s0 + step + 1][1:]
        dist = seg_dist(a, b, C)
        slack = dist - R[None, :]
        j, i = np.unravel_index(int(np.argmin(slack)), slack.shape)
        if slack[j, i] < -allowed:
            return s0 + int(j), int(i), float(dist[j, i])
    return None


@pytest.mark.parametrize("seed", range(40))
def test_first_intrusion_is_the_block_scans(seed):
    """taut.intrusion.first_intrusion reports the segment, disc and distance the block scan
    reported: random walks among discs of mixed radii, some entering, with blocks small
    enough (many discs) that the first block matters, ties on a grid."""
    from pipeline.geom.taut.intrusion import first_intrusion

    rng = np.random.default_rng(seed)
    grid = float(rng.choice([0.25, 0.5]))
    walk = float(rng.choice([1.0, 12.0]))     # long segments: a disc near one's middle only
    steps = np.round(rng.normal(0, walk, (int(rng.integers(2, 3000)), 2)) / grid) * grid
    if seed % 3 == 0:   # a few long jumps in a fine walk: measured against every disc
        steps[rng.integers(0, len(steps), 3)] *= 60.0
    P = np.cumsum(steps, axis=0)
    if seed % 4 == 1:   # a narrow band in x: every disc's x-range holds most starts (chunked)
        P[:, 0] *= 0.01
    m = int(rng.choice([1, 3, 40, 700, 4000]))   # 4000 discs: blocks of 50 segments
    C = np.round(rng.uniform(P.min(axis=0) - 5, P.max(axis=0) + 5, (m, 2)) / grid) * grid
    R = rng.uniform(0.5, 5.0, m)   # no ties of the deepest slack
    for allowed in (1e-9, 0.5, 10.0):
        assert first_intrusion(P, C, R, allowed) == reference_intrusion(P, C, R, allowed)


# ------------------------------------------------------------------ the loose-order hint's ray radius


def reference_ray_radius(strand, centre, u_target, u_start, sign, fraction):
    """stack_order._ray_radius as it was, per pass, before _Views shared the work."""
    p = np.asarray(strand, dtype=float) - np.asarray(centre, dtype=float)[None, :]
    u = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    u += u_start - u[0]
    r = np.hypot(p[:, 0], p[:, 1])
    a, b = u[:-1] - u_target, u[1:] - u_target
    hit = np.flatnonzero(((a < 0) & (b >= 0) if sign > 0 else (a > 0) & (b <= 0)))
    if not len(hit):
        return math.inf
    w = a[hit] / (a[hit] - b[hit])
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
    at = cum[hit] + w * (cum[hit + 1] - cum[hit])
    j = int(np.argmin(np.abs(at / max(cum[-1], 1e-12) - fraction)))
    return float(r[hit[j]] + w[j] * (r[hit[j] + 1] - r[hit[j]]))


@pytest.mark.parametrize("seed", range(20))
def test_ray_radius_of_the_shared_views_is_the_per_pass_one(seed):
    """_Views.ray_radius gives the old per-pass float, also where two ray crossings are
    (nearly) equally far along the string from the pass: a strand that turns there and
    back about the rod, asked at the midpoint of its crossings and the floats beside it.
    (Arc lengths taken from the samples themselves rather than less the centre pick the
    other crossing in 7 of 20000 such cases, so the arc lengths
    themselves are compared too.)"""
    from pipeline.geom.stack_order import _Views

    rng = np.random.default_rng(300 + seed)
    for _ in range(10):   # scattered strands: the arc lengths less the centre differ in 76 of 200
        s, c = rng.uniform(-300, 300, (40, 2)), rng.uniform(-300, 300, 2)
        p = s - c
        cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
        assert np.array_equal(_Views([None], [s]).polar(0, 0, c)[2], cum)
    for _ in range(50):
        c = rng.uniform(-50, 150, 2)
        th = np.concatenate([np.linspace(-1, 1, 7), np.linspace(1, -1, 7)[1:], np.linspace(-1, 1, 7)[1:]])
        th = th + rng.normal(0, 0.05, len(th))
        rad = rng.uniform(5, 40, len(th))
        s = np.stack([c[0] + rad * np.cos(th), c[1] + rad * np.sin(th)], axis=1)
        u_start = math.atan2(s[0, 1] - c[1], s[0, 0] - c[0])
        views = _Views([None], [s])
        p = s - c
        u = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
        u += u_start - u[0]
        hit = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
        cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
        at = (cum[hit] + u[hit] / (u[hit] - u[hit + 1]) * (cum[hit + 1] - cum[hit])) / cum[-1]
        middle = [float((at[0] + at[-1]) / 2)] if len(hit) > 1 else []   # two crossings equally far
        assert np.array_equal(views.polar(0, 0, c)[2], cum)
        for sign in (1.0, -1.0):
            for f in rng.uniform(0, 1, 2).tolist() + middle:
                for frac in (f, float(np.nextafter(f, 0)), float(np.nextafter(f, 1))):
                    assert views.ray_radius(0, 0, c, 0.0, u_start, sign, frac) == \
                        reference_ray_radius(s, c, 0.0, u_start, sign, frac)


# ------------------------------------------------------------------ homotopy words by rank


def reference_homotopy_word(points, centres):
    """The (n, m) version the ranked one replaced."""
    V = np.asarray(points, dtype=float).reshape(-1, 2)
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    if len(C) == 0 or len(V) < 2:
        return ()
    vx, vy = V[:, 0][:, None], V[:, 1][:, None]
    cx, cy = C[:, 0][None, :], C[:, 1][None, :]
    right = (vx > cx) | ((vx == cx) & (vy > cy))
    seg, cen = np.nonzero(right[1:] != right[:-1])
    if len(seg) == 0:
        return ()
    going_right = right[seg + 1, cen]
    o = ts.orient_many(V[seg], V[seg + 1], C[cen])
    if np.any(o == 0):
        raise ValueError("through a centre")
    above = np.where(going_right, o < 0, o > 0)
    seg, cen, going_right = seg[above], cen[above], going_right[above]
    rank = np.empty(len(C), dtype=np.int64)
    rank[np.lexsort((C[:, 1], C[:, 0]))] = np.arange(len(C))
    key = np.where(going_right, rank[cen], -rank[cen])
    order = np.lexsort((key, seg))
    return ts.free_reduce((int(cen[i]), 1 if going_right[i] else -1) for i in order)


@pytest.mark.parametrize("seed", range(40))
def test_homotopy_word_by_rank_is_the_matrix_ones(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(0, 60))
    C = rng.uniform(0, 100, (m, 2))
    if seed % 3 == 0:   # a lattice: vertices and centres sharing x (the tie rule), some sharing y
        C = np.unique(np.round(C / 5) * 5, axis=0)
    n = int(rng.integers(1, 600))
    P = np.cumsum(rng.normal(0, 6, (n, 2)), axis=0) + 50
    if seed % 3 == 0:
        P = np.round(P / 5) * 5 + np.where(rng.random((n, 1)) < 0.5, 0.0, 2.5)
    try:
        want = reference_homotopy_word(P, C)
    except ValueError:
        with pytest.raises(ValueError):
            word.homotopy_word(P, C)
        return
    assert word.homotopy_word(P, C) == want


# ------------------------------------------------------------------ the passes of the crossings, at once


def reference_passes(table, hits, cums, directions=None):
    """The per-hit loop the vectorised topology._passes replaced."""
    passes = [[] for _ in cums]
    for c, h in enumerate(h for h in hits if h.kind == "cross"):
        for side, (seg, t) in enumerate(((h.i, h.t), (h.j, h.u))):
            k, i = int(table.strand[seg]), int(table.index[seg])
            s = cums[k][i] + t * (cums[k][i + 1] - cums[k][i])
            d = (directions or {}).get((h, side))
            if d is None:
                d = table.ends[seg] - table.starts[seg]
            passes[k].append((float(s), c, d / np.hypot(*d)))
    for lst in passes:
        lst.sort(key=lambda e: e[0])
    return passes


@pytest.mark.parametrize("seed", range(30))
def test_passes_at_once_are_the_per_hit_ones(seed, monkeypatch):
    from pipeline.geom import topology

    rng = np.random.default_rng(seed)
    curves = []
    for _ in range(int(rng.integers(1, 4))):
        walk = np.cumsum(rng.normal(0, 10, (int(rng.integers(3, 60)), 2)), axis=0)
        curves.append(np.round(walk) if seed % 3 == 0 else walk)   # lattice: vertex crossings, chords
    seen = []
    real = topology._passes

    def both(table, hits, cums, directions=None):
        got, rows = real(table, hits, cums, directions)
        seen.append((got, rows, reference_passes(table, hits, cums, directions)))
        return got, rows

    monkeypatch.setattr(topology, "_passes", both)
    pc = topology.plane_crossings(curves, vertex_gap=topology.CODE_TOL_MM, eps=topology.CODE_TOL_MM)
    topology.resolve_vertex_crossings(pc, curves, topology.CODE_TOL_MM)
    for got, rows, want in seen:
        assert [[(s, c) for s, c, _ in lst] for lst in got] == [[(s, c) for s, c, _ in lst] for lst in want]
        assert all(np.array_equal(a[2], b[2]) for g, w in zip(got, want) for a, b in zip(g, w))
        assert [[r // 2 for r in lst] for lst in rows] == [[c for _, c, _ in lst] for lst in got]
