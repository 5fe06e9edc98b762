"""The crossings of sampled curves that differ from already-decided ones in a few pieces.

The cell test tries several stacking orders of the same taut paths
(:mod:`pipeline.geom.taut.certify`): after the first, each flips the passes of one rod,
which moves the samples of a few pieces of the curves (the flipped arcs and the
tangent segments beside them) and leaves every other sample as it was, to the bit.
Re-deciding every segment pair of the whole curve for each of them made a removal trial
of the rods stage cost O(shared rods × samples): the chain of 10 overhands spent 69 %
of that stage in its code checks, most of them flips.

:func:`updated_crossings` gives the :class:`pipeline.geom.topology.PlaneCrossings` of the
new curves from those of the old: a hit between two segments that are the same in
both is carried over (its kind, parameters and point are functions of the two
segments' coordinates and of whether they are neighbours, which the update checks are
unchanged); every pair with a changed segment is found (boxes that touch,
:func:`pipeline.geom.planar.candidate_pairs` on the changed segments and those near
them) and decided (:func:`pipeline.geom.planar.decide_pairs`) as a full run decides
it. So the hits are the full run's, in its order; a test compares them on random flips.
Where the samples do not line up as expected (a piece that gained or lost a sample), it
returns None and the caller runs in full.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pipeline.geom import planar

REACH = 2  # pieces on each side of a changed one whose samples may move (module docstring)


def updated_crossings(base, base_owner, curves, owner, changed, *, vertex_gap: float, eps: float):
    """The :class:`~pipeline.geom.topology.PlaneCrossings` of ``curves``, from ``base``.

    Parameters
    ----------
    base : PlaneCrossings
        Of the old curves (``plane_crossings`` with the same ``vertex_gap`` and ``eps``).
    base_owner, owner : list of (n_i,) int
        Per strand, the piece each sample of the old and the new curve came from
        (non-decreasing).
    curves : list of (n_i, 2) float, mm
        The new curves, one per strand, as the old.
    changed : list of set of int
        Per strand, the pieces whose samples were computed differently (a lifted arc).
        A sample depends on its piece and on the piece before it (the repeated end
        point is dropped), a segment's ends on its neighbours' lifts: every piece
        within :data:`REACH` of a changed one is taken as moved.

    Returns
    -------
    PlaneCrossings or None
        None where the unchanged pieces' samples are not the old ones, or do not
        line up; then run :func:`pipeline.geom.topology.plane_crossings` in full.
    """
    from pipeline.geom.topology import crossings_of

    table = planar.segment_table(curves)
    old = base.table
    if len(curves) != int(old.strand.max(initial=-1)) + 1:
        return None
    new_to_old = np.full(len(table.strand), -1, dtype=np.int64)
    offset_new = offset_old = 0
    for k, pts in enumerate(curves):
        n_new, n_old = len(pts) - 1, len(base_owner[k]) - 1
        m = _strand_map(base_owner[k], owner[k], changed[k])
        if m is None:
            return None
        new_to_old[offset_new:offset_new + n_new][m >= 0] = m[m >= 0] + offset_old
        offset_new, offset_old = offset_new + n_new, offset_old + n_old
    mapped = np.flatnonzero(new_to_old >= 0)
    image = new_to_old[mapped]
    if not _lines_up(table, old, mapped, image):
        return None
    old_to_new = np.full(len(old.strand), -1, dtype=np.int64)
    old_to_new[image] = mapped
    hits = [dataclasses.replace(h, i=int(old_to_new[h.i]), j=int(old_to_new[h.j])) for h in base.hits
            if old_to_new[h.i] >= 0 and old_to_new[h.j] >= 0]
    moved = np.flatnonzero(new_to_old < 0)
    if len(moved):
        hits += planar.decide_pairs(table, _pairs_with(table, moved), vertex_gap=vertex_gap, eps=eps)
    hits.sort(key=lambda h: (h.i, h.j))
    return crossings_of(table, hits, curves)


def _strand_map(old_owner, new_owner, changed) -> np.ndarray | None:
    """Per new segment of one strand, its old segment's index, or −1 where it may have moved."""
    old_owner, new_owner = np.asarray(old_owner), np.asarray(new_owner)
    pieces = int(max(old_owner[-1], new_owner[-1])) + 1
    moved = np.zeros(pieces + 2 * REACH + 1, dtype=bool)
    for n in changed:
        moved[max(n - REACH, 0):n + REACH + 1] = True
    moved = moved[:pieces]
    first_old = np.searchsorted(old_owner, np.arange(pieces), side="left")
    first_new = np.searchsorted(new_owner, np.arange(pieces), side="left")
    count_old = np.searchsorted(old_owner, np.arange(pieces), side="right") - first_old
    count_new = np.searchsorted(new_owner, np.arange(pieces), side="right") - first_new
    if np.any(~moved & (count_old != count_new)):
        return None
    start, end = new_owner[:-1], new_owner[1:]   # the pieces of each new segment's two ends
    keep = ~moved[start] & ~moved[end]
    out = np.full(len(start), -1, dtype=np.int64)
    s = np.flatnonzero(keep)
    out[s] = s - first_new[start[s]] + first_old[start[s]]
    return out


def _lines_up(table, old, mapped, image) -> bool:
    """The carried segments are the old ones, in the same order, with the same neighbours."""
    if not len(mapped):
        return True
    if np.any(np.diff(image) <= 0):
        return False
    if not (np.array_equal(table.starts[mapped], old.starts[image])
            and np.array_equal(table.ends[mapped], old.ends[image])
            and np.array_equal(table.strand[mapped], old.strand[image])):
        return False
    # neighbours: consecutive carried segments of a strand are consecutive in both tables, or in neither
    nxt_new = (np.diff(mapped) == 1) & (table.strand[mapped[1:]] == table.strand[mapped[:-1]])
    nxt_old = (np.diff(image) == 1) & (old.strand[image[1:]] == old.strand[image[:-1]])
    return bool(np.array_equal(nxt_new, nxt_old))


def _pairs_with(table, moved) -> np.ndarray:
    """(m, 2) int, sorted: every pair i < j of segments whose boxes touch, one of them in
    ``moved`` (the pairs :func:`planar.candidate_pairs` gives, restricted to those)."""
    lo = np.minimum(table.starts, table.ends)
    hi = np.maximum(table.starts, table.ends)
    box_lo, box_hi = lo[moved].min(axis=0), hi[moved].max(axis=0)
    near = np.flatnonzero(np.all((lo <= box_hi) & (hi >= box_lo), axis=1))   # moved ones included
    sub = planar.SegmentTable(table.starts[near], table.ends[near], table.strand[near], table.index[near])
    pairs = near[planar.candidate_pairs(sub)]
    is_moved = np.zeros(len(table.strand), dtype=bool)
    is_moved[moved] = True
    pairs = pairs[is_moved[pairs[:, 0]] | is_moved[pairs[:, 1]]]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
