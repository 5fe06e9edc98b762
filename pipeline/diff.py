"""``knotfix diff A B``: what changed between two STL files or two build folders.

Per part (an STL file, matched by its path inside the folder) it gives the change in
volume (mm³), in bounding box (each axis' min and max, mm) and in triangle count, and
the symmetric Hausdorff distance (mm) between the two surfaces. Other files are
compared byte for byte and listed as added, removed or changed.

**Hausdorff distance.** Each surface is sampled deterministically (no random numbers)
and area-weighted: every triangle in rows parallel to its longest edge, rows and the
points on them at most ``spacing`` apart (default 0.5 mm), corners included, so every
vertex is a sample and every surface point lies within 1.12 · ``spacing`` of one. From
each sample the distance to the other surface is *exact* (point–triangle distance, the
triangles found through a bounding-volume hierarchy). The printed value ``H`` is the
largest of these distances in both directions; as distance is 1-Lipschitz,

    H ≤ true Hausdorff distance ≤ H + 1.12 · spacing,

``H`` is exact whenever the farthest point is a vertex (moved vertices, translated
faces), and two meshes of one surface triangulated differently get ``H`` at rounding
level (< 1e-6 mm), not at the sample spacing. Identical bytes give 0 without sampling.

**Tolerance rule** (``tol``, mm): a part is within tolerance when ``H ≤ tol``, each of
the six bounding-box coordinates moved by at most ``tol``, and the volume changed by
at most ``tol × A`` (``A`` the larger of the two surface areas, mm²: the volume a
surface sweeps when every point of it moves by ``tol``). Triangle counts are reported,
never judged: a retriangulated but unmoved surface is within tolerance.

Everything is a pure function of the files' bytes except :func:`read_side`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import KnotError

DEFAULT_TOL_MM = 1e-3
DEFAULT_SPACING_MM = 0.5
MAX_SAMPLES = 400_000  # per surface: the spacing grows (and is reported) beyond this
_HEADER = 84
_RECORD = 50


# --------------------------------------------------------------------- reading STL


def parse_stl(data: bytes, name: str = "<bytes>") -> np.ndarray:
    """Triangles of a binary STL.

    Parameters
    ----------
    data : bytes
        The whole file: an 80-byte header, a little-endian uint32 triangle count, then
        50 bytes per triangle (normal, three vertices as float32 mm, attribute).
    name : str
        The file's name for error messages.

    Returns
    -------
    numpy.ndarray
        ``(m, 3, 3)`` float64, triangle × corner × xyz (mm). The stored normals are
        ignored (the corner order gives the orientation).

    Raises
    ------
    KnotError
        The bytes are not a complete binary STL (too short, truncated, trailing bytes,
        ASCII STL, or a coordinate that is not finite).
    """
    fix = "give a binary STL as knotfix writes it (rebuild with `knotfix build NAME`)"
    if len(data) < _HEADER:
        raise KnotError(f"not a binary STL: {len(data)} bytes, shorter than the 84-byte header", file=name, fix=fix)
    count = int.from_bytes(data[80:84], "little")
    expected = _HEADER + _RECORD * count
    if len(data) != expected:
        if data[:5].lower() == b"solid" and b"facet" in data[:4096].lower():
            raise KnotError("ASCII STL: knotfix diff reads binary STL only", file=name,
                            fix="export the mesh as binary STL")
        if all(32 <= ch < 127 or ch in b"\t\r\n" for ch in data[80:512]):
            raise KnotError(f"not a binary STL: {len(data)} bytes of text", file=name, fix=fix)
        kind = "truncated binary STL" if len(data) < expected else "not a binary STL (bytes after the last triangle)"
        raise KnotError(f"{kind}: {len(data)} bytes, but the header's count of {count} triangles needs "
                        f"84 + 50 × {count} = {expected}", file=name, fix=fix)
    from pipeline.geom.meshcheck import stl_corners

    try:
        tris = stl_corners(data).astype(np.float64)
    except ValueError as exc:  # a coordinate that is not finite (the size was checked above)
        raise KnotError(str(exc), file=name, fix=fix) from None
    return tris


@dataclass(frozen=True)
class PartStats:
    """What the diff and the golden records say about one mesh.

    Attributes
    ----------
    volume_mm3 : float
        Signed enclosed volume (divergence theorem; positive for outward-facing triangles).
    bbox_mm : tuple or None
        ``((xmin, ymin, zmin), (xmax, ymax, zmax))``; None for an empty mesh.
    triangles : int
    area_mm2 : float
        Surface area.
    """

    volume_mm3: float
    bbox_mm: tuple | None
    triangles: int
    area_mm2: float

    def record(self) -> dict:
        """The golden record's entry: volume to 1e-3 mm³, bbox to 1e-4 mm, triangle count."""
        bbox = None if self.bbox_mm is None else [[round(x, 4) for x in corner] for corner in self.bbox_mm]
        return {"volume_mm3": round(self.volume_mm3, 3), "bbox_mm": bbox, "triangles": self.triangles}


def mesh_stats(tris: np.ndarray) -> PartStats:
    """Volume (mm³), bounding box (mm), triangle count and area (mm²) of ``(m, 3, 3)`` triangles."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    area = float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    if len(tris) == 0:
        return PartStats(0.0, None, 0, 0.0)
    flat = tris.reshape(-1, 3)
    bbox = (tuple(float(x) for x in flat.min(axis=0)), tuple(float(x) for x in flat.max(axis=0)))
    return PartStats(volume, bbox, len(tris), area)


def stats_of_record(rec: dict) -> PartStats:
    """A :class:`PartStats` from a golden record's entry (area unknown: NaN)."""
    bbox = None if rec.get("bbox_mm") is None else tuple(tuple(float(x) for x in c) for c in rec["bbox_mm"])
    return PartStats(float(rec["volume_mm3"]), bbox, int(rec["triangles"]), math.nan)


# --------------------------------------------------------------------- distances


def sample_surface(tris: np.ndarray, spacing: float):
    """Deterministic, area-weighted samples of a triangle surface (no random numbers).

    Each triangle is sampled in rows parallel to its longest edge, ``spacing`` or less
    apart, from that edge to the opposite corner, each row with points ``spacing`` or
    less apart from end to end. The base angles next to the longest edge are at most 90°,
    so every row's shadow holds the part of the triangle above it: every point of the
    surface lies within √(1 + 1/4) · ``spacing`` ≈ 1.12 ``spacing`` of a sample. The
    corners are samples, so every vertex is. About area / spacing² + Σ longest edge /
    (2 spacing) points.

    Parameters
    ----------
    tris : numpy.ndarray
        ``(m, 3, 3)`` triangles, mm.
    spacing : float
        Largest gap between samples along and across the rows, mm (> 0).

    Returns
    -------
    points : numpy.ndarray
        ``(k, 3)`` sample points, mm (a point on an edge shared by two triangles may
        come twice).
    owner : numpy.ndarray
        ``(k,)`` the index of a triangle each point lies on.
    """
    if len(tris) == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    edges = np.stack([np.linalg.norm(tris[:, 2] - tris[:, 1], axis=1),  # opposite corner 0
                      np.linalg.norm(tris[:, 0] - tris[:, 2], axis=1),  # opposite corner 1
                      np.linalg.norm(tris[:, 1] - tris[:, 0], axis=1)], axis=1)  # opposite corner 2
    k = edges.argmax(axis=1)
    rows_of = np.arange(len(tris))
    apex, b, c = (tris[rows_of, (k + i) % 3] for i in range(3))  # base b → c is the longest edge
    base = c - b
    length = edges[rows_of, k]
    ll = np.where(length > 0, length * length, 1.0)
    foot = b + (np.einsum("ij,ij->i", apex - b, base) / ll)[:, None] * base
    height = np.linalg.norm(apex - foot, axis=1)
    n_rows = np.maximum(1, np.ceil(height / spacing - 1e-9)).astype(np.int64)  # gaps between rows
    # one entry per row: its triangle and its fraction of the way to the apex
    tri = np.repeat(rows_of, n_rows + 1)
    first = np.repeat(np.cumsum(n_rows + 1) - (n_rows + 1), n_rows + 1)
    t = (np.arange(len(tri)) - first) / n_rows[tri]
    tt = t[:, None]  # convex combinations, so that the corners come out exactly
    left = (1.0 - tt) * b[tri] + tt * apex[tri]
    right = (1.0 - tt) * c[tri] + tt * apex[tri]
    n_pts = np.ceil((1.0 - t) * length[tri] / spacing - 1e-9).astype(np.int64) + 1  # points on the row
    row = np.repeat(np.arange(len(tri)), n_pts)
    start = np.repeat(np.cumsum(n_pts) - n_pts, n_pts)
    s = (np.arange(len(row)) - start) / np.maximum(n_pts[row] - 1, 1)
    return (1.0 - s[:, None]) * left[row] + s[:, None] * right[row], tri[row]


def point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Exact distance (mm) from points to triangles, pairwise.

    The closest point by the Voronoi regions of the corners, edges and face (Ericson,
    *Real-Time Collision Detection*, §5.1.5); nearly degenerate triangles (segments,
    points) fall back to the nearest of their three edges.

    Parameters
    ----------
    p : numpy.ndarray
        ``(n, 3)`` points, mm.
    tri : numpy.ndarray
        ``(n, 3, 3)`` triangles, mm.

    Returns
    -------
    numpy.ndarray
        ``(n,)`` the distance from ``p[i]`` to the closest point of ``tri[i]``.
    """
    a = tri[:, 0]
    ab, ac, ap = tri[:, 1] - a, tri[:, 2] - a, p - a
    aa = np.einsum("ij,ij->i", ab, ab)
    cc = np.einsum("ij,ij->i", ac, ac)
    bc_ = np.einsum("ij,ij->i", ab, ac)
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    d3, d4, d5, d6 = d1 - aa, d2 - bc_, d1 - bc_, d2 - cc
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v, w = vb / denom, vc / denom  # inside the face
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        region = va <= 0, (d4 - d3 >= 0) & (d5 - d6 >= 0)
        on = region[0] & region[1]  # edge BC
        v, w = np.where(on, 1 - t, v), np.where(on, t, w)
        on = (vb <= 0) & (d2 >= 0) & (d6 <= 0)  # edge AC
        v, w = np.where(on, 0.0, v), np.where(on, d2 / (d2 - d6), w)
        on = (d6 >= 0) & (d5 <= d6)  # corner C
        v, w = np.where(on, 0.0, v), np.where(on, 1.0, w)
        on = (vc <= 0) & (d1 >= 0) & (d3 <= 0)  # edge AB
        v, w = np.where(on, d1 / (d1 - d3), v), np.where(on, 0.0, w)
        on = (d3 >= 0) & (d4 <= d3)  # corner B
        v, w = np.where(on, 1.0, v), np.where(on, 0.0, w)
        on = (d1 <= 0) & (d2 <= 0)  # corner A
        v, w = np.where(on, 0.0, v), np.where(on, 0.0, w)
    r = ap - v[:, None] * ab - w[:, None] * ac
    out = np.sqrt(np.einsum("ij,ij->i", r, r))
    flat = ~(aa * cc - bc_ * bc_ > 1e-12 * aa * cc) | ~np.isfinite(out)
    if flat.any():
        q, b, c = p[flat], tri[flat, 1], tri[flat, 2]
        out[flat] = np.minimum(np.minimum(_segment_distance(q, a[flat], b), _segment_distance(q, b, c)),
                               _segment_distance(q, c, a[flat]))
    return out


def _segment_distance(p, a, b):
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


KNN = 2  # nearest samples whose triangles give a point's first upper bound


class Surface:
    """A triangle surface prepared for point-to-surface distances.

    A k-d tree over samples of the surface gives each query point an upper bound (the
    exact distance to the triangles under its ``KNN`` nearest samples); a bounding-volume
    hierarchy over the triangles (axis-aligned boxes, median splits, ≤ ``leaf`` per
    leaf; built on first use) gives exact distances.

    Parameters
    ----------
    tris : numpy.ndarray
        ``(m, 3, 3)`` triangles, mm (m ≥ 1).
    samples : tuple, optional
        ``(points, owner)`` as :func:`sample_surface` returns them (default: sampled
        every ``DEFAULT_SPACING_MM``).
    leaf : int
        Most triangles in a leaf box.
    """

    def __init__(self, tris: np.ndarray, samples=None, leaf: int = 8):
        from scipy.spatial import cKDTree

        self.tris, self.leaf, self._bvh = tris, leaf, None
        points, self.owner = samples if samples is not None else sample_surface(tris, DEFAULT_SPACING_MM)
        self.samples = cKDTree(points)

    def upper(self, points: np.ndarray) -> np.ndarray:
        """An upper bound (mm) of each point's distance: exact to the triangles under its nearest samples."""
        k = min(KNN, self.samples.n)
        _, idx = self.samples.query(points, k=k)
        rows = np.repeat(np.arange(len(points)), k)
        d = point_triangle_distance(points[rows], self.tris[self.owner[np.asarray(idx).ravel()]])
        return d.reshape(len(points), k).min(axis=1)

    def distance(self, points: np.ndarray, upper: np.ndarray | None = None) -> np.ndarray:
        """Exact distance (mm) from each of ``(n, 3)`` points to the surface.

        Starting from ``upper`` (default :meth:`upper`), every box nearer than a point's
        bound is opened, down to its triangles.
        """
        lo, hi, kids, span, order = self._tree()
        best = (self.upper(points) if upper is None else upper).astype(np.float64, copy=True)
        pi, node = np.arange(len(points)), np.zeros(len(points), dtype=np.int64)
        while len(pi):
            q = points[pi]
            gap = np.maximum(np.maximum(lo[node] - q, q - hi[node]), 0.0)
            keep = np.einsum("ij,ij->i", gap, gap) < best[pi] ** 2
            pi, node = pi[keep], node[keep]
            leaf = kids[node, 0] < 0
            lp, ln = pi[leaf], node[leaf]
            count = span[ln, 1]
            rep = np.repeat(lp, count)
            offset = np.arange(len(rep)) - np.repeat(np.cumsum(count) - count, count)
            tri = order[np.repeat(span[ln, 0], count) + offset]
            np.minimum.at(best, rep, point_triangle_distance(points[rep], self.tris[tri]))
            inner = ~leaf
            pi = np.concatenate([pi[inner], pi[inner]])
            node = np.concatenate([kids[node[inner], 0], kids[node[inner], 1]])
        return best

    def _tree(self):
        if self._bvh is None:
            tris = self.tris
            tlo, thi, cent = tris.min(axis=1), tris.max(axis=1), tris.mean(axis=1)
            lo, hi, kids, span, order = [], [], [], [], []

            def build(idx):
                node = len(lo)
                lo.append(tlo[idx].min(axis=0))
                hi.append(thi[idx].max(axis=0))
                kids.append([-1, -1])
                span.append([len(order), 0])
                extent = np.ptp(cent[idx], axis=0)
                if len(idx) <= self.leaf or extent.max() == 0.0:
                    order.extend(idx.tolist())
                    span[node][1] = len(idx)
                    return node
                axis = int(extent.argmax())
                half = len(idx) // 2
                split = np.argpartition(cent[idx, axis], half)
                kids[node] = [build(idx[split[:half]]), build(idx[split[half:]])]
                return node

            build(np.arange(len(tris)))
            self._bvh = (np.array(lo), np.array(hi), np.array(kids), np.array(span), np.array(order, dtype=np.int64))
        return self._bvh


def directed_hausdorff(points: np.ndarray, target: Surface, chunk: int = 2048) -> float:
    """The largest exact distance (mm) from the sample ``points`` to the surface ``target``.

    Points are taken in decreasing order of their upper bound; once the next bound is no
    more than the largest exact distance found, no remaining point can exceed it. Exact,
    and usually only a few chunks need the exact search.
    """
    if len(points) == 0:
        return 0.0
    upper = target.upper(points)
    order = np.argsort(-upper, kind="stable")
    h = 0.0
    for lo in range(0, len(order), chunk):
        take = order[lo:lo + chunk]
        if upper[take[0]] <= h:
            break
        h = max(h, float(target.distance(points[take], upper[take]).max()))
    return h


COVER = math.sqrt(1.25)  # sample_surface's covering radius, in spacings


@dataclass(frozen=True)
class Hausdorff:
    """A symmetric Hausdorff estimate (see the module docstring).

    Attributes
    ----------
    mm : float
        ``H``: the largest exact distance from a sample of either surface to the other
        (0 for identical triangles; infinite when exactly one surface is empty).
    spacing_mm : float
        The sample spacing used (the one asked for, or larger for a surface that would
        need more than ``MAX_SAMPLES`` samples).
    """

    mm: float
    spacing_mm: float

    @property
    def bound_mm(self) -> float:
        """The true distance is at most this (mm): ``H + 1.12 · spacing``."""
        return self.mm + COVER * self.spacing_mm if self.spacing_mm else self.mm


def hausdorff(tris_a: np.ndarray, tris_b: np.ndarray, spacing: float = DEFAULT_SPACING_MM) -> Hausdorff:
    """Symmetric Hausdorff distance (mm) between two triangle surfaces, as estimated here.

    Parameters
    ----------
    tris_a, tris_b : numpy.ndarray
        ``(m, 3, 3)`` triangles, mm.
    spacing : float
        Sample spacing, mm (see :func:`sample_surface`).

    Returns
    -------
    Hausdorff
    """
    if tris_a.shape == tris_b.shape and np.array_equal(tris_a, tris_b):
        return Hausdorff(0.0, 0.0)
    if len(tris_a) == 0 or len(tris_b) == 0:
        return Hausdorff(math.inf, 0.0)
    used = max(_spacing_for(tris_a, spacing), _spacing_for(tris_b, spacing))
    sa, sb = sample_surface(tris_a, used), sample_surface(tris_b, used)
    h = max(directed_hausdorff(sa[0], Surface(tris_b, sb)), directed_hausdorff(sb[0], Surface(tris_a, sa)))
    return Hausdorff(h, used)


def _spacing_for(tris, spacing):
    """``spacing`` (mm), or larger where the surface would need more than ``MAX_SAMPLES`` samples."""
    area = float(0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1).sum())
    longest = float(np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2).max(axis=1).sum())
    # samples ≈ area / s² + longest / (2 s): solve for s at MAX_SAMPLES
    need = (longest / 2 + math.sqrt(longest ** 2 / 4 + 4 * MAX_SAMPLES * area)) / (2 * MAX_SAMPLES)
    return max(spacing, need)


# --------------------------------------------------------------------- comparing


@dataclass(frozen=True)
class PartDiff:
    """One part's comparison.

    Attributes
    ----------
    name : str
        The part's path inside the folder (or the names of the two files compared).
    status : str
        ``same`` (identical bytes), ``within`` (tolerance), ``changed``, ``added`` or ``removed``.
    a, b : PartStats or None
        The old and the new mesh (None where the part is absent).
    hausdorff : Hausdorff or None
        None for an added or removed part.
    """

    name: str
    status: str
    a: PartStats | None
    b: PartStats | None
    hausdorff: Hausdorff | None = None

    @property
    def volume_change_mm3(self):
        return None if self.a is None or self.b is None else self.b.volume_mm3 - self.a.volume_mm3

    @property
    def bbox_change_mm(self):
        """``((Δxmin, Δymin, Δzmin), (Δxmax, Δymax, Δzmax))`` (mm), or None."""
        return bbox_change(self.a, self.b)

    @property
    def triangle_change(self):
        return None if self.a is None or self.b is None else self.b.triangles - self.a.triangles


def bbox_change(a: PartStats | None, b: PartStats | None):
    """Change of the bounding box's min and max corners per axis (mm); None when either is missing or empty."""
    if a is None or b is None or a.bbox_mm is None or b.bbox_mm is None:
        return None
    return tuple(tuple(nb - na for na, nb in zip(ca, cb)) for ca, cb in zip(a.bbox_mm, b.bbox_mm))


def volume_limit_mm3(a: PartStats, b: PartStats, tol: float) -> float:
    """The volume change allowed within ``tol`` (mm): ``tol`` × the larger surface area (mm³)."""
    return tol * max(a.area_mm2, b.area_mm2)


def within_tolerance(a: PartStats, b: PartStats, h_mm: float, tol: float) -> bool:
    """The tolerance rule of the module docstring (``h_mm``: the Hausdorff distance, mm)."""
    if not h_mm <= tol or (a.bbox_mm is None) != (b.bbox_mm is None):
        return False
    change = bbox_change(a, b)
    if change is not None and max(abs(x) for corner in change for x in corner) > tol:
        return False
    return abs(b.volume_mm3 - a.volume_mm3) <= volume_limit_mm3(a, b, tol)


def compare_part(name: str, data_a: bytes | None, data_b: bytes | None, *, tol: float = DEFAULT_TOL_MM,
                 spacing: float = DEFAULT_SPACING_MM, file_a: str = None, file_b: str = None) -> PartDiff:
    """Compare one part's STL bytes (None: absent on that side); ``file_a``/``file_b`` name them in errors."""
    ta = None if data_a is None else parse_stl(data_a, file_a or name)
    tb = None if data_b is None else parse_stl(data_b, file_b or name)
    sa = None if ta is None else mesh_stats(ta)
    sb = None if tb is None else mesh_stats(tb)
    if ta is None:
        return PartDiff(name, "added", None, sb)
    if tb is None:
        return PartDiff(name, "removed", sa, None)
    if data_a == data_b:
        return PartDiff(name, "same", sa, sb, Hausdorff(0.0, 0.0))
    h = hausdorff(ta, tb, spacing)
    return PartDiff(name, "within" if within_tolerance(sa, sb, h.mm, tol) else "changed", sa, sb, h)


@dataclass(frozen=True)
class FileDiff:
    """A file that is not an STL: ``status`` is ``same``, ``changed``, ``added`` or ``removed``; sizes in bytes."""

    path: str
    status: str
    size_a: int | None
    size_b: int | None


def compare_files(files_a: dict, files_b: dict) -> list:
    """Byte-wise comparison of two ``{relative path: bytes}`` maps, sorted by path."""
    out = []
    for rel in sorted(set(files_a) | set(files_b)):
        a, b = files_a.get(rel), files_b.get(rel)
        status = "added" if a is None else "removed" if b is None else "same" if a == b else "changed"
        out.append(FileDiff(rel, status, None if a is None else len(a), None if b is None else len(b)))
    return out


@dataclass(frozen=True)
class Report:
    """Everything ``knotfix diff`` prints; :attr:`exit_code` is its verdict."""

    a: str
    b: str
    tol_mm: float
    spacing_mm: float
    strict: bool
    parts: tuple
    files: tuple = ()

    @property
    def exit_code(self) -> int:
        """0 when the parts match within tolerance (with ``strict``: and every byte of every file), else 1."""
        if any(p.status in ("changed", "added", "removed") for p in self.parts):
            return 1
        return 1 if self.strict and not self.identical else 0

    @property
    def identical(self) -> bool:
        return all(p.status == "same" for p in self.parts) and all(f.status == "same" for f in self.files)


def is_stl_name(rel: str) -> bool:
    return rel.lower().endswith(".stl")


def diff_trees(files_a: dict, files_b: dict, *, a: str = "A", b: str = "B", tol: float = DEFAULT_TOL_MM,
               spacing: float = DEFAULT_SPACING_MM, strict: bool = False) -> Report:
    """Compare two build folders given as ``{relative path: bytes}``.

    Parameters
    ----------
    files_a, files_b : dict of str → bytes
        The old and the new folder's files; ``*.stl`` are parts, the rest other files.
    a, b : str
        The folders' names (for the report and for error messages).
    tol : float
        Tolerance, mm (the rule is in the module docstring).
    spacing : float
        Hausdorff sample spacing, mm.
    strict : bool
        Any byte change of any file makes the exit code 1.

    Returns
    -------
    Report
    """
    check_numbers(tol, spacing)
    parts = tuple(compare_part(rel, files_a.get(rel), files_b.get(rel), tol=tol, spacing=spacing,
                               file_a=f"{a.rstrip('/')}/{rel}", file_b=f"{b.rstrip('/')}/{rel}")
                  for rel in sorted(k for k in set(files_a) | set(files_b) if is_stl_name(k)))
    other = compare_files({k: v for k, v in files_a.items() if not is_stl_name(k)},
                          {k: v for k, v in files_b.items() if not is_stl_name(k)})
    return Report(a, b, tol, spacing, strict, parts, tuple(other))


def diff_stl_files(data_a: bytes, data_b: bytes, *, a: str = "A", b: str = "B", tol: float = DEFAULT_TOL_MM,
                   spacing: float = DEFAULT_SPACING_MM, strict: bool = False) -> Report:
    """Compare two STL files' bytes as one part (parameters as :func:`diff_trees`)."""
    check_numbers(tol, spacing)
    na, nb = Path(a).name, Path(b).name
    part = compare_part(na if na == nb else f"{na} → {nb}", data_a, data_b, tol=tol, spacing=spacing,
                        file_a=a, file_b=b)
    return Report(a, b, tol, spacing, strict, (part,))


def check_numbers(tol: float, spacing: float) -> None:
    """Raise :class:`KnotError` unless ``tol`` ≥ 0 and ``spacing`` > 0 are finite lengths (mm)."""
    if not (math.isfinite(tol) and tol >= 0):
        raise KnotError(f"the tolerance must be a finite length ≥ 0 mm, not {tol}", where="--tol",
                        fix=f"e.g. --tol {DEFAULT_TOL_MM:g} (1 µm, the default)")
    if not (math.isfinite(spacing) and spacing > 0):
        raise KnotError(f"the sample spacing must be a finite length > 0 mm, not {spacing}", where="--spacing",
                        fix=f"e.g. --spacing {DEFAULT_SPACING_MM:g} (the default)")


_FIX_PATHS = "give two STL files or two build folders, e.g. `knotfix diff committed/overhand build/overhand`"


def read_side(path) -> bytes | dict:
    """A file's bytes, or a folder's files as ``{relative posix path: bytes}`` (sorted).

    Raises
    ------
    KnotError
        The path does not exist, or is a folder with no files in it.
    """
    path = Path(path)
    if path.is_file():
        return path.read_bytes()
    if path.is_dir():
        files = {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}
        if not files:
            raise KnotError("the folder holds no files", file=str(path), fix=_FIX_PATHS)
        return files
    raise KnotError("no such file or folder", file=str(path), fix=_FIX_PATHS)


def diff_paths(a, b, *, tol: float = DEFAULT_TOL_MM, spacing: float = DEFAULT_SPACING_MM,
               strict: bool = False) -> Report:
    """Read two STL files or two build folders and compare them (see :func:`diff_trees`).

    Raises
    ------
    KnotError
        A path is missing, one is a file and the other a folder, or an STL is not a
        complete binary STL.
    """
    check_numbers(tol, spacing)
    side_a, side_b = read_side(a), read_side(b)
    if isinstance(side_a, bytes) != isinstance(side_b, bytes):
        kind = {True: "a file", False: "a folder"}
        raise KnotError(f"cannot compare {kind[isinstance(side_a, bytes)]} with {kind[isinstance(side_b, bytes)]}",
                        where=f"{a} and {b}", fix=_FIX_PATHS)
    if isinstance(side_a, bytes):
        return diff_stl_files(side_a, side_b, a=str(a), b=str(b), tol=tol, spacing=spacing, strict=strict)
    return diff_trees(side_a, side_b, a=str(a), b=str(b), tol=tol, spacing=spacing, strict=strict)


# --------------------------------------------------------------------- output

_STATUS = {"same": "same bytes", "within": "within tol", "changed": "CHANGED", "added": "ADDED",
           "removed": "REMOVED"}


def _vec(v) -> str:
    return " ".join(f"{x:+.4f}" for x in v)


def _h(h: Hausdorff | None) -> str:
    return "" if h is None else "inf" if math.isinf(h.mm) else f"{h.mm:.4f}"


def format_report(report: Report) -> str:
    """The aligned table ``knotfix diff`` prints.

    One row per part: its status, its volume (mm³; B's, or A's for a removed part), the
    changes B − A of volume (mm³) and of the bounding box's min and max corners (mm),
    the triangle counts and the Hausdorff distance (mm); then the other files that
    differ, and the summary line.
    """
    lines = [f"knotfix diff {report.a} {report.b}",
             f"tolerance {report.tol_mm:g} mm: Hausdorff and each bbox coordinate ≤ tol, |Δvolume| ≤ tol × area"]
    head = ("part", "status", "volume mm³", "Δvolume mm³", "Δbbox min x y z mm", "Δbbox max x y z mm",
            "triangles", "Hausdorff mm")
    rows = []
    for p in report.parts:
        vol = (p.b or p.a).volume_mm3
        dv = "" if p.volume_change_mm3 is None else f"{p.volume_change_mm3:+.3f}"
        bb = p.bbox_change_mm
        if p.status == "same":  # nothing to say but that it is the same
            dv, bb = "", None
        if p.a is None or p.b is None:
            tri = str((p.a or p.b).triangles)
        else:
            tri = str(p.a.triangles) if p.triangle_change == 0 else f"{p.a.triangles} → {p.b.triangles}"
        rows.append((p.name, _STATUS[p.status], f"{vol:.3f}", dv, "" if bb is None else _vec(bb[0]),
                     "" if bb is None else _vec(bb[1]), tri, _h(p.hausdorff)))
    if rows:
        widths = [max(len(r[i]) for r in rows + [head]) for i in range(len(head))]
        right = {2, 3, 4, 5, 6, 7}

        def fmt(row):
            return "  ".join(c.rjust(w) if i in right else c.ljust(w)
                             for i, (c, w) in enumerate(zip(row, widths))).rstrip()

        lines += ["", fmt(head)] + [fmt(r) for r in rows]
    moved = [f for f in report.files if f.status != "same"]
    if moved:
        lines += ["", "other files (compared byte for byte):"]
        width = max(len(f.path) for f in moved)
        for f in moved:
            sizes = (f"{f.size_b} bytes" if f.size_a is None else f"{f.size_a} bytes" if f.size_b is None
                     else f"{f.size_a} → {f.size_b} bytes")
            lines.append(f"  {f.path.ljust(width)}  {f.status:<7}  {sizes}")
    sampled = [p.hausdorff.spacing_mm for p in report.parts if p.hausdorff is not None and p.hausdorff.spacing_mm]
    lines += ["", summary(report)]
    if sampled:
        lines.append(f"Hausdorff: exact distances from samples every ≤ {max(sampled):g} mm (and every vertex) to the "
                     f"other surface; the true value is at most {COVER * max(sampled):.2f} mm more")
    return "\n".join(lines) + "\n"


def summary(report: Report) -> str:
    """One line: ``no change``, or what differs, and the exit code."""
    if report.identical:
        return "no change (exit 0)"
    n = {s: sum(p.status == s for p in report.parts) for s in _STATUS}
    bits = [f"{n[s]} {label}" for s, label in
            (("changed", "beyond tolerance"), ("added", "added"), ("removed", "removed"),
             ("within", "within tolerance (bytes differ)"), ("same", "byte-identical")) if n[s]]
    parts = "parts: " + ", ".join(bits) if bits else "no parts"
    files = [f"{c} {s}" for s in ("changed", "added", "removed") if (c := sum(f.status == s for f in report.files))]
    others = "; other files: " + ", ".join(files) if files else ""
    if report.exit_code == 0:
        verdict = "the parts match within tolerance"
    elif n["changed"] or n["added"] or n["removed"]:
        verdict = "the parts differ"
    else:
        verdict = "bytes differ and --strict is on"
    return f"{parts}{others}. Verdict: {verdict} (exit {report.exit_code})"


def _r(x, nd=6):
    if x is None:
        return None
    if isinstance(x, (tuple, list)):
        return [_r(v, nd) for v in x]
    return None if math.isinf(x) or math.isnan(x) else round(float(x), nd)


def report_json(report: Report) -> dict:
    """The report as JSON data (``--json``): lengths mm, volumes mm³, areas mm², rounded to 1e-6."""
    def stats(s):
        return None if s is None else {"volume_mm3": _r(s.volume_mm3), "bbox_mm": _r(s.bbox_mm),
                                       "triangles": s.triangles, "area_mm2": _r(s.area_mm2)}

    def part(p):
        h = p.hausdorff
        return {"name": p.name, "status": p.status, "a": stats(p.a), "b": stats(p.b),
                "volume_change_mm3": _r(p.volume_change_mm3),
                "volume_limit_mm3": None if p.a is None or p.b is None else _r(volume_limit_mm3(p.a, p.b,
                                                                                               report.tol_mm)),
                "bbox_change_mm": _r(p.bbox_change_mm), "triangle_change": p.triangle_change,
                "hausdorff_mm": None if h is None else _r(h.mm),
                "hausdorff_bound_mm": None if h is None else _r(h.bound_mm),
                "spacing_mm": None if h is None else _r(h.spacing_mm)}

    return {"a": report.a, "b": report.b, "tolerance_mm": report.tol_mm, "spacing_mm": report.spacing_mm,
            "strict": report.strict, "exit_code": report.exit_code, "summary": summary(report),
            "parts": [part(p) for p in report.parts],
            "files": [{"path": f.path, "status": f.status, "size_a": f.size_a, "size_b": f.size_b}
                      for f in report.files]}


# --------------------------------------------------------------------- golden records


def stats_changes(old: dict, new: dict) -> list:
    """How two ``{part: PartStats.record()}`` maps differ, one line per part that moved.

    Used by the golden test: a part added or removed, or its volume (mm³), bounding box
    (per axis, mm) or triangle count changed.
    """
    lines = []
    for name in sorted(set(old) | set(new)):
        a, b = old.get(name), new.get(name)
        if a is None:
            lines.append(f"{name}: added ({b['triangles']} triangles, {b['volume_mm3']:.3f} mm³)")
        elif b is None:
            lines.append(f"{name}: removed")
        else:
            sa, sb = stats_of_record(a), stats_of_record(b)
            bits = []
            if sa.volume_mm3 != sb.volume_mm3:
                bits.append(f"volume {sa.volume_mm3:.3f} → {sb.volume_mm3:.3f} mm³ "
                            f"({sb.volume_mm3 - sa.volume_mm3:+.3f})")
            change = bbox_change(sa, sb)
            if change is None and sa.bbox_mm != sb.bbox_mm:
                bits.append(f"bbox {sa.bbox_mm} → {sb.bbox_mm}")
            elif change is not None and any(x for corner in change for x in corner):
                bits.append(f"bbox Δmin {_vec(change[0])} Δmax {_vec(change[1])} mm")
            if sa.triangles != sb.triangles:
                bits.append(f"triangles {sa.triangles} → {sb.triangles} ({sb.triangles - sa.triangles:+d})")
            if bits:
                lines.append(f"{name}: " + "; ".join(bits))
    return lines
