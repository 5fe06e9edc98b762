"""Whether a polyline enters a disc: the taut solver's input check
(:func:`pipeline.geom.taut.path.taut_path`), by a grid rather than every pair."""

from __future__ import annotations

import numpy as np

INTRUSION_BLOCK = 200_000  # segments × discs per block of the report's order, and per dense chunk
LONG_SEGMENT = 8.0  # segments longer than this × the median are measured against every disc


def first_intrusion(P, C, R, allowed):
    """(segment, disc, distance mm) of a segment of P that comes nearer than R − ``allowed``
    to a centre of C, or None: in blocks of ``INTRUSION_BLOCK // len(C)`` segments, the
    first block with one, and in it the least slack (the first such segment, then disc).

    A segment is at least |c − a| − |b − a| from c (a its start), so only a segment whose
    start is within R − allowed + its length (+ 1 µm, far above rounding) of a centre, in
    x and in y, can come that near. The starts of the segments up to :data:`LONG_SEGMENT`
    × the median length are binned on a grid of that reach, and each disc takes the 3 × 3
    cells around it; the few longer ones are measured against every disc, in chunks. Each
    pair is measured as :func:`pipeline.geom.taut.discs.seg_dist` measures (the same
    operations, so the same floats).
    O(n log n + nearby pairs) instead of O(n·m): the taut solver's input check
    (:func:`pipeline.geom.taut.path.taut_path`) was a tenth of the layout of a chain of 20
    overhands."""
    a, b = P[:-1], P[1:]
    need = float(R.max()) - allowed
    if need <= 0.0 or not len(a):
        return None   # no segment can come nearer than a non-positive distance
    length = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    long = length > LONG_SEGMENT * float(np.median(length))
    found = [_near_pairs(a, b, C, R, allowed, np.flatnonzero(~long), need)]
    rows = max(1, INTRUSION_BLOCK // len(C))
    longs = np.flatnonzero(long)
    for k in range(0, len(longs), rows):
        seg = np.repeat(longs[k:k + rows], len(C))
        found.append(_bad_pairs(a, b, C, R, allowed, seg, np.tile(np.arange(len(C)), len(longs[k:k + rows]))))
    seg, disc, slack, dist = (np.concatenate([f[n] for f in found]) for n in range(4))
    if not len(seg):
        return None
    step = max(1, INTRUSION_BLOCK // len(C))
    block = np.flatnonzero(seg // step == int(seg.min()) // step)
    pick = block[np.lexsort((disc[block], seg[block], slack[block]))[0]]
    return int(seg[pick]), int(disc[pick]), float(dist[pick])


def _near_pairs(a, b, C, R, allowed, segs, need):
    """The intruding pairs among segments ``segs`` (short) and the discs, by a grid of their starts."""
    if not len(segs):
        return _bad_pairs(a, b, C, R, allowed, segs, segs)
    reach = need + float(np.hypot(b[segs, 0] - a[segs, 0], b[segs, 1] - a[segs, 1]).max()) + 1e-6
    origin = a[segs].min(axis=0) - reach
    cells = np.floor((a[segs] - origin) / reach).astype(np.int64)
    ny = int(cells[:, 1].max()) + 1
    key = cells[:, 0] * ny + cells[:, 1]
    order = np.argsort(key, kind="stable")
    keys = key[order]
    at = np.floor((C - origin) / reach).astype(np.int64)
    lo_all, count_all, disc_all = [], [], []
    for ox in (-1, 0, 1):
        for oy in (-1, 0, 1):
            cx, cy = at[:, 0] + ox, at[:, 1] + oy
            k = np.where((cy >= 0) & (cy < ny), cx * ny + cy, -1)   # off the grid's columns: no cell
            lo = np.searchsorted(keys, k, side="left")
            lo_all.append(lo)
            count_all.append(np.where(k >= 0, np.searchsorted(keys, k, side="right") - lo, 0))
            disc_all.append(np.arange(len(C)))
    lo, count, disc = np.concatenate(lo_all), np.concatenate(count_all), np.concatenate(disc_all)
    first = np.cumsum(count) - count
    seg = segs[order[np.arange(int(count.sum())) - np.repeat(first - lo, count)]]
    disc = np.repeat(disc, count)
    near = (np.abs(a[seg, 0] - C[disc, 0]) <= reach) & (np.abs(a[seg, 1] - C[disc, 1]) <= reach)
    return _bad_pairs(a, b, C, R, allowed, seg[near], disc[near])


def _bad_pairs(a, b, C, R, allowed, seg, disc):
    """(seg, disc, slack, distance) of the given pairs whose slack is below −``allowed``."""
    dx, dy = b[seg, 0] - a[seg, 0], b[seg, 1] - a[seg, 1]
    wx, wy = C[disc, 0] - a[seg, 0], C[disc, 1] - a[seg, 1]
    ll = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (wx * dx + wy * dy) / ll
    s = np.where(ll > 0, np.clip(s, 0.0, 1.0), 0.0)
    dist = np.hypot(wx - s * dx, wy - s * dy)
    slack = dist - R[disc]
    bad = slack < -allowed
    return seg[bad], disc[bad], slack[bad], dist[bad]
