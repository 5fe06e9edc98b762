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
    leaves a wall thinner than ``wall``."""
    import shapely

    flags = [np.zeros(len(geoms), dtype=bool) for _ in directions]
    for region in regions:
        boundary = region.boundary
        shapely.prepare(boundary)  # an indexed within-distance test first: most points are far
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
            bad[cand[np.abs(v @ np.asarray(d, dtype=np.float64)) / norm < 0.42]] = True  # edge within 25°
    return flags
