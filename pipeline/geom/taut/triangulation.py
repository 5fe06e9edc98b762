"""The sleeve's triangulation of the disc centres and a far frame, from GEOS.

:func:`pipeline.geom.taut.sleeve.point_geodesic` walks its polyline through a
triangulation of the centres inside a far square frame. Any triangulation serves the
walk and the funnel (the geodesic of a homotopy class is unique, and the bends' turning
references only pick an angle's branch, so the taut path's floats do not depend on
it); Delaunay's keeps the sleeves short. GEOS builds it (``shapely.delaunay_triangles``,
tolerance 0: every vertex is an input point, bit for bit), which spares a cold build
the import of ``scipy.spatial`` (0.8–1.0 s of CPU) and takes about half of Qhull's time.

The result is checked before it is used, so a degenerate input can only fall back to
Qhull, never pass: every corner maps back to an input point, every point is used,
every triangle is strictly counter-clockwise by the exact predicate, every edge is
used once in each direction except the frame's four, and there are 2n − 6 triangles
(Euler's count for n points whose hull is the frame's four corners). A ccw edge-manifold
with the square as its boundary covers the square exactly once: a triangulation.
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.taut.sleeve import orient_many


def frame_delaunay(pts: np.ndarray):
    """``(simplices, neighbours)`` (T, 3) int64 of ``pts`` (n, 2) mm, whose last four rows
    are the frame's corners, counter-clockwise, ``neighbours[t, j]`` the triangle across
    the edge opposite vertex j (−1 outside the frame); or None when GEOS's output does
    not check (module docstring)."""
    import shapely

    n = len(pts)
    if n < 4:
        return None
    parts = shapely.get_parts(shapely.delaunay_triangles(shapely.multipoints(pts)))
    coords = shapely.get_coordinates(parts)
    if len(parts) != 2 * n - 6 or len(coords) != 4 * len(parts):
        return None
    ids = {xy: i for i, xy in enumerate(map(tuple, pts.tolist()))}
    if len(ids) != n:
        return None
    try:
        simp = np.array([ids[xy] for xy in map(tuple, coords.reshape(-1, 4, 2)[:, :3].reshape(-1, 2).tolist())],
                        dtype=np.int64).reshape(-1, 3)
    except KeyError:
        return None
    if len(np.unique(simp)) != n:
        return None
    o = orient_many(pts[simp[:, 0]], pts[simp[:, 1]], pts[simp[:, 2]])
    if np.any(o == 0):
        return None
    flip = o < 0
    simp[flip] = simp[flip][:, [0, 2, 1]]
    # Directed edge opposite vertex j: (v[j+1], v[j+2]); its twin (reversed) is the neighbour's.
    a, b = simp[:, [1, 2, 0]].ravel(), simp[:, [2, 0, 1]].ravel()
    key, twin = a * n + b, b * n + a
    order = np.argsort(key, kind="stable")
    sk = key[order]
    if np.any(sk[1:] == sk[:-1]):
        return None
    at = np.minimum(np.searchsorted(sk, twin), len(sk) - 1)
    found = sk[at] == twin
    outer = np.flatnonzero(~found)
    frame = set(range(n - 4, n))
    if len(outer) != 4 or any(int(a[e]) not in frame or int(b[e]) not in frame for e in outer):
        return None
    neigh = np.where(found, order[at] // 3, -1).reshape(-1, 3)
    return simp, neigh


def frame_triangulation(pts: np.ndarray):
    """:func:`frame_delaunay`'s ``(simplices, neighbours)``; where GEOS's output does not
    check, Qhull's (``scipy.spatial.Delaunay``), then Qhull's on joggled input ("QJ") if it
    leaves a point out or makes a flat triangle (cocircular or collinear centres), every
    triangle made counter-clockwise by the exact predicate on the original coordinates."""
    got = frame_delaunay(pts)
    if got is not None:
        return got
    from scipy.spatial import Delaunay

    for opts in (None, "QJ"):
        tri = Delaunay(pts, qhull_options=opts)
        if len(getattr(tri, "coplanar", ())):
            continue
        simp = tri.simplices.astype(np.int64)
        neigh = tri.neighbors.astype(np.int64)
        o = orient_many(pts[simp[:, 0]], pts[simp[:, 1]], pts[simp[:, 2]])
        if np.any(o == 0):
            continue
        flip = o < 0
        simp[flip] = simp[flip][:, [0, 2, 1]]
        neigh[flip] = neigh[flip][:, [0, 2, 1]]
        return simp, neigh
    raise RuntimeError("could not triangulate the disc centres robustly")
