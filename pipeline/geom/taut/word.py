"""The homotopy word of a polyline among point punctures (:func:`homotopy_word`), the
invariant the taut solver keeps (:mod:`pipeline.geom.taut.path`), read from crossings
with upward rays and decided with the exact orientation predicate of
:mod:`pipeline.geom.taut.sleeve`."""

from __future__ import annotations

import numpy as np

from pipeline.geom.taut.sleeve import free_reduce, orient_many

__all__ = ["homotopy_word"]


def _lex_ranks(V, S) -> np.ndarray:
    """(n,) int: per vertex of ``V``, how many of the points ``S`` (sorted by x, then y) it is
    right of: ``(vx, vy) > (sx, sy)`` lexicographically (x greater, or x equal and y greater)."""
    xs = S[:, 0]
    below = np.searchsorted(xs, V[:, 0], side="left")        # x strictly less
    upto = np.searchsorted(xs, V[:, 0], side="right")        # x less or equal
    out = below.copy()
    for i in np.flatnonzero(upto > below).tolist():          # an x shared with a point: by y among those
        out[i] += int(np.searchsorted(S[below[i]:upto[i], 1], V[i, 1], side="left"))
    return out


def homotopy_word(points, centres) -> tuple[tuple[int, int], ...]:
    """Reduced word of a polyline in the free group on the punctures ``centres``.

    Each puncture ``i`` owns the upward ray ``x = cx_i, y > cy_i``; a crossing
    adds the letter ``(i, +1)`` when the path crosses it left -> right and
    ``(i, -1)`` right -> left; adjacent inverse letters are cancelled.

    Ties are broken by symbolic perturbation: the plane is sheared by an
    infinitesimal ``x' = x + eps * y``, i.e. a point is *right* of puncture c
    iff ``(x, y) > (cx, cy)`` lexicographically.  This makes every ray a
    half-open set (a vertex exactly on a ray counts as right of it), and makes
    rays of punctures with equal ``x`` disjoint parallel half-lines, so the
    complement of the rays stays simply connected and the word is a complete
    invariant: equal words <=> homotopic with the same fixed endpoints.
    Several rays crossed by one segment are ordered along the segment by the
    same lexicographic order (exact, no intersection parameters computed).

    Parameters
    ----------
    points : (n, 2) float, mm
        Polyline vertices; must not pass through a puncture.
    centres : (m, 2) float, mm
        Punctures.

    Returns
    -------
    tuple of (int, int)
        ``((index, +-1), ...)``, freely reduced.

    Raises
    ------
    ValueError
        If a segment passes exactly through a puncture (the word is undefined).

    Notes
    -----
    Cost O((n + m) log m + w log w) for the w raw crossings: with the punctures sorted
    in that lexicographic order, a vertex is right of exactly a prefix of them (its rank,
    a binary search), so a segment crosses the verticals of the punctures ranked between
    its two ends' ranks, and only those pairs are looked at.
    """
    V = np.asarray(points, dtype=float).reshape(-1, 2)
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    if len(C) == 0 or len(V) < 2:
        return ()
    by_rank = np.lexsort((C[:, 1], C[:, 0]))
    rank_of = _lex_ranks(V, C[by_rank])
    lo, hi = np.minimum(rank_of[:-1], rank_of[1:]), np.maximum(rank_of[:-1], rank_of[1:])
    count = hi - lo
    seg = np.repeat(np.arange(len(V) - 1), count)
    if len(seg) == 0:
        return ()
    ranks = np.arange(len(seg)) - np.repeat(np.cumsum(count) - count, count) + np.repeat(lo, count)
    cen = by_rank[ranks]
    going_right = np.repeat(rank_of[1:] > rank_of[:-1], count)   # the end is right of the punctures passed
    o = orient_many(V[seg], V[seg + 1], C[cen])
    if np.any(o == 0):
        raise ValueError("path passes exactly through a disc centre; its homotopy class is undefined")
    # The segment meets the (sheared) vertical through c above c iff c is right
    # of it when moving +x, left of it when moving -x.
    above = np.where(going_right, o < 0, o > 0)
    seg, cen, going_right = seg[above], cen[above], going_right[above]
    rank = np.empty(len(C), dtype=np.int64)
    rank[by_rank] = np.arange(len(C))
    key = np.where(going_right, rank[cen], -rank[cen])
    order = np.lexsort((key, seg))
    letters = ((int(cen[i]), 1 if going_right[i] else -1) for i in order)
    return free_reduce(letters)
