"""Exact short cuts for verify's overlap booleans (issue #11): certificates that two
solids share no volume, each a sufficient condition that is checked exactly, so a
check may skip its boolean only where the boolean's answer is already known.

* :func:`hulls_clear` — a solid against convex hulls (the string's capsules and the
  rods' cylinders, swept or not, exactly as :func:`pipeline.geom.solid.swept_union`
  builds them): the least distance between the solid's triangles and the hulls'
  (manifold3d's ``min_gap``, an exact triangle–triangle distance) is positive, no hull
  lies inside the solid (a generalised winding number at one of its points) and the
  solid lies inside no hull (bounding boxes). Then the two are disjoint, and
  ``overlap_volume`` of the solid and the hulls' union is exactly 0.
* :func:`sweep_clear` — a solid moved along an axis-parallel vector against another:
  in volume, the sweep ⋃ₜ (A + t·w), t ∈ [0, 1], is A together with the prisms
  f ⊕ [0, w] of A's faces f whose outward normal has n·w > 0 (from any point of A, a ray
  along w leaves A through such a face; exits through faces parallel to w or through
  edges make a set of no volume). So vol((A + t·w) ∩ B) ≤ vol(A ∩ B) + vol(prisms ∩ B)
  for every t, and when both are far below the sampled check's threshold, so is every
  sample. Samples are translated by snapped offsets; for an axis-parallel move those
  lie on the segment [0, snap(w)] (rounding is monotone), which is the one swept.

Where a certificate does not hold, the caller runs its boolean as before: the
numbers verify records are the boolean's own, or the exact 0.0 it would give.
"""

from __future__ import annotations

import math

import numpy as np

# A positive gap this large is no rounding residue: float64 distances between
# coordinates below 10⁴ mm err by < 1e-11 mm.
GAP_MM = 1e-4
# What a certificate's volumes must stay under (mm³): far below verify's 1e-3 mm³, so
# the boolean's own rounding (~1e-12 mm³ on touching faces) cannot reach that.
CLEAR_MM3 = 1e-6


def _mesh(solid):
    mesh = solid.to_mesh64()
    return (np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3],
            np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3))


def winding_numbers(points, vertices, triangles, chunk: int = 2_000_000) -> np.ndarray:
    """Generalised winding number of a closed, outward-oriented triangle mesh at each
    point (Van Oosterom–Strackee solid angles over 4π): 1 inside, 0 outside, away
    from the surface."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles, dtype=np.int64)]
    out = np.empty(len(pts))
    step = max(1, chunk // max(1, len(tri)))
    for s in range(0, len(pts), step):
        p = pts[s:s + step, None, :]
        a, b, c = tri[None, :, 0] - p, tri[None, :, 1] - p, tri[None, :, 2] - p
        la, lb, lc = (np.sqrt((x * x).sum(axis=2)) for x in (a, b, c))
        bxc = np.stack([b[..., 1] * c[..., 2] - b[..., 2] * c[..., 1], b[..., 2] * c[..., 0] - b[..., 0] * c[..., 2],
                        b[..., 0] * c[..., 1] - b[..., 1] * c[..., 0]], axis=2)
        num = (a * bxc).sum(axis=2)
        den = la * lb * lc + (a * b).sum(axis=2) * lc + (b * c).sum(axis=2) * la + (c * a).sum(axis=2) * lb
        out[s:s + step] = np.arctan2(num, den).sum(axis=1) / (2 * math.pi)
    return out


class HullMemo:
    """The hulls made so far and their meshes (one verify call's: the same capsule swept
    by the same move is met by several pieces), keyed by the hull's grid points."""

    def __init__(self):
        self._hulls = {}
        self._meshes = {}  # id(hull) → (vertices, triangles) or None: kept alive in _hulls
        self.answers = {}  # the callers' certificates (pipeline.verify.measure.hulls_clear)
        self.keep = []     # the solids those are keyed by (so that their ids stay theirs)

    def hull(self, q):
        """hull(q) of grid points ``q``, made once (:func:`pipeline.geom.solid.hull`)."""
        from pipeline.geom import solid as so

        key = (q.shape, q.tobytes())
        h = self._hulls.get(key)
        if h is None:
            h = self._hulls[key] = so.hull(q)
            self._meshes[id(h)] = None
        return h

    def mesh(self, h):
        """:func:`_mesh` of a hull this memo made (else made afresh)."""
        if id(h) not in self._meshes:
            return _mesh(h)
        got = self._meshes[id(h)]
        if got is None:
            got = self._meshes[id(h)] = _mesh(h)
        return got


def _concatenated(solids, mesh=_mesh):
    """One manifold holding every solid's triangles (overlapping components are fine for
    a distance query), or None if manifold3d refuses it. ``mesh``: a solid → (vertices,
    triangles), :meth:`HullMemo.mesh` where a memo made the solids."""
    from pipeline.geom.manifold_pool import manifold3d_module

    m = manifold3d_module()
    vs, ts, off = [], [], 0
    for h in solids:
        v, t = mesh(h)
        vs.append(v)
        ts.append(t + off)
        off += len(v)
    out = m.Manifold(m.Mesh64(vert_properties=np.ascontiguousarray(np.vstack(vs)),
                              tri_verts=np.ascontiguousarray(np.vstack(ts).astype(np.uint64))))
    if out.status() != m.Error.NoError or out.num_tri() != sum(len(t) for t in ts):
        return None
    return out


def hulls_clear(solid, hulls, points=None, memo=None) -> bool:
    """Whether ``solid`` certainly shares no point with any of the convex ``hulls``
    (manifolds; ``points``: the point set each is the hull of, if known; ``memo``: the
    :class:`HullMemo` that made them, if any): see the module docstring. False means
    "not shown", not "they meet".

    Once no hull's surface comes near the solid's, each hull lies wholly inside the
    solid or wholly outside, and so do two hulls that share a point (consecutive
    capsules share their joint's sphere points): one probe per run of such hulls, and
    none for a run with a member whose box leaves the solid's box. A volume of the
    solid inside a hull would have its box inside the hull's: no such hull may be."""
    keep = [i for i, h in enumerate(hulls) if not h.is_empty()]
    if not keep or solid.is_empty():
        return True
    hulls = [hulls[i] for i in keep]
    points = [np.asarray(points[i], dtype=np.float64) for i in keep] if points is not None else None
    lo, hi = np.asarray(solid.bounding_box()[:3]), np.asarray(solid.bounding_box()[3:])
    boxes = [np.asarray(h.bounding_box()) for h in hulls]
    parts = solid.decompose()
    for c in (np.asarray(p.bounding_box()) for p in (parts if len(parts) > 1 else [solid])):
        for b in boxes:
            if np.all(b[:3] <= c[:3]) and np.all(b[3:] >= c[3:]):  # a volume of the solid might lie inside it
                return False
    mesh = _mesh if memo is None else memo.mesh
    together = _concatenated(hulls, mesh)
    if together is None or solid.min_gap(together, 2 * GAP_MM) <= GAP_MM:
        return False
    probes, run_inside, run_probe = [], True, None
    for i, h in enumerate(hulls):
        shares = (points is not None and i > 0 and bool((points[i - 1] == points[i][0]).all(axis=1).any()))
        if not shares:  # a new run starts: settle the last one
            if run_probe is not None and run_inside:
                probes.append(run_probe)
            run_inside, run_probe = True, mesh(h)[0][0]
        run_inside &= bool(np.all(boxes[i][:3] >= lo) and np.all(boxes[i][3:] <= hi))
    if run_probe is not None and run_inside:
        probes.append(run_probe)
    if not probes:
        return True
    v, t = _mesh(solid)
    w = winding_numbers(probes, v, t)
    # every probe is at least GAP_MM from the surface: its winding number is 0 or 1
    return bool(np.all(np.abs(w) < 0.25))


def swept_hulls(point_sets, move=(0.0, 0.0, 0.0), memo=None) -> tuple:
    """(hulls, points): the hulls hull(K ∪ (K + move)) that
    :func:`pipeline.geom.solid.swept_union` unites, made the same way (points and move
    on the grid), and the point set of each; ``memo``: a :class:`HullMemo` to make them
    through."""
    from pipeline.geom import solid as so
    from pipeline.geom.grid import snap

    mv = snap(move)
    hulls, points = [], []
    for pts in point_sets:
        p = snap(pts)
        q = np.vstack([p, p + mv])
        hulls.append(memo.hull(q) if memo is not None else so.hull(q))
        points.append(snap(q))
    return hulls, points


def axis_parallel(move) -> bool:
    """Whether ``move`` has exactly one nonzero coordinate."""
    return int(np.count_nonzero(np.asarray(move, dtype=np.float64))) == 1


def front_faces(solid, move, within=None) -> np.ndarray:
    """(k, 3, 3) corners of the faces f of ``solid`` whose outward normal n has
    n·move > 0, those whose prism f ⊕ [0, move] has a box meeting the box ``within``
    (x0, y0, z0, x1, y1, z1) only: the others' prisms share nothing with it."""
    v, t = _mesh(solid)
    w = np.asarray(move, dtype=np.float64)
    tri = v[t]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    keep = n @ w > 0
    tri = tri[keep]
    if within is not None and len(tri):
        b = np.asarray(within, dtype=np.float64)
        lo = np.minimum(tri.min(axis=1), tri.min(axis=1) + w)
        hi = np.maximum(tri.max(axis=1), tri.max(axis=1) + w)
        tri = tri[np.all(lo <= b[3:], axis=1) & np.all(hi >= b[:3], axis=1)]
    return tri


def prisms(faces, move) -> list:
    """The prisms hull(f ∪ (f + move)) of faces (k, 3, 3) as manifolds (empty ones left out)."""
    from pipeline.geom.manifold_pool import manifold3d_module

    m = manifold3d_module()
    w = np.asarray(move, dtype=np.float64)
    out = []
    for f in faces:
        h = m.Manifold.hull_points(np.ascontiguousarray(np.vstack([f, f + w])))
        if not h.is_empty():
            out.append(h)
    return out


def sweep_clear(moving, other, move, faces=None) -> bool:
    """Whether ``moving`` translated by t·snap(move) shares less than ``CLEAR_MM3`` with
    ``other`` for every t in [0, 1] (module docstring); ``move`` axis-parallel.
    ``faces``: :func:`front_faces` of ``moving`` towards ``other`` if already found."""
    from pipeline.geom.grid import snap
    from pipeline.geom.manifold_pool import manifold3d_module

    m = manifold3d_module()

    w = snap(move)
    if not axis_parallel(w):
        return False
    if abs(float((moving ^ other).volume())) >= CLEAR_MM3 / 2:
        return False
    if faces is None:
        faces = front_faces(moving, w, other.bounding_box())
    solids = prisms(faces, w)
    if not solids:
        return True
    swept = m.Manifold.batch_boolean(solids, m.OpType.Add)
    return abs(float((swept ^ other).volume())) < CLEAR_MM3 / 2
