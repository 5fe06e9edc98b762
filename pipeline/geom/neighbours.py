"""Fixed-radius neighbours in the plane, on a uniform grid of buckets.

What the stages asked of ``scipy.spatial.cKDTree`` (pairs closer than r, points near a
set of centres) and of ``scipy.spatial.distance.directed_hausdorff``, in numpy alone:
importing ``scipy.spatial`` pulls in ``scipy.sparse``, ``scipy.linalg`` and a clone of
every numpy submodule (``numpy.f2py``, ``numpy.testing``, …), 0.8–1.0 s of CPU, the
largest single cost of a cold cloverleaf build's diagram stage.

The decisions are the KD-tree's: a pair counts when ``dx·dx + dy·dy ≤ r·r``, the
squared distance summed in coordinate order as scipy sums it, so a pair exactly at
the radius counts in both (tests compare them on lattices, where many pairs sit at
it). Cost: O(n + P) for P candidate pairs, with buckets of side r (a point's
neighbours lie in its own bucket and the eight around it; each bucket pair is
visited once, from the lower of the two).
"""

from __future__ import annotations

import numpy as np

#: At most this many buckets along an axis (a tiny radius over a wide spread would
#: overflow the bucket keys); buckets may be larger than r, never smaller.
MAX_BUCKETS = 1 << 20
#: Candidate pairs generated per block, to bound the memory of dense clusters.
BLOCK_PAIRS = 1 << 21
#: Up to this many points every pair is measured (no buckets: a taut solve's discs).
ALL_PAIRS_N = 48


def _buckets(points: np.ndarray, radius: float, lo: np.ndarray):
    """(n, 2) int64 bucket coordinates of side ≥ ``radius`` (≥ span / MAX_BUCKETS)."""
    span = float(np.max(points.max(axis=0) - lo)) if len(points) else 0.0
    side = max(float(radius), span / MAX_BUCKETS, 1e-300)
    return np.floor((points - lo) / side).astype(np.int64)


def _group(keys: np.ndarray):
    """Points sorted by bucket key: (order, unique keys, start, count)."""
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    first = np.ones(len(sk), dtype=bool)
    first[1:] = sk[1:] != sk[:-1]
    start = np.flatnonzero(first)
    count = np.diff(np.r_[start, len(sk)])
    return order, sk[start], start, count


def _cross(starts_a, counts_a, starts_b, counts_b):
    """All (position in a, position in b) of each bucket pair, as two flat int64 arrays."""
    per = counts_a * counts_b
    total = int(per.sum())
    if not total:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    pair = np.repeat(np.arange(len(per)), per)
    k = np.arange(total) - np.repeat(np.cumsum(per) - per, per)
    cb = counts_b[pair]
    return starts_a[pair] + k // cb, starts_b[pair] + k % cb


def close_pairs(points, radius: float) -> np.ndarray:
    """(m, 2) int64: every pair ``i < j`` of ``points`` (n, 2) mm with squared distance
    ≤ ``radius``² (as ``cKDTree.query_pairs``), sorted by i, then j."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    r2 = float(radius) * float(radius)
    if len(pts) < 2 or not radius >= 0:
        return np.empty((0, 2), dtype=np.int64)
    if len(pts) <= ALL_PAIRS_N:
        dx = pts[:, None, 0] - pts[None, :, 0]
        dy = pts[:, None, 1] - pts[None, :, 1]
        i, j = np.nonzero(np.triu(dx * dx + dy * dy <= r2, 1))
        return np.stack([i, j], axis=1).astype(np.int64)
    lo = pts.min(axis=0)
    b = _buckets(pts, radius, lo)
    width = int(b[:, 1].max()) + 3   # keys (bx, by) → bx·width + by + 1: neighbours stay distinct
    order, keys, start, count = _group(b[:, 0] * width + b[:, 1] + 1)
    # Each bucket with itself, then with four of its eight neighbours: (0, 1), (1, −1), (1, 0), (1, 1).
    ga, gb = [np.arange(len(keys))], [np.arange(len(keys))]
    for offset in (1, width - 1, width, width + 1):
        at = np.searchsorted(keys, keys + offset)
        hit = (at < len(keys)) & (keys[np.minimum(at, len(keys) - 1)] == keys + offset)
        ga.append(np.flatnonzero(hit))
        gb.append(at[hit])
    ga, gb = np.concatenate(ga), np.concatenate(gb)
    ca, cb = count[ga], count[gb]
    blocks = np.cumsum(ca * cb) // BLOCK_PAIRS
    out = []
    for blk in range(int(blocks[-1]) + 1):
        sel = slice(*np.searchsorted(blocks, [blk, blk + 1]))
        pa, pb = _cross(start[ga[sel]], ca[sel], start[gb[sel]], cb[sel])
        keep = pa < pb   # within a bucket each pair once; across buckets pa < pb always
        i, j = order[pa[keep]], order[pb[keep]]
        dx = pts[i, 0] - pts[j, 0]
        dy = pts[i, 1] - pts[j, 1]
        close = dx * dx + dy * dy <= r2
        i, j = i[close], j[close]
        out.append(np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1))
    pairs = np.concatenate(out)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else pairs.reshape(0, 2)


def near_any(points, centres, radius: float) -> np.ndarray:
    """(n,) bool: which of ``points`` (n, 2) mm lie within ``radius`` of one of ``centres``
    (squared distance ≤ radius², as ``cKDTree.query_ball_point``)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    cen = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    out = np.zeros(len(pts), dtype=bool)
    if not len(pts) or not len(cen) or not radius >= 0:
        return out
    r2 = float(radius) * float(radius)
    lo = np.minimum(pts.min(axis=0), cen.min(axis=0))
    both = _buckets(np.vstack([pts, cen]), radius, lo)
    width = int(both[:, 1].max()) + 3
    key = both[:, 0] * width + both[:, 1] + 1
    order, keys, start, count = _group(key[:len(pts)])
    for dxk in (-1, 0, 1):
        for dyk in (-1, 0, 1):
            want = key[len(pts):] + dxk * width + dyk
            at = np.searchsorted(keys, want)
            hit = (at < len(keys)) & (keys[np.minimum(at, len(keys) - 1)] == want)
            c, nb = np.flatnonzero(hit), at[hit]
            pc, pp = _cross(c, np.ones(len(c), np.int64), start[nb], count[nb])
            i = order[pp]
            dx = pts[i, 0] - cen[pc, 0]
            dy = pts[i, 1] - cen[pc, 1]
            out[i[dx * dx + dy * dy <= r2]] = True
    return out


def directed_hausdorff(a, b, chunk: int = 4096) -> float:
    """max over ``a`` of the distance (mm) to the nearest point of ``b`` (both (n, 2)):
    the square root of the largest least squared distance, as scipy computes it."""
    pa = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    pb = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    if not len(pa) or not len(pb):
        raise ValueError("directed_hausdorff needs points on both sides")
    worst = 0.0
    step = max(1, (1 << 22) // len(pb))
    for s in range(0, len(pa), min(step, chunk)):
        q = pa[s:s + min(step, chunk)]
        dx = q[:, None, 0] - pb[None, :, 0]
        dy = q[:, None, 1] - pb[None, :, 1]
        worst = max(worst, float((dx * dx + dy * dy).min(axis=1).max()))
    return float(np.sqrt(worst))
