"""Solid-modelling helpers over manifold3d: prisms, profiles, convex sweeps, mesh I/O.

Everything is in mm. Circles are made here as explicit polygons (``CIRCLE_SEGMENTS``
per turn) rather than through manifold3d's global circular-segment setting, so a
part's triangles never depend on what some other code set. Meshes leave this module
as plain arrays (float32 vertices, uint32 triangles), which pickle and hash stably.

Every number that enters manifold3d here is first put on the declared grid
(:mod:`pipeline.geom.grid`): polygon contours, heights, box corners, hull points,
translations and transform matrices. A boolean of grid inputs uses only IEEE basic
arithmetic, so its result is the same on every CPU; :func:`arrays` then snaps the
result's vertices too and orders them canonically (the writer's grid).

The convex sweep is DESIGN §5's exact removal test: a convex body K translated by
a vector v sweeps exactly hull(K ∪ (K + v)). In the frame of a piece that moves by
v, every string capsule and rod cylinder moves by −v, so one boolean of the union
of those hulls against the resting piece decides the whole move.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.grid import GRID_MM, snap, snap_float, snap_rotation

CIRCLE_SEGMENTS = 32
FIN_MM3 = 1e-3  # a component smaller than this is a boolean's residue (a fin), not a feature
SPHERE_DIRECTIONS = None  # filled lazily: unit vectors of a capsule's end spheres


def _m():
    from pipeline.geom.manifold_pool import manifold3d_module

    return manifold3d_module()


def circle(centre, radius: float, segments: int = CIRCLE_SEGMENTS) -> np.ndarray:
    """(segments, 2) CCW polygon circumscribing the circle (mm): a hole cut from it
    is never smaller than the true circle."""
    k = np.arange(segments) * (2 * math.pi / segments)
    r = radius / math.cos(math.pi / segments) + GRID_MM  # still circumscribing once snapped
    return snap(np.column_stack([centre[0] + r * np.cos(k), centre[1] + r * np.sin(k)]))


def circle_reach(radius: float, segments: int = CIRCLE_SEGMENTS) -> float:
    """How far (mm) from its centre a hole cut with :func:`circle` reaches: its snapped
    corners. Walls around a hole are spaced from this, not from ``radius``."""
    return radius / math.cos(math.pi / segments) + 2 * GRID_MM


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
    return m.CrossSection([np.ascontiguousarray(snap(c)) for c in contours], m.FillRule.Positive)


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
    z0, z1 = snap_float(z0), snap_float(z1)
    return cs.extrude(z1 - z0).translate((0.0, 0.0, z0))


def box(x0, y0, z0, x1, y1, z1):
    """Axis-aligned box between two corners (mm), on the grid."""
    x0, y0, z0, x1, y1, z1 = (snap_float(v) for v in (x0, y0, z0, x1, y1, z1))
    return _m().Manifold.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))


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
    """Convex hull of points (mm), snapped to the grid first."""
    return _m().Manifold.hull_points(np.ascontiguousarray(snap(points)))


def translate(solid, move):
    """``solid`` moved by ``move`` (mm), snapped to the grid."""
    return solid.translate(tuple(float(v) for v in snap(move)))


def swept_union(point_sets, move=(0.0, 0.0, 0.0)):
    """Union of hull(K ∪ (K + move)) over convex bodies K given by their point sets."""
    m = _m()
    mv = snap(move)
    hulls = []
    for pts in point_sets:
        p = snap(pts)
        hulls.append(hull(np.vstack([p, p + mv])))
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
    """(vertices float32 (n, 3), triangles uint32 (m, 3)) of a manifold, on the grid and
    in canonical order: what is written (see :func:`canonical_mesh`)."""
    return canonical_mesh(solid)


SLIVER_TOLERANCE_MM = 2 * GRID_MM  # slivers thinner than this are simplified away
FOLD_ROUNDS = 8  # rounds of collapsing folded slivers (each collapses every fold found)
FOLD_EDGE_MM = 16 * GRID_MM  # the longest edge collapsed to undo a fold (a sliver's, ~16 µm)


def canonical_mesh(solid, rounds: int = 4):
    """The writer's mesh of ``solid`` (:func:`_canonical_mesh`), free of self-intersections.

    A boolean can leave a sliver triangle a few micrometres wide on a flat face (a groove
    floor) that, once its corners are on the grid, lies folded over its neighbours: the
    same plane, the opposite normal. Each fold is undone by collapsing the shortest edge
    of the smaller triangle of the pair (its corners merge onto the lesser one, already
    on the grid: the surface moves by that edge, at most ``FOLD_EDGE_MM``), and the mesh
    is rebuilt; repeated while folds remain (at most ``FOLD_ROUNDS``). Intersections that
    are not slivers are left as they are, for verify to report.
    """
    from pipeline.geom.selfcross import self_intersections

    v, t = _canonical_mesh(solid, rounds, SLIVER_TOLERANCE_MM)
    for _ in range(FOLD_ROUNDS):
        # only a pair with an edge of at most FOLD_EDGE_MM can be collapsed: none, mostly
        short = _short_edged(v, t)
        pairs = self_intersections(v, t, limit=10_000, among=short) if short.any() else ()
        if not len(pairs):
            break
        collapsed = _collapse_folds(v, t, pairs)
        if collapsed is None:
            break
        v2, t2 = _canonical_mesh(collapsed, rounds, SLIVER_TOLERANCE_MM)
        if not _closed_as_read_back(v2, t2):  # the collapse pinched the surface: keep the folds
            break
        v, t = v2, t2
    return v, t


def _short_edged(v, t) -> np.ndarray:
    """(m,) bool: triangles with an edge of at most ``FOLD_EDGE_MM`` (float32 corners, as
    :func:`pipeline.geom.selfcross.self_intersections` sees them)."""
    if not len(t):
        return np.zeros(0, dtype=bool)
    p = np.asarray(v, dtype=np.float32).astype(np.float64)[np.asarray(t, dtype=np.int64)]
    e = np.stack([np.linalg.norm(p[:, (k + 1) % 3] - p[:, k], axis=1) for k in range(3)], axis=1)
    return e.min(axis=1) <= FOLD_EDGE_MM


def _closed_as_read_back(v, t) -> bool:
    """Whether the mesh, written as STL and read back (vertices merged by identical
    float32 coordinates), is closed, 2-manifold, one body and free of fins."""
    from pipeline.geom import meshcheck as mc

    vr, tr, dropped = mc.read_binary_stl(binary_stl(v, t), with_dropped=True)
    r = mc.mesh_report(vr, tr, dropped=dropped)
    return not (r.open_edges or r.nonmanifold_edges or r.misoriented_edges or r.fins or r.dropped_triangles
                or r.degenerate_triangles) and r.components == 1


def _collapse_folds(v, t, pairs):
    """The manifold with the shortest edge of the smaller triangle of every intersecting
    pair collapsed (onto its lesser vertex); None when nothing could be collapsed or the
    result is not a valid closed mesh."""
    m = _m()
    v64 = np.asarray(v, dtype=np.float64)
    t64 = np.asarray(t, dtype=np.int64)
    p = v64[t64]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    target = np.arange(len(v64))

    def root(i):
        while target[i] != i:
            i = target[i]
        return i

    for i, j in sorted({(int(a), int(b)) for a, b in pairs}):
        f = i if (area[i], i) <= (area[j], j) else j
        tri = t64[f]
        edges = [(tri[k], tri[(k + 1) % 3]) for k in range(3)]
        a, b = min(edges, key=lambda e: (float(np.linalg.norm(v64[e[0]] - v64[e[1]])), min(e), max(e)))
        if np.linalg.norm(v64[a] - v64[b]) > FOLD_EDGE_MM:  # not a sliver: left for verify to report
            continue
        ra, rb = root(int(a)), root(int(b))
        if ra != rb:
            target[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(i) for i in range(len(v64))])
    if np.array_equal(roots, np.arange(len(v64))):
        return None
    nt = roots[t64]
    keep = (nt[:, 0] != nt[:, 1]) & (nt[:, 1] != nt[:, 2]) & (nt[:, 2] != nt[:, 0])
    rebuilt = m.Manifold(m.Mesh64(vert_properties=np.ascontiguousarray(v64), tri_verts=nt[keep].astype(np.uint64)))
    return None if rebuilt.is_empty() else rebuilt


def _canonical_mesh(solid, rounds: int, sliver_mm: float):
    """The writer's mesh of ``solid``: vertices on the grid, merged by position, in a
    canonical order.

    manifold3d keeps float64 positions, and a boolean leaves vertices a few ulps apart
    that one float32 position would merge (an edge then shared by four triangles once a
    slicer reads the file), and coplanar faces leave zero-volume fins and slivers. So:
    components under ``FIN_MM3`` are dropped, slivers thinner than
    ``sliver_mm`` simplified away, vertices are snapped to the grid, vertices sharing a position merged and degenerate triangles
    dropped, and the mesh rebuilt as a manifold (which collapses what snapping made
    degenerate); repeated until every vertex is on the grid. Then vertices are sorted
    by (x, y, z), each triangle rotated to start at its least index (orientation kept)
    and triangles sorted, so the bytes depend only on the shape's triangles.

    Returns
    -------
    vertices : (n, 3) float32, mm
    triangles : (m, 3) uint32
    """
    m = _m()
    if solid.is_empty():
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    parts = solid.decompose()
    kept = [p for p in parts if abs(p.volume()) >= FIN_MM3]
    current = m.Manifold.compose(kept) if len(kept) != len(parts) else solid
    # slivers thinner than two cells go first (edge collapses, every surface moving by
    # less than that): snapping a corner by ≤ 0.85 µm could fold a thinner one over
    current = current.simplify(sliver_mm)
    if current.is_empty():
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    for _ in range(rounds):
        mesh = current.to_mesh64()
        v = snap(np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3])
        t = np.asarray(mesh.tri_verts, dtype=np.int64)
        v, t = _merge_positions(v, t)
        rebuilt = m.Manifold(m.Mesh64(vert_properties=np.ascontiguousarray(v), tri_verts=t.astype(np.uint64)))
        if rebuilt.is_empty():  # merging made it non-manifold: keep the snapped mesh as it was
            break
        back = np.asarray(rebuilt.to_mesh64().vert_properties, dtype=np.float64)[:, :3]
        current = rebuilt
        if np.array_equal(snap(back), back):
            mesh = current.to_mesh64()
            v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
            t = np.asarray(mesh.tri_verts, dtype=np.int64)
            break
    return _canonical_order(v, t)


def _merge_positions(v, t):
    """Merge vertices with equal positions; drop triangles that repeat a vertex."""
    uniq, inverse = np.unique(v, axis=0, return_inverse=True)
    t = inverse.reshape(-1)[t]
    keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 2] != t[:, 0])
    return uniq, t[keep]


def _canonical_order(v, t):
    """Vertices sorted lexicographically (x, y, z), each triangle rotated to start at its
    least index, triangles sorted; unused vertices dropped."""
    used = np.unique(t)
    v, t = v[used], np.searchsorted(used, t)
    order = np.lexsort((v[:, 2], v[:, 1], v[:, 0]))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    v, t = v[order], rank[t]
    first = np.argmin(t, axis=1)
    idx = (first[:, None] + np.arange(3)[None, :]) % 3
    t = np.take_along_axis(t, idx, axis=1)
    t = t[np.lexsort((t[:, 2], t[:, 1], t[:, 0]))]
    return np.ascontiguousarray(v.astype(np.float32)), np.ascontiguousarray(t.astype(np.uint32))


def from_arrays(vertices, triangles):
    """Manifold from arrays (as :func:`arrays` gives them)."""
    m = _m()
    return m.Manifold(m.Mesh(vert_properties=np.array(vertices, dtype=np.float32, order="C", copy=True),
                             tri_verts=np.array(triangles, dtype=np.uint32, order="C", copy=True)))


STL_RECORD = np.dtype([("n", "<f4", 3), ("a", "<f4", 3), ("b", "<f4", 3), ("c", "<f4", 3), ("attr", "<u2")])


def binary_stl(vertices, triangles) -> bytes:
    """Binary STL bytes (80 zero header bytes, float32 normals and vertices, mm).

    Normals use elementwise IEEE operations only (no BLAS, no reductions whose order
    could differ by CPU), so equal meshes give equal bytes everywhere."""
    v = np.asarray(vertices, dtype=np.float32)
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    u, w = (b - a).astype(np.float64), (c - a).astype(np.float64)
    nrm = np.stack([u[:, 1] * w[:, 2] - u[:, 2] * w[:, 1], u[:, 2] * w[:, 0] - u[:, 0] * w[:, 2],
                    u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]], axis=1)
    length = np.sqrt(nrm[:, 0] * nrm[:, 0] + nrm[:, 1] * nrm[:, 1] + nrm[:, 2] * nrm[:, 2])
    nrm = np.where(length[:, None] > 0, nrm / np.where(length > 0, length, 1.0)[:, None], 0.0) + 0.0
    rec = np.zeros(len(t), dtype=STL_RECORD)
    rec["n"], rec["a"], rec["b"], rec["c"] = nrm.astype(np.float32), a, b, c
    return bytes(80) + np.uint32(len(t)).tobytes() + rec.tobytes()


def transform_matrix(rotation_deg_about_x: float = 0.0, rotation_deg_about_z: float = 0.0,
                     translate=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4×4 matrix: rotate about x, then about z, then translate (mm)."""
    a, b = math.radians(rotation_deg_about_x), math.radians(rotation_deg_about_z)
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    out = np.eye(4)
    out[:3, :3] = snap_rotation(rz @ rx)
    out[:3, 3] = snap(translate)
    return out


def rigid_inverse(matrix4) -> np.ndarray:
    """Inverse of a 4×4 rigid motion [R t; 0 1]: [Rᵀ −Rᵀt; 0 1], in closed form (no
    LAPACK, whose kernels differ by CPU)."""
    m = np.asarray(matrix4, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -(m[:3, :3].T @ m[:3, 3])
    return out + 0.0


def rotation_z(deg: float) -> np.ndarray:
    """3×3 rotation about z by ``deg`` degrees, entries on the rotation grid."""
    a = math.radians(deg)
    return snap_rotation([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])


def apply(solid, matrix4):
    """``solid`` transformed by a 4×4 (or 3×4) matrix: rotation entries on the rotation
    grid, translation on the mm grid (manifold3d's own ``rotate`` takes sines of
    arbitrary angles from the C library, which differ by CPU)."""
    mat = np.asarray(matrix4, dtype=np.float64)[:3, :4].copy()
    mat[:, :3] = snap_rotation(mat[:, :3])
    mat[:, 3] = snap(mat[:, 3])
    return solid.transform(np.ascontiguousarray(mat))
