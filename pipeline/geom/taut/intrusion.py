"""Whether a polyline enters a disc: the taut solver's input check
(:func:`pipeline.geom.taut.path.taut_path`), on the segment-disc pairs near enough to
matter rather than on every pair."""

from __future__ import annotations

import numpy as np

from pipeline.geom.taut.discs import offset_distance

INTRUSION_BLOCK = 200_000  # segments × discs per block of the report's order, and per dense chunk
LONG_SEGMENT = 8.0  # segments longer than this × the mean are measured against every disc


def first_intrusion(P, C, R, allowed):
    """(segment, disc, distance mm) of a segment of P that comes nearer than R − ``allowed``
    to a centre of C, or None: in blocks of ``INTRUSION_BLOCK // len(C)`` segments, the
    first block with one, and in it the least slack (the first such segment, then disc).

    A segment is at least |c − a| − |b − a| from c (a its start), so only a segment whose
    start is within R − allowed + its length (+ 1 µm, far above rounding) of a centre, in
    x and in y, can come that near. For the segments up to :data:`LONG_SEGMENT` × the
    mean length those are found per disc by binary search in their starts sorted by x;
    the few longer ones are measured against every disc; both in bounded chunks. Each
    pair is measured by :func:`pipeline.geom.taut.discs.offset_distance`, the formula of
    :func:`~pipeline.geom.taut.discs.seg_dist` (so the same floats).
    O(n log n + nearby pairs) instead of O(n·m): the taut solver's input check
    (:func:`pipeline.geom.taut.path.taut_path`) was a tenth of the layout of a chain of 20
    overhands."""
    a, b = P[:-1], P[1:]
    need = float(R.max()) - allowed
    if need <= 0.0 or not len(a):
        return None   # no segment can come nearer than a non-positive distance
    length = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    long = length > LONG_SEGMENT * float(length.mean())
    longs = np.flatnonzero(long)
    short = None if not len(longs) else np.flatnonzero(~long)   # None: every segment
    found = [_near_pairs(a, b, C, R, allowed, short, need + float(length[~long].max()) + 1e-6)]
    rows = max(1, INTRUSION_BLOCK // len(C))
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


def _near_pairs(a, b, C, R, allowed, segs, reach):
    """The intruding pairs among segments ``segs`` (short; None: all) and the discs: per
    disc, the segments whose starts lie within ``reach`` in x (a binary search in the starts
    sorted by x), then in y; the discs in groups of at most :data:`INTRUSION_BLOCK` pairs."""
    order = np.argsort(a[:, 0], kind="stable") if segs is None else segs[np.argsort(a[segs, 0], kind="stable")]
    xs = a[order, 0]
    lo = np.searchsorted(xs, C[:, 0] - reach, side="left")
    count = np.searchsorted(xs, C[:, 0] + reach, side="right") - lo
    total = np.cumsum(count)
    found, start = [], 0
    while start < len(C):   # discs start..stop−1: at most INTRUSION_BLOCK pairs, or one disc
        base = total[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(total, base + INTRUSION_BLOCK, side="right")))
        cnt = count[start:stop]
        first = np.cumsum(cnt) - cnt
        seg = order[np.arange(int(cnt.sum())) - np.repeat(first - lo[start:stop], cnt)]
        disc = np.repeat(np.arange(start, stop), cnt)
        near = np.abs(a[seg, 1] - C[disc, 1]) <= reach
        found.append(_bad_pairs(a, b, C, R, allowed, seg[near], disc[near]))
        start = stop
    return tuple(np.concatenate([f[n] for f in found]) for n in range(4))


def _bad_pairs(a, b, C, R, allowed, seg, disc):
    """(seg, disc, slack, distance) of the given pairs whose slack is below −``allowed``."""
    dist = offset_distance(b[seg, 0] - a[seg, 0], b[seg, 1] - a[seg, 1], C[disc, 0] - a[seg, 0], C[disc, 1] - a[seg, 1])
    slack = dist - R[disc]
    bad = slack < -allowed
    return seg[bad], disc[bad], slack[bad], dist[bad]
