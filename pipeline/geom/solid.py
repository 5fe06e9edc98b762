"""Solid-modelling helpers over manifold3d: prisms, profiles, convex sweeps, mesh I/O.

Everything is in mm. Circles are made here as explicit polygons (``CIRCLE_SEGMENTS``
per turn) rather than through manifold3d's global circular-segment setting, so a
part's triangles never depend on what some other code set. Meshes leave this module
as plain arrays (float32 vertices, uint32 triangles), which pickle and hash stably.

The convex sweep is DESIGN §5's exact removal test: a convex body K translated by
a vector v sweeps exactly hull(K ∪ (K + v)). In the frame of a piece that moves by
v, every string capsule and rod cylinder moves by −v, so one boolean of the union
of those hulls against the resting piece decides the whole move.
"""

from __future__ import annotations

import math

import numpy as np

CIRCLE_SEGMENTS = 32
SPHERE_DIRECTIONS = None  # filled lazily: unit vectors of a capsule's end spheres


def _m():
    import manifold3d

    return manifold3d


def circle(centre, radius: float, segments: int = CIRCLE_SEGMENTS) -> np.ndarray:
    """(segments, 2) CCW polygon circumscribing the circle (mm): a hole cut from it
    is never smaller than the true circle."""
    k = np.arange(segments) * (2 * math.pi / segments)
    r = radius / math.cos(math.pi / segments)
    return np.column_stack([centre[0] + r * np.cos(k), centre[1] + r * np.sin(k)])


def cross_section(polygons):
    """CrossSection from shapely (Multi)Polygons or plain CCW contours, Positive fill."""
    m = _m()
    contours = []
    for poly in polygons:
        if hasattr(poly, "geoms"):
            for g in poly.geoms:
                contours.extend(_contours(g))
        elif hasattr(poly, "exterior"):
            contours.extend(_contours(poly))
        else:
            contours.append(np.ascontiguousarray(poly, dtype=np.float64))
    return m.CrossSection(contours, m.FillRule.Positive)


def _contours(poly):
    """Exterior CCW and holes CW (shapely's orientation is normalised here)."""
    from shapely.geometry.polygon import orient

    p = orient(poly, 1.0)
    out = [np.asarray(p.exterior.coords[:-1], dtype=np.float64)]
    out += [np.asarray(r.coords[:-1], dtype=np.float64) for r in p.interiors]
    return out


def prism(polygons, z0: float, z1: float):
    """Vertical prism over a plan region between heights z0 < z1 (mm)."""
    cs = cross_section(polygons)
    if cs.is_empty():
        return _m().Manifold()
    return cs.extrude(z1 - z0).translate((0.0, 0.0, z0))


def box(x0, y0, z0, x1, y1, z1):
    """Axis-aligned box between two corners (mm)."""
    return _m().Manifold.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))


def profile_on_line(profile_sz, origin, direction, width: float):
    """Extrude a profile drawn in (s, z) across a width, placed along a plan direction.

    The profile's s axis runs along ``direction`` from ``origin`` (plan point, mm), its
    z axis is height; the solid spans ``width`` centred on the line. Used for the
    channel's bends between a layer and a vertical hole.
    """
    m = _m()
    cs = m.CrossSection([np.ascontiguousarray(profile_sz, dtype=np.float64)], m.FillRule.Positive)
    solid = cs.extrude(width)  # (s, z, e), e in [0, width]
    tx, ty = float(direction[0]), float(direction[1])
    nx, ny = ty, -tx  # right normal: the map (s, z, e) -> plan keeps orientation (det +1)
    ox, oy = float(origin[0]) - width / 2 * nx, float(origin[1]) - width / 2 * ny
    return solid.transform(np.array([[tx, 0.0, nx, ox], [ty, 0.0, ny, oy], [0.0, 1.0, 0.0, 0.0]]))


def _sphere_dirs():
    global SPHERE_DIRECTIONS
    if SPHERE_DIRECTIONS is None:
        # an icosahedron's vertices and edge midpoints, pushed out so the hull of the
        # points contains the sphere (factor: the inradius of that hull is ≥ 0.93)
        g = (1 + 5 ** 0.5) / 2
        v = np.array([[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g], [0, -1, -g],
                      [0, 1, -g], [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]], dtype=np.float64)
        v /= np.linalg.norm(v, axis=1)[:, None]
        mids = []
        for i in range(12):
            for j in range(i + 1, 12):
                if np.dot(v[i], v[j]) > 0.4:
                    mids.append(v[i] + v[j])
        mids = np.array(mids)
        mids /= np.linalg.norm(mids, axis=1)[:, None]
        SPHERE_DIRECTIONS = np.vstack([v, mids]) / 0.93
    return SPHERE_DIRECTIONS


def capsule_points(p, q, radius: float) -> np.ndarray:
    """Points whose hull contains the capsule of radius ``radius`` around segment pq."""
    d = _sphere_dirs() * radius
    return np.vstack([np.asarray(p) + d, np.asarray(q) + d])


def cylinder_points(centre_xy, radius: float, z0: float, z1: float, segments: int = 24) -> np.ndarray:
    """Points whose hull contains the vertical cylinder (circumscribed polygon)."""
    ring = circle(centre_xy, radius, segments)
    return np.vstack([np.column_stack([ring, np.full(len(ring), z0)]),
                      np.column_stack([ring, np.full(len(ring), z1)])])


def hull(points):
    return _m().Manifold.hull_points(np.ascontiguousarray(points, dtype=np.float64))


def swept_union(point_sets, move=(0.0, 0.0, 0.0)):
    """Union of hull(K ∪ (K + move)) over convex bodies K given by their point sets."""
    m = _m()
    mv = np.asarray(move, dtype=np.float64)
    hulls = [hull(np.vstack([pts, pts + mv])) for pts in point_sets]
    hulls = [h for h in hulls if not h.is_empty()]
    if not hulls:
        return m.Manifold()
    return m.Manifold.batch_boolean(hulls, m.OpType.Add)


def union(solids):
    m = _m()
    solids = [s for s in solids if not s.is_empty()]
    if not solids:
        return m.Manifold()
    return m.Manifold.batch_boolean(solids, m.OpType.Add)


def overlap_volume(a, b) -> float:
    """Volume of a ∩ b (mm³); 0 for disjoint or touching solids."""
    if a.is_empty() or b.is_empty():
        return 0.0
    (ax0, ay0, az0, ax1, ay1, az1), (bx0, by0, bz0, bx1, by1, bz1) = a.bounding_box(), b.bounding_box()
    if ax1 <= bx0 or bx1 <= ax0 or ay1 <= by0 or by1 <= ay0 or az1 <= bz0 or bz1 <= az0:
        return 0.0
    return float((a ^ b).volume())


def arrays(solid):
    """(vertices float32 (n, 3), triangles uint32 (m, 3)) of a manifold."""
    mesh = solid.to_mesh()
    verts = np.ascontiguousarray(np.asarray(mesh.vert_properties, dtype=np.float32)[:, :3])
    tris = np.ascontiguousarray(np.asarray(mesh.tri_verts, dtype=np.uint32))
    return verts, tris


def from_arrays(vertices, triangles):
    """Manifold from arrays (as :func:`arrays` gives them)."""
    m = _m()
    return m.Manifold(m.Mesh(vert_properties=np.array(vertices, dtype=np.float32, order="C", copy=True),
                             tri_verts=np.array(triangles, dtype=np.uint32, order="C", copy=True)))


def edge_manifold_report(triangles) -> tuple:
    """(open edges, edges used more than twice or twice the same way) of a triangle list.

    A closed, consistently oriented mesh uses every directed edge exactly once and its
    reverse exactly once.
    """
    t = np.asarray(triangles, dtype=np.int64)
    if len(t) == 0:
        return 0, 0
    e = np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = int(e.max()) + 1
    key = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    uniq, counts = np.unique(key, return_counts=True)
    bad_dup = int((counts > 1).sum())
    present = np.isin(rev, uniq)
    return int((~present).sum()), bad_dup


def binary_stl(vertices, triangles) -> bytes:
    """Binary STL bytes (80 zero header bytes, float32 normals and vertices, mm)."""
    v = np.asarray(vertices, dtype=np.float32)
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    nrm = np.cross((b - a).astype(np.float64), (c - a).astype(np.float64))
    length = np.linalg.norm(nrm, axis=1)
    nrm = np.where(length[:, None] > 0, nrm / np.where(length > 0, length, 1.0)[:, None], 0.0)
    rec = np.zeros(len(t), dtype=[("n", "<f4", 3), ("a", "<f4", 3), ("b", "<f4", 3), ("c", "<f4", 3),
                                   ("attr", "<u2")])
    rec["n"], rec["a"], rec["b"], rec["c"] = nrm.astype(np.float32), a, b, c
    return bytes(80) + np.uint32(len(t)).tobytes() + rec.tobytes()


def transform_matrix(rotation_deg_about_x: float = 0.0, rotation_deg_about_z: float = 0.0,
                     translate=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4×4 matrix: rotate about x, then about z, then translate (mm)."""
    a, b = math.radians(rotation_deg_about_x), math.radians(rotation_deg_about_z)
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    out = np.eye(4)
    out[:3, :3] = np.round(rz @ rx, 15)
    out[:3, 3] = translate
    return out


def apply(solid, matrix4):
    return solid.transform(np.ascontiguousarray(np.asarray(matrix4, dtype=np.float64)[:3, :4]))
