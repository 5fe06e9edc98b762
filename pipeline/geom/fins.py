"""Fins a cut would leave: where a straight cut between fixture pieces runs within a wall
of a groove's edge and nearly parallel to it, the material between them is thinner than
a wall (DESIGN §5, "Parts can be printed"). Plan geometry (shapely), lengths in mm.
"""

from __future__ import annotations

import numpy as np


def cut_fault(segment, regions, cores, wall) -> float:
    """Length (mm) of a cut segment that leaves a thin fin (:func:`fin_length`) or
    crosses ``cores``, the steep parts of bends (``pipeline.arrangement.grooves.bend_cores``)."""
    from shapely.geometry import LineString

    fin = fin_length(segment, regions, wall)
    if cores is None or cores.is_empty:
        return fin
    line = LineString(segment)
    return fin + (float(line.intersection(cores).length) if line.length > 1e-9 else 0.0)


def fin_length(segment, regions, wall) -> float:
    """Length (mm) of a cut segment that runs within a wall of a groove edge nearly
    parallel to it — where the cut would leave a fin thinner than the wall."""
    import shapely

    a, b = (np.asarray(p, dtype=np.float64) for p in segment)
    length = float(np.linalg.norm(b - a))
    if length < 1e-9:
        return 0.0
    d = (b - a) / length
    n = max(2, int(length / 0.25) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    (bad,) = fin_flags(shapely.points(pts), regions, wall, [d])
    return float(bad.sum()) * length / (n - 1)


def fin_flags(geoms, regions, wall, directions, close=None) -> list:
    """Per cut direction (unit 2-vectors), which points (shapely) a cut through them in
    that direction would leave a fin at: within a wall of a region's edge running within
    25° of the cut, the point outside the region (a groove crossed is no fin). ``close``
    (a bool array like the flags), if given, is set where a point is within a wall of a
    region's edge and outside it, whatever the direction: a cut turning a corner there
    leaves a wall thinner than ``wall``.

    Cost: per region, a nearest-segment query of every point within a wall
    (:func:`nearest_on_boundary`): O(n log e) for n points and e edge segments, where
    GEOS' plain distance and shortest line are O(n · e) (the rasters of the shoelace's
    staircases: 2.7 → 0.6 s).
    """
    import shapely

    flags = [np.zeros(len(geoms), dtype=bool) for _ in directions]
    for region in regions:
        near, dist, foot = nearest_on_boundary(region, geoms, wall)
        keep = (dist < wall) & (dist > 1e-9)
        cand, foot = near[keep], foot[keep]
        if not len(cand):
            continue
        shapely.prepare(region)
        inside = shapely.contains(region, geoms[cand])
        cand, foot = cand[~inside], foot[~inside]
        if not len(cand):
            continue
        if close is not None:
            close[cand] = True
        v = shapely.get_coordinates(geoms[cand]) - foot
        norm = np.linalg.norm(v, axis=1)
        norm = np.where(norm > 0, norm, 1.0)
        for bad, d in zip(flags, directions):
            bad[cand[np.abs(v @ np.asarray(d, dtype=np.float64)) / norm < 0.42]] = True  # edge within 25°
    return flags


_EDGE_TREES: dict = {}  # id(region) → (region, its edge segments, their STRtree): regions recur across calls
_EDGE_TREES_KEPT = 32


def nearest_on_boundary(region, points, reach: float):
    """The points (shapely) within ``reach`` mm of ``region``'s boundary: their indices,
    their distances to it (mm) and their nearest points on it ((m, 2) float, mm) — GEOS'
    ``distance`` and ``shortest_line`` to the whole boundary, to the last bit.

    Those take the first segment, in the boundary's order, at the least point–segment
    distance; here an STRtree of the segments finds every segment at that distance, and
    the first of them gives the foot (``shortest_line`` to that one segment). A point
    within ``reach`` may come with one a hair beyond it (the query's bound has 1e-6 of
    slack): callers compare the distances themselves.
    """
    import shapely

    lines, tree = _edge_tree(region)
    (at, seg), dist = tree.query_nearest(points, max_distance=reach * (1 + 1e-6) + 1e-9, return_distance=True,
                                         all_matches=True)
    near, first_of = np.unique(at, return_inverse=True)
    first = np.full(len(near), len(lines), dtype=np.int64)
    np.minimum.at(first, first_of, seg)
    best = np.full(len(near), np.inf)
    np.minimum.at(best, first_of, dist)
    foot = shapely.get_coordinates(shapely.shortest_line(points[near], lines[first])).reshape(-1, 2, 2)[:, 1]
    return near, best, foot


def _edge_tree(region):
    import shapely

    hit = _EDGE_TREES.get(id(region))
    if hit is not None and hit[0] is region:
        return hit[1], hit[2]
    segments = [np.zeros((0, 2, 2))]
    for part in shapely.get_parts(region.boundary):
        c = shapely.get_coordinates(part)
        segments.append(np.stack([c[:-1], c[1:]], axis=1))
    lines = shapely.linestrings(np.concatenate(segments))
    tree = shapely.STRtree(lines)
    if len(_EDGE_TREES) >= _EDGE_TREES_KEPT:
        _EDGE_TREES.pop(next(iter(_EDGE_TREES)))
    _EDGE_TREES[id(region)] = (region, lines, tree)
    return lines, tree
