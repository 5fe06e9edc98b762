"""Mesh checks on STL bytes as written and read back (DESIGN §5, "What is written is what
was verified"). Pure numpy; no scipy, manifold3d or trimesh.

A slicer or trimesh does not see the solid a part was made from: it sees float32
triangle corners, and welds corners whose coordinates are identical. These checks judge
exactly that:

* :func:`read_binary_stl` — the bytes → vertices merged by identical float32 position;
* :func:`mesh_report` — edge use, orientation, components through shared edges, volume
  per component, zero-volume fins;
* the exact orientation predicates :func:`orient3d` and :func:`orient2d`, and the
  bounding-volume broad phase, that :mod:`pipeline.geom.selfcross` (self-intersections)
  builds on;
* :func:`min_wall_thickness` — the thinnest wall between opposing faces, exact per pair
  of faces (not sampled).

Bends of a centreline are judged in :mod:`pipeline.geom.bends`.

Each is deterministic (no randomness, stable sorts, ties broken by index) and
vectorised; none loops in Python over triangles.

Units are mm (lengths), mm² (areas), mm³ (volumes) and radians. Vertices are
``(n, 3)`` float32 as read from an STL (other dtypes are rounded to float32 where a
check needs exact arithmetic, see :mod:`pipeline.geom.selfcross`), triangles ``(m, 3)``
integer indices, counter-clockwise seen from outside (outward normals, right-hand rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pipeline.geom.components import connected_components
from pipeline.geom.grid import snap

# ----------------------------------------------------------------------------- reading

_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
assert _RECORD.itemsize == 50


def stl_corners(data) -> np.ndarray:
    """(m, 3, 3) float32 triangle corners (mm) of binary STL bytes, validated.

    Raises
    ------
    ValueError
        If the data is shorter than the header, its length disagrees with the declared
        count (truncated, trailing bytes, or an ASCII STL), or a coordinate is NaN or
        infinite.
    """
    buf = memoryview(data).cast("B")
    size = buf.nbytes
    if size < 84:
        raise ValueError(f"not a binary STL: {size} bytes, fewer than the 84 of its header and triangle count")
    m = int.from_bytes(buf[80:84], "little")
    need = 84 + 50 * m
    if size != need:
        ascii_hint = " (it starts with 'solid': an ASCII STL?)" if bytes(buf[:5]).lower() == b"solid" else ""
        raise ValueError(f"not a valid binary STL: the header declares {m} triangles, i.e. {need} bytes, but the "
                         f"data has {size} bytes{ascii_hint}")
    rec = np.frombuffer(buf, dtype=_RECORD, count=m, offset=84)
    corners = np.ascontiguousarray(rec["corners"], dtype=np.float32)
    if not np.isfinite(corners).all():
        bad = int(np.flatnonzero(~np.isfinite(corners.reshape(m, 9)).all(axis=1))[0])
        raise ValueError(f"not a valid binary STL: triangle {bad} has a NaN or infinite coordinate")
    return corners


def read_binary_stl(data, *, with_dropped: bool = False):
    """Triangles of a binary STL, corners merged by identical float32 position.

    Two corners become one vertex exactly when their three float32 coordinates are
    equal as numbers (so ``-0.0`` and ``0.0`` merge, and nothing else that differs in
    a bit does) — what trimesh's ``merge_vertices`` does at its default 8 decimals for
    every coordinate above 0.125 mm in magnitude, and what manifold3d's import does.
    The stored facet normals and attribute words are ignored (slicers recompute them).

    Parameters
    ----------
    data : bytes-like
        The whole file: an 80-byte header, a little-endian uint32 triangle count m,
        then m records of 50 bytes (normal, three corners, attribute).
    with_dropped : bool
        Also return the number of triangles dropped as degenerate.

    Returns
    -------
    vertices : (n, 3) float32
        Distinct corner positions in lexicographic (x, y, z) order (deterministic).
    triangles : (k, 3) int64
        Indices into ``vertices``, in file order, with the triangles whose merged
        corners repeat an index (zero area by construction) left out.
    dropped : int
        Only with ``with_dropped``: how many triangles were left out (m − k).

    Raises
    ------
    ValueError
        If the data is shorter than the header, its length disagrees with the
        declared count (truncated, trailing bytes, or an ASCII STL), or a coordinate
        is NaN or infinite.
    """
    corners = stl_corners(data).reshape(-1, 3)
    vertices, inverse = _merge_identical(corners)
    tri = inverse.reshape(-1, 3)
    repeated = (tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])
    tri = np.ascontiguousarray(tri[~repeated])
    if with_dropped:
        return vertices, tri, int(repeated.sum())
    return vertices, tri


def _merge_identical(points):
    """(unique rows in lexicographic order, inverse (k,) int64) of float32 (k, 3) points,
    rows equal as numbers (−0.0 == 0.0) counting as one."""
    p = points + np.float32(0.0)  # −0.0 + 0.0 = +0.0: one bit pattern per value
    if len(p) == 0:
        return np.zeros((0, 3), dtype=np.float32), np.zeros(0, dtype=np.int64)
    order = np.lexsort((p[:, 2], p[:, 1], p[:, 0]))
    s = p[order]
    new = np.empty(len(s), dtype=bool)
    new[0] = True
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    gid = np.cumsum(new) - 1
    inverse = np.empty(len(p), dtype=np.int64)
    inverse[order] = gid
    return np.ascontiguousarray(s[new]), inverse


# ----------------------------------------------------------------------------- topology


@dataclass(frozen=True)
class MeshReport:
    """What :func:`mesh_report` found (counts, volumes in mm³, areas in mm², points in mm).

    Edge classes are disjoint: an undirected edge is *open* when one triangle uses it,
    *non-manifold* when more than two do, *misoriented* when exactly two use it in the
    same direction. Components are connected through edges used by exactly two
    triangles (so two solids touching along an edge, or a fin hinged on one, count
    apart); they are listed in the order of their lowest triangle index.
    """

    vertices: int
    triangles: int
    open_edges: int
    nonmanifold_edges: int
    misoriented_edges: int
    max_edge_use: int
    degenerate_triangles: int
    dropped_triangles: int
    components: int
    volumes_mm3: tuple
    areas_mm2: tuple
    fins: int
    volume_mm3: float
    open_edge_at: tuple | None = None
    nonmanifold_edge_at: tuple | None = None
    misoriented_edge_at: tuple | None = None
    fin_at: tuple | None = None

    @property
    def is_ok(self) -> bool:
        """Every edge in exactly two triangles with opposite directions, one component of
        positive volume, no degenerate or dropped triangle."""
        return (self.triangles > 0 and self.open_edges == 0 and self.nonmanifold_edges == 0
                and self.misoriented_edges == 0 and self.degenerate_triangles == 0 and self.dropped_triangles == 0
                and self.components == 1 and self.fins == 0 and self.volume_mm3 > 0)

    def problems(self) -> list:
        """Human-readable list of what breaks :attr:`is_ok` (empty when it holds)."""
        out = []

        def at(p):
            return "" if p is None else f" (one at {p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f} mm)"

        if self.triangles == 0:
            out.append("no triangles")
        if self.open_edges:
            out.append(f"{self.open_edges} open edges{at(self.open_edge_at)}")
        if self.nonmanifold_edges:
            out.append(f"{self.nonmanifold_edges} edges in more than two triangles (up to {self.max_edge_use})"
                       f"{at(self.nonmanifold_edge_at)}")
        if self.misoriented_edges:
            out.append(f"{self.misoriented_edges} edges used twice in one direction{at(self.misoriented_edge_at)}")
        if self.degenerate_triangles:
            out.append(f"{self.degenerate_triangles} zero-area triangles")
        if self.dropped_triangles:
            out.append(f"{self.dropped_triangles} triangles with two corners at one position (dropped)")
        if self.components != 1 and self.triangles:
            out.append(f"{self.components} components")
        if self.fins:
            out.append(f"{self.fins} zero-volume components (fins){at(self.fin_at)}")
        if self.triangles and self.volume_mm3 <= 0:
            out.append(f"volume {self.volume_mm3:.6g} mm³ is not positive")
        return out


def _edges(triangles, n_vertices):
    """Directed edges of each triangle: rows 3f + k for edge k of triangle f.

    Returns (key of the undirected edge (3m,) int64, forward (3m,) bool: lower index first,
    lo (3m,), hi (3m,))."""
    t = np.asarray(triangles, dtype=np.int64)
    d0 = t.reshape(-1)
    d1 = np.roll(t, -1, axis=1).reshape(-1)
    lo, hi = np.minimum(d0, d1), np.maximum(d0, d1)
    return lo * np.int64(n_vertices) + hi, d0 < d1, lo, hi


def mesh_report(vertices, triangles, *, dropped: int = 0, fin_volume_mm3: float = 1e-3,
                fin_thickness_mm: float = 0.005, degenerate_area_mm2: float = 1e-10) -> MeshReport:
    """Edge, orientation, component and volume report of a triangle mesh.

    Parameters
    ----------
    vertices : (n, 3) float
    triangles : (m, 3) int
        Indices into ``vertices``; a triangle that repeats an index counts as degenerate
        and takes no part in edges or components.
    dropped : int
        Triangles already left out by the reader (``read_binary_stl(..., with_dropped=True)``),
        carried into the report.
    fin_volume_mm3, fin_thickness_mm : float
        A component is a *fin* when its |volume| is below ``fin_volume_mm3`` or its mean
        thickness 2|V|/A (volume over half its area) is below ``fin_thickness_mm`` — a
        double-sided sheet encloses nothing.
    degenerate_area_mm2 : float
        Triangles with area at most this are degenerate.

    Returns
    -------
    MeshReport

    Notes
    -----
    O(m log m) (one sort of the 3m edges, one connected-components pass). Signed
    volumes are Σ a·(b × c)/6 over each component's triangles, about the mesh's box centre.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    m = len(t)
    if m == 0:
        return MeshReport(len(v), 0, 0, 0, 0, 0, 0, int(dropped), 0, (), (), 0, 0.0)
    if t.min() < 0 or t.max() >= len(v):
        raise ValueError(f"triangle indices must lie in [0, {len(v)}), got [{t.min()}, {t.max()}]")
    rep = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 2] == t[:, 0])
    origin = (v.min(axis=0) + v.max(axis=0)) / 2 if len(v) else np.zeros(3)
    a, b, c = v[t[:, 0]] - origin, v[t[:, 1]] - origin, v[t[:, 2]] - origin
    cr = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cr, axis=1)
    degenerate = rep | (area <= degenerate_area_mm2)
    six_vol = np.einsum("ij,ij->i", a, np.cross(b, c))

    key, fwd, lo, hi = _edges(t, len(v))
    valid = np.repeat(~rep, 3)
    order = np.flatnonzero(valid)[np.argsort(key[valid], kind="stable")]
    ks = key[order]
    start = np.ones(len(ks), dtype=bool)
    start[1:] = ks[1:] != ks[:-1]
    gid = np.cumsum(start) - 1
    uses = np.bincount(gid)
    forward = np.bincount(gid, weights=fwd[order].astype(np.float64)).astype(np.int64)
    first = np.flatnonzero(start)  # position in `order` of each undirected edge's first use
    open_e = uses == 1
    nonman = uses > 2
    misor = (uses == 2) & (forward != 1)

    def edge_at(mask):
        if not mask.any():
            return None
        row = order[first[np.flatnonzero(mask)[0]]]
        return tuple(float(x) for x in (v[lo[row]] + v[hi[row]]) / 2)

    # components through edges used by exactly two triangles
    two = np.flatnonzero(uses == 2)
    f0 = order[first[two]] // 3
    f1 = order[first[two] + 1] // 3
    ncomp, labels = connected_components(m, f0, f1)
    _, first_tri = np.unique(labels, return_index=True)
    rank = np.empty(ncomp, dtype=np.int64)
    rank[np.argsort(first_tri, kind="stable")] = np.arange(ncomp)
    labels = rank[labels]
    # a triangle that repeats an index is not part of any component
    live = ~rep
    labels_live = labels[live]
    comp_ids = np.unique(labels_live)
    remap = np.full(ncomp, -1, dtype=np.int64)
    remap[comp_ids] = np.arange(len(comp_ids))
    lab = remap[labels_live]
    k = len(comp_ids)
    vols = np.bincount(lab, weights=six_vol[live], minlength=k) / 6.0
    areas = np.bincount(lab, weights=area[live], minlength=k)
    thick = np.where(areas > 0, 2.0 * np.abs(vols) / np.where(areas > 0, areas, 1.0), 0.0)
    fin = (np.abs(vols) < fin_volume_mm3) | (thick < fin_thickness_mm)
    fin_at = None
    if fin.any():
        f = int(np.flatnonzero(live)[np.flatnonzero(lab == np.flatnonzero(fin)[0])[0]])
        fin_at = tuple(float(x) for x in v[t[f]].mean(axis=0))
    return MeshReport(
        vertices=int(len(v)),
        triangles=m,
        open_edges=int(open_e.sum()),
        nonmanifold_edges=int(nonman.sum()),
        misoriented_edges=int(misor.sum()),
        max_edge_use=int(uses.max()) if len(uses) else 0,
        degenerate_triangles=int(degenerate.sum()),
        dropped_triangles=int(dropped),
        components=int(k),
        volumes_mm3=tuple(float(x) for x in vols),
        areas_mm2=tuple(float(x) for x in areas),
        fins=int(fin.sum()),
        volume_mm3=float(six_vol[live].sum() / 6.0),
        open_edge_at=edge_at(open_e),
        nonmanifold_edge_at=edge_at(nonman),
        misoriented_edge_at=edge_at(misor),
        fin_at=fin_at,
    )


def stl_report(data, **kwargs) -> MeshReport:
    """:func:`mesh_report` of binary STL bytes as :func:`read_binary_stl` reads them."""
    v, t, dropped = read_binary_stl(data, with_dropped=True)
    return mesh_report(v, t, dropped=dropped, **kwargs)


# ----------------------------------------------------------------------------- exact predicates
#
# Orientation signs are decided exactly: a float64 evaluation whose sign is certain
# by Shewchuk's static error bound (errboundA, "Adaptive precision floating-point
# arithmetic and fast robust geometric predicates", 1997), and, where it is not,
# exact integer arithmetic on the coordinates (every float32 is an integer multiple
# of 2**-149). The inputs are float64 arrays holding float32 values.

_EPS = 2.0 ** -53
_O3_BOUND = (7.0 + 56.0 * _EPS) * _EPS
_O2_BOUND = (3.0 + 16.0 * _EPS) * _EPS
_INT = np.frompyfunc(int, 1, 1)


def _exact(*arrays):
    """The arrays as object arrays of Python ints, all scaled by one power of two so that
    every float32 value becomes an integer exactly (2**149 would do for any; the least
    exponent present keeps the integers short)."""
    xs = [np.asarray(x, dtype=np.float64) for x in arrays]
    nz = np.concatenate([np.abs(x[x != 0]) for x in xs])
    if not len(nz):
        return [np.zeros(x.shape, dtype=object) for x in xs]
    _, e = np.frexp(nz)
    scale = 2.0 ** min(149, max(0, 24 - int(e.min())))
    return [_INT(x * scale) for x in xs]


def _signs(values) -> np.ndarray:
    return np.array([(x > 0) - (x < 0) for x in values], dtype=np.int8)


def orient3d(a, b, c, d) -> np.ndarray:
    """Exact sign of det[b − a, c − a, d − a] for (k, 3) float32-valued points.

    +1 when d lies on the side of plane abc that (b − a) × (c − a) points to, −1 on
    the other side, 0 when the four points are coplanar. Returns (k,) int8.
    """
    a, b, c, d = (np.asarray(x, dtype=np.float64).reshape(-1, 3) for x in (a, b, c, d))
    u, v, w = b - a, c - a, d - a
    m1, m2 = v[:, 1] * w[:, 2], v[:, 2] * w[:, 1]
    m3, m4 = v[:, 2] * w[:, 0], v[:, 0] * w[:, 2]
    m5, m6 = v[:, 0] * w[:, 1], v[:, 1] * w[:, 0]
    det = u[:, 0] * (m1 - m2) + u[:, 1] * (m3 - m4) + u[:, 2] * (m5 - m6)
    perm = (np.abs(u[:, 0]) * (np.abs(m1) + np.abs(m2)) + np.abs(u[:, 1]) * (np.abs(m3) + np.abs(m4))
            + np.abs(u[:, 2]) * (np.abs(m5) + np.abs(m6)))
    s = np.sign(det).astype(np.int8)
    unsure = np.flatnonzero((np.abs(det) <= _O3_BOUND * perm) & (perm > 0))
    if len(unsure):
        A, B, C, D = _exact(a[unsure], b[unsure], c[unsure], d[unsure])
        U, W, X = B - A, C - A, D - A
        e = (U[:, 0] * (W[:, 1] * X[:, 2] - W[:, 2] * X[:, 1]) + U[:, 1] * (W[:, 2] * X[:, 0] - W[:, 0] * X[:, 2])
             + U[:, 2] * (W[:, 0] * X[:, 1] - W[:, 1] * X[:, 0]))
        s[unsure] = _signs(e)
    return s


def orient2d(a, b, c) -> np.ndarray:
    """Exact sign of (b − a) × (c − a) for (k, 2) float32-valued points: +1 counter-
    clockwise, −1 clockwise, 0 collinear. Returns (k,) int8."""
    a, b, c = (np.asarray(x, dtype=np.float64).reshape(-1, 2) for x in (a, b, c))
    left = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
    right = (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    det = left - right
    s = np.sign(det).astype(np.int8)
    unsure = np.flatnonzero((np.abs(det) <= _O2_BOUND * (np.abs(left) + np.abs(right))) & ((left != 0) | (right != 0)))
    if len(unsure):
        A, B, C = _exact(a[unsure], b[unsure], c[unsure])
        e = (B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (B[:, 1] - A[:, 1]) * (C[:, 0] - A[:, 0])
        s[unsure] = _signs(e)
    return s


_KEEP = np.array([[1, 2], [2, 0], [0, 1]])


def _drop_axis(points, axis) -> np.ndarray:
    """(k, 2): each row of (k, 3) ``points`` without its coordinate ``axis[k]``."""
    return np.take_along_axis(points, _KEEP[axis], axis=1)


def _dominant(normal) -> np.ndarray:
    return np.argmax(np.abs(normal), axis=1)


def _all3(x) -> np.ndarray:
    """Row-wise all() of a (k, 3) bool array (faster than a reduction over a short axis)."""
    return x[:, 0] & x[:, 1] & x[:, 2]


def _max3(x) -> np.ndarray:
    return np.maximum(np.maximum(x[:, 0], x[:, 1]), x[:, 2])


def _min3(x) -> np.ndarray:
    return np.minimum(np.minimum(x[:, 0], x[:, 1]), x[:, 2])


def _same(*signs) -> np.ndarray:
    """True where the signs are all ≥ 0 or all ≤ 0."""
    return np.logical_and.reduce([s >= 0 for s in signs]) | np.logical_and.reduce([s <= 0 for s in signs])


# ----------------------------------------------------------------------------- broad phase


def _spread(x):
    """Spread the low 16 bits of uint64 x to every third bit (for Morton codes)."""
    x = x & np.uint64(0xFFFF)
    x = (x | (x << np.uint64(16))) & np.uint64(0x0000FF0000FF)
    x = (x | (x << np.uint64(8))) & np.uint64(0x00F00F00F00F)
    x = (x | (x << np.uint64(4))) & np.uint64(0x0C30C30C30C3)
    x = (x | (x << np.uint64(2))) & np.uint64(0x249249249249)
    return x


class _Tree(NamedTuple):
    order: np.ndarray  # item at each leaf (the first n leaves; the rest are empty)
    boxes: list  # per level, from the leaves up: (lo, hi), (2**(L-k), 3) each
    normals: list | None  # per level: (least, greatest) normal components, or None


def _tree(lo, hi, normals=None, size: int | None = None) -> _Tree:
    """A bounding-volume hierarchy over boxes: a complete binary tree over the boxes in
    Morton order of their centres (after the normal's dominant axis and sign, when
    normals are given, so that faces turned one way share subtrees), built bottom-up,
    with ``size`` (a power of two ≥ n) leaves."""
    n = len(lo)
    c = (lo + hi) / 2
    c0, c1 = c.min(axis=0), c.max(axis=0)
    q = np.floor((c - c0) / np.where(c1 > c0, c1 - c0, 1.0) * 65535.0).astype(np.uint64)
    key = (_spread(q[:, 0]) << np.uint64(2)) | (_spread(q[:, 1]) << np.uint64(1)) | _spread(q[:, 2])
    if normals is not None:
        ax = np.argmax(np.abs(normals), axis=1)
        side = normals[np.arange(n), ax] > 0
        key = key | ((ax * 2 + side).astype(np.uint64) << np.uint64(50))
    order = np.lexsort((np.arange(n), key))
    size = size or 1 << max(0, int(math.ceil(math.log2(max(n, 1)))))

    def padded(x, fill):  # float32, rounded outwards (a box only grows)
        out = np.full((size, 3), fill, dtype=np.float32)
        x32 = x[order].astype(np.float32)
        if fill > 0:  # lower corners
            x32 = np.where(x32.astype(np.float64) > x[order], np.nextafter(x32, np.float32(-np.inf)), x32)
        else:
            x32 = np.where(x32.astype(np.float64) < x[order], np.nextafter(x32, np.float32(np.inf)), x32)
        out[:n] = x32
        return out

    def up(levels):
        while len(levels[-1][0]) > 1:
            a, b = levels[-1]
            levels.append((np.minimum(a[0::2], a[1::2]), np.maximum(b[0::2], b[1::2])))
        return levels

    boxes = up([(padded(lo, np.inf), padded(hi, -np.inf))])
    nl = None if normals is None else up([(padded(normals, np.inf), padded(normals, -np.inf))])
    return _Tree(order, boxes, nl)


def _overlap_pairs(lo, hi, normals=None, normal_bound: float = 0.0, other=None):
    """Pairs of closed boxes that overlap.

    Without ``other``: pairs (i < j) among the boxes (lo, hi) — and, with ``normals``
    ((n, 3) unit), only pairs whose normals can be opposed: |n_i + n_j| ≤
    ``normal_bound`` in every axis. With ``other = (lo2, hi2)``: pairs (i, j) of a box
    of the first set and a box of the second.

    Each set goes into a bounding-volume hierarchy (:func:`_tree`), and the trees are
    traversed together level by level, all vectorised: a pair of nodes is kept when
    their boxes (and normal ranges) can hold a qualifying pair. Adapts to dense and
    sparse regions alike; every qualifying pair comes out once, in no set order.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    empty = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    n = len(lo)
    if other is None and n < 2 or other is not None and (n == 0 or len(other[0]) == 0):
        return empty
    m = n if other is None else len(other[0])
    size = 1 << max(1, int(math.ceil(math.log2(max(n, m)))))
    ta = _tree(lo, hi, normals, size)
    tb = ta if other is None else _tree(np.asarray(other[0], dtype=np.float64),
                                       np.asarray(other[1], dtype=np.float64), None, size)
    fa = fb = np.zeros(1, dtype=np.int32 if size < 2 ** 30 else np.int64)
    for k in range(len(ta.boxes) - 1, 0, -1):
        if other is None:
            same = fa == fb
            s_, da, db = fa[same] * 2, fa[~same] * 2, fb[~same] * 2
            fa = np.concatenate([s_, s_, s_ + 1, da, da, da + 1, da + 1])
            fb = np.concatenate([s_, s_ + 1, s_ + 1, db, db + 1, db, db + 1])
        else:
            da, db = fa * 2, fb * 2
            fa = np.concatenate([da, da, da + 1, da + 1])
            fb = np.concatenate([db, db + 1, db, db + 1])
        alo, ahi = ta.boxes[k - 1]
        blo, bhi = tb.boxes[k - 1]
        ok = _all3((alo[fa] <= bhi[fb]) & (blo[fb] <= ahi[fa]))
        if ta.normals is not None:
            nlo, nhi = ta.normals[k - 1]
            # (float32 sums: a margin well above their rounding keeps this a superset)
            ok &= _all3((nlo[fa] + nlo[fb] <= normal_bound + 1e-5) & (nhi[fa] + nhi[fb] >= -normal_bound - 1e-5))
        if k == 1 and other is None:
            ok &= fa != fb
        fa, fb = fa[ok], fb[ok]
    i, j = ta.order[fa], tb.order[fb]
    if other is None:
        return np.minimum(i, j), np.maximum(i, j)
    return i, j


# ----------------------------------------------------------------------------- wall thickness


class Wall(NamedTuple):
    """The thinnest wall :func:`min_wall_thickness` found (mm)."""

    thickness_mm: float  # inf: no opposing faces within the search distance
    at: tuple | None  # the point on the first face
    opposite: tuple | None  # the point it faces, ``thickness_mm`` along its inward normal
    triangles: tuple | None  # (first face, opposite face) triangle indices
    thin_pairs: int  # ordered face pairs with a confirmed wall thinner than min_wall
    pairs: int  # ordered pairs of opposing faces measured exactly


def min_wall_thickness(vertices, triangles, min_wall: float, *, search_factor: float = 1.5,
                       opposed_dot: float = -0.9, blades: bool = True) -> Wall:
    """Thinnest wall between opposing faces of a closed, outward-oriented mesh.

    The wall at a point x of a face A is the distance from x along A's inward normal to
    the first face it meets, when that face B opposes A (unit normals with n_A·n_B <
    ``opposed_dot``; −0.9 is within ~26° of anti-parallel). Faces meeting at a wider
    angle — an acute wedge where a channel leaves a face obliquely — form a corner, not
    a wall, and are not measured; two opposing faces that share an edge (a blade) have
    a wall that goes to zero at that edge.

    For each ordered pair (A, B) of opposing faces within ``search_factor · min_wall``
    the minimum is exact: the depth of B below A along n_A is affine over the part of A
    whose normal line meets B (A ∩ B projected onto A's plane, a convex polygon), so it is
    least at a vertex of that polygon — a corner of A inside B's projection, a corner of
    B's projection inside A, or a crossing of their edges — and all 15 are evaluated.
    That point counts only if the inward ray from it meets no other face first (a ray
    cast, Möller–Trumbore, against every face whose box meets the ray's); if the best
    vertex is hidden, the least visible one is taken. So a sliver wall of any size,
    anywhere, is found — there is no sampling.

    Parameters
    ----------
    vertices : (n, 3) float
    triangles : (m, 3) int
        Closed and consistently oriented (check :func:`mesh_report` first; on a broken
        mesh the result is a best effort).
    min_wall : float
        The minimum wall (mm). Walls up to ``search_factor · min_wall`` are measured;
        thicker ones are not, and a part without any reports ``inf``.
    search_factor, opposed_dot : float
    blades : bool
        Whether opposing faces that share a vertex count (a blade's wall is 0 at its
        edge). ``False`` measures walls between faces apart only: the thickness of
        material between two surfaces, leaving sharp edges to other checks.

    Returns
    -------
    Wall
        ``thickness_mm`` (0 where opposing faces touch), where, which faces, and how many
        ordered face pairs are thinner than ``min_wall``.

    Notes
    -----
    Cost: a bounding-volume hierarchy pairs faces near in space and opposed in normal
    (:func:`_opposed_pairs`); pairs are then measured exactly in order of a lower bound
    (branch and bound: until the bound passes both the best visible wall and min_wall),
    about 4 µs each, with a ray cast (a second hierarchy pass) for those that could set
    the result or are thin. 0.03 s for the figure-eight's pieces, 0.3 s for a 100k-
    triangle part, 2 s for a 66k-triangle one with half a million opposing face pairs
    within the search distance.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    reach = float(search_factor) * float(min_wall)
    none = Wall(math.inf, None, None, None, 0, 0)
    if len(t) < 2:
        return none
    p0, p1, p2 = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    cr = np.cross(p1 - p0, p2 - p0)
    dbl = np.linalg.norm(cr, axis=1)
    ok = np.flatnonzero(dbl > 1e-12)
    nrm = cr / np.where(dbl > 0, dbl, 1.0)[:, None]
    lo = np.minimum(np.minimum(p0, p1), p2)
    hi = np.maximum(np.maximum(p0, p1), p2)
    fa, fb = _opposed_pairs(lo, hi, ok, nrm, reach, opposed_dot, len(t))
    if not blades and len(fa):
        apart = ~(t[fa][:, :, None] == t[fb][:, None, :]).any(axis=(1, 2))
        fa, fb = fa[apart], fb[apart]
    if not len(fa):
        return none
    # a lower bound on each pair's depth: fb's shallowest corner below fa's plane
    z = np.stack([np.einsum("ij,ij->i", v[t[fb, c]] - p0[fa], nrm[fa]) for c in range(3)], axis=1)
    lb = np.maximum(-_max3(z), 0.0)
    cand = np.flatnonzero((_min3(z) < 0) & (lb < reach))
    order = cand[np.lexsort((fb[cand], fa[cand], snap(lb[cand])))]
    near_faces = _segment_neighbours(lo[ok], hi[ok], ok)
    best, best_at = math.inf, None
    thin = measured = pos = 0
    step = 4096
    # branch and bound: exact depths in order of the bound, while the bound is below the
    # best visible wall so far or below min_wall (every thin pair is counted)
    while pos < len(order) and (lb[order[pos]] < best or lb[order[pos]] < min_wall):
        batch = order[pos:pos + step]
        pos += len(batch)
        step *= 2
        depth, x, _ = _opposed_depth(v, t, nrm, fa[batch], fb[batch])
        measured += len(batch)
        keep = np.flatnonzero((depth < reach) & ((depth < best) | (depth < min_wall)))
        if not len(keep):
            continue
        batch, depth, x = batch[keep], depth[keep], x[keep]
        val, pts = _visible_depth(v, t, nrm, fa[batch], fb[batch], depth, x, near_faces)
        # ties (a flat wall is equally thick over many face pairs) are broken on the grid
        # and then by face index, so last-bit noise cannot pick another place
        val = snap(val)
        thin += int((val < min_wall).sum())
        k = int(np.lexsort((fb[batch], fa[batch], val))[0])
        if val[k] < best or (val[k] == best and best_at is not None
                                 and (int(fa[batch[k]]), int(fb[batch[k]])) < best_at[1:]):
            best = float(val[k])
            best_at = (pts[k], int(fa[batch[k]]), int(fb[batch[k]]))
    if best_at is None:
        return Wall(math.inf, None, None, None, 0, measured)
    x, a, b = best_at
    y = x - best * nrm[a]
    return Wall(best, tuple(float(c) for c in x), tuple(float(c) for c in y), (a, b), thin, measured)


def _opposed_depth(v, t, nrm, fa, fb, *, every=False):
    """Least depth (mm) of face fb below face fa along fa's inward normal, over the part of
    fa whose normal line meets fb.

    Returns (depth (k,) — inf where fb's projection misses fa or lies wholly on fa's
    outer side, 0 where fb reaches fa —, point (k, 3) on fa where it is least, and with
    ``every`` the 15 candidate depths (k, 15) and points (k, 15, 3), inf where invalid).
    """
    k = len(fa)
    a0 = v[t[fa, 0]]
    e1 = v[t[fa, 1]] - a0
    e2 = v[t[fa, 2]] - a0
    n = nrm[fa]
    u = e1 / np.sqrt(_dot(e1, e1))[:, None]
    w = np.cross(n, u)
    zero = np.zeros(k)
    ax, ay = [zero, _dot(e1, u), _dot(e2, u)], [zero, zero, _dot(e2, w)]  # fa in its plane
    bx, by, bz = [], [], []  # fb's corners: in fa's plane, and height above it
    for c in range(3):
        r = v[t[fb, c]] - a0
        bx.append(_dot(r, u))
        by.append(_dot(r, w))
        bz.append(_dot(r, n))
    best = np.full(k, np.inf)
    bpx, bpy = zero.copy(), zero.copy()
    if every:
        cols = list(_depth_candidates(ax, ay, bx, by, bz))
        depth = np.stack([c[0] for c in cols], axis=1)
        finite = np.isfinite(depth)
        inward = np.where(finite, depth, -np.inf).max(axis=1) > 0
        depth = np.where(finite & inward[:, None], np.maximum(depth, 0.0), np.inf)
        PX, PY = np.stack([c[1] for c in cols], axis=1), np.stack([c[2] for c in cols], axis=1)
        arg = np.argmin(depth, axis=1)
        rows = np.arange(k)
        best = depth[rows, arg]
        x3 = a0 + PX[rows, arg][:, None] * u + PY[rows, arg][:, None] * w
        all3 = a0[:, None, :] + PX[..., None] * u[:, None, :] + PY[..., None] * w[:, None, :]
        return best, x3, (depth, all3)
    # only pairs whose boxes overlap in fa's plane can have a depth
    sel = np.flatnonzero((_min3s(bx) <= _max3s(ax)) & (_min3s(ax) <= _max3s(bx))
                         & (_min3s(by) <= ay[2]) & (_max3s(by) >= 0))
    if len(sel) < k:
        ax, ay = [x[sel] for x in ax], [y[sel] for y in ay]
        bx, by, bz = [x[sel] for x in bx], [y[sel] for y in by], [z[sel] for z in bz]
    deepest = np.full(len(sel), -np.inf)
    low, lx, ly = np.full(len(sel), np.inf), np.zeros(len(sel)), np.zeros(len(sel))
    for d, x, y in _depth_candidates(ax, ay, bx, by, bz):
        deepest = np.maximum(deepest, np.where(np.isfinite(d), d, -np.inf))
        better = d < low
        low = np.where(better, d, low)
        lx = np.where(better, x, lx)
        ly = np.where(better, y, ly)
    inward = deepest > 0  # some of fb lies on fa's inner side
    best[sel] = np.where(inward, np.maximum(low, 0.0), np.inf)
    bpx[sel], bpy[sel] = lx, ly
    return best, a0 + bpx[:, None] * u + bpy[:, None] * w, None


def _dot(x, y):
    return x[:, 0] * y[:, 0] + x[:, 1] * y[:, 1] + x[:, 2] * y[:, 2]


def _min3s(a):
    return np.minimum(np.minimum(a[0], a[1]), a[2])


def _max3s(a):
    return np.maximum(np.maximum(a[0], a[1]), a[2])


def _depth_candidates(ax, ay, bx, by, bz, tol=1e-9):
    """The 15 candidate points of :func:`_opposed_depth`, as (depth, x, y) columns in fa's
    plane frame (inf depth where a candidate does not exist)."""
    # fa's corners inside fb's projection: depth interpolated over fb
    dx1, dy1, dx2, dy2 = bx[1] - bx[0], by[1] - by[0], bx[2] - bx[0], by[2] - by[0]
    det = dx1 * dy2 - dy1 * dx2
    det = np.where(det != 0, det, np.inf)
    for i in range(3):
        rx, ry = ax[i] - bx[0], ay[i] - by[0]
        l1 = (rx * dy2 - ry * dx2) / det
        l2 = (dx1 * ry - dy1 * rx) / det
        l0 = 1 - l1 - l2
        inside = (l0 >= -tol) & (l1 >= -tol) & (l2 >= -tol)
        yield np.where(inside, -(l0 * bz[0] + l1 * bz[1] + l2 * bz[2]), np.inf), ax[i], ay[i]
    # fb's projected corners inside fa
    deta = ax[1] * ay[2]
    deta = np.where(deta != 0, deta, np.inf)
    for j in range(3):
        m1 = (bx[j] * ay[2] - by[j] * ax[2]) / deta
        m2 = (ax[1] * by[j]) / deta
        m0 = 1 - m1 - m2
        inside = (m0 >= -tol) & (m1 >= -tol) & (m2 >= -tol)
        yield np.where(inside, -bz[j], np.inf), bx[j], by[j]
    # crossings of fa's edge i (P + s·R) with fb's projected edge j (Q + s'·S)
    for i in range(3):
        Px, Py = ax[i], ay[i]
        Rx, Ry = ax[(i + 1) % 3] - Px, ay[(i + 1) % 3] - Py
        for j in range(3):
            Qx, Qy = bx[j], by[j]
            Sx, Sy = bx[(j + 1) % 3] - Qx, by[(j + 1) % 3] - Qy
            den = Rx * Sy - Ry * Sx
            good = np.abs(den) > 1e-12 * np.hypot(Rx, Ry) * np.hypot(Sx, Sy)
            den = np.where(good, den, 1.0)
            qx, qy = Qx - Px, Qy - Py
            s1 = (qx * Sy - qy * Sx) / den
            s2 = (qx * Ry - qy * Rx) / den
            good &= (s1 >= -tol) & (s1 <= 1 + tol) & (s2 >= -tol) & (s2 <= 1 + tol)
            yield np.where(good, -((1 - s2) * bz[j] + s2 * bz[(j + 1) % 3]), np.inf), Px + s1 * Rx, Py + s1 * Ry


def _opposed_pairs(lo, hi, ids, nrm, reach: float, opposed_dot: float, n_tri: int):
    """Ordered triangle pairs (A, B), both orders, sorted, among triangles ``ids``, with
    opposing normals (n_A·n_B < ``opposed_dot``) and boxes within ``reach`` of each other
    in every axis.

    The hierarchy (:func:`_overlap_pairs`) prunes on the normals too: two unit normals
    with n_A·n_B < d have |n_A + n_B| ≤ √(2 + 2d) in every axis, so the many near pairs on
    one surface are never formed.
    """
    bound = math.sqrt(max(2.0 + 2.0 * float(opposed_dot), 0.0)) * (1 + 1e-9) + 1e-12
    i, j = _overlap_pairs(lo[ids] - reach / 2, hi[ids] + reach / 2, nrm[ids], bound)
    a, b = ids[i], ids[j]
    keep = np.einsum("ij,ij->i", nrm[a], nrm[b]) < opposed_dot
    a, b = a[keep], b[keep]
    key = np.sort(np.concatenate([a * np.int64(n_tri) + b, b * np.int64(n_tri) + a]))
    return key // n_tri, key % n_tri


def _segment_neighbours(lo, hi, ids):
    """A function (x (k, 3), y (k, 3)) → (row, face): for each segment xy, the triangles
    ``ids`` (boxes lo, hi) whose box meets the segment's box."""

    def near(x, y):
        i, j = _overlap_pairs(np.minimum(x, y), np.maximum(x, y), other=(lo, hi))
        return i, ids[j]

    return near


def _visible_depth(v, t, nrm, fa, fb, depth, x, near_faces):
    """Least depth of each pair at a point whose inward ray meets no other face first,
    given the least depth and its point from :func:`_opposed_depth`.

    Returns (depth (k,) — inf when every candidate point is hidden —, point (k, 3)).
    """
    hidden = _hidden(v, t, nrm, fa, fb, x, depth, near_faces)
    out, pts = depth.copy(), x.copy()
    h = np.flatnonzero(hidden)
    if len(h):
        _, _, (dd, xx) = _opposed_depth(v, t, nrm, fa[h], fb[h], every=True)
        kk, jj = np.nonzero(np.isfinite(dd))
        hid = _hidden(v, t, nrm, fa[h][kk], fb[h][kk], xx[kk, jj], dd[kk, jj], near_faces)
        cand = np.where(hid, np.inf, dd[kk, jj])
        o = np.lexsort((jj, cand, kk))  # per pair, its least visible candidate first
        first = o[np.concatenate([[True], kk[o][1:] != kk[o][:-1]])]
        out[h] = np.inf
        out[h[kk[first]]] = cand[first]
        seen = np.isfinite(cand[first])
        pts[h[kk[first[seen]]]] = xx[kk[first[seen]], jj[first[seen]]]
    return out, pts


def _hidden(v, t, nrm, fa, fb, x, depth, near_faces, tol=1e-5):
    """(k,) bool: does the ray from x[k] along −n(fa[k]) meet a face other than fb[k]
    strictly between ``tol`` and ``depth[k] − tol`` (Möller–Trumbore)?"""
    k = len(fa)
    out = np.zeros(k, dtype=bool)
    live = np.flatnonzero(np.isfinite(depth) & (depth > 2 * tol))
    if not len(live):
        return out
    row, face = near_faces(x[live], x[live] - depth[live, None] * nrm[fa[live]])
    row = live[row]
    keep = face != fb[row]
    row, face = row[keep], face[keep]
    d = -nrm[fa[row]]
    o = x[row]
    q0 = v[t[face, 0]]
    e1 = v[t[face, 1]] - q0
    e2 = v[t[face, 2]] - q0
    pv = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pv)
    good = np.abs(det) > 1e-12 * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    inv = 1.0 / np.where(good, det, 1.0)
    sv = o - q0
    bu = np.einsum("ij,ij->i", sv, pv) * inv
    qv = np.cross(sv, e1)
    bv = np.einsum("ij,ij->i", d, qv) * inv
    dist = np.einsum("ij,ij->i", e2, qv) * inv
    hit = good & (bu >= 0) & (bv >= 0) & (bu + bv <= 1) & (dist > tol) & (dist < depth[row] - tol)
    out[row[hit]] = True
    return out
