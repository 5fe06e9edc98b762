"""What verify's groups of checks share: the tolerances residue is told from defects by,
a solid's mean thickness, the string and the rods as convex bodies (point sets, mm)
with their overlap with a solid, and :class:`Checks`, which keeps the check rows.

A check row is ``(name, value, limit, unit)``: value and limit rounded to 1e-6 in the
row's unit (mm, mm³, mm², rad, or a count).
"""

from __future__ import annotations

import numpy as np

VOLUME_EPS_MM3 = 1e-3
# Parts come back from float32 print-pose vertices (STL), so faces in contact overlap or
# part by ~1e-5 mm over their whole area, and coplanar faces triangulated two ways leave
# slivers. Such residue is measured by its mean thickness 2V/A (volume over half its
# surface), which a real defect — a missing hole, a piece in a channel — far exceeds.
SLIVER_MM = 0.005


def rounded(x):
    """``x`` as a float rounded to 1e-6: a check row's value or limit."""
    return round(float(x), 6)


class Checks:
    """The check rows recorded so far (``rows``: list of (name, value, limit, unit)) and
    what a failed one calls (``fail(what)``, which must raise: for the arrangement's
    checks the verify stage turns it into a :class:`~pipeline.artifacts.Rejected`)."""

    def __init__(self, fail):
        self.rows = []
        self.fail = fail

    def record(self, name, value, limit, unit, ok):
        """Keep the row ``(name, value, limit, unit)`` (rounded) and fail unless ``ok``."""
        self.rows.append((name, rounded(value), rounded(limit), unit))
        if not ok:
            self.fail(f"{name} = {value:.4g} {unit} (limit {limit:.4g} {unit})")


def mean_thickness(solid) -> float:
    """Mean thickness 2V/A of a solid (mm); 0 when empty or below 1e-3 mm³."""
    if solid.is_empty():
        return 0.0
    v = float(solid.volume())
    if v < VOLUME_EPS_MM3:
        return 0.0
    return 2.0 * v / max(float(solid.surface_area()), 1e-12)


def string_capsules(arr, string_d: float, tol: float = 0.05) -> list:
    """Point sets of capsules (radius string_d / 2) covering the string path, simplified
    within ``tol`` mm (Douglas–Peucker) so straight stretches take one capsule."""
    from pipeline.geom import solid as so

    out = []
    for _, path in arr.string_path:
        p = _simplify(np.asarray(path, dtype=np.float64), tol)
        for a, b in zip(p[:-1], p[1:]):
            out.append(so.capsule_points(a, b, string_d / 2 + tol))
    return Bodies(out)


def rod_bodies(arr) -> list:
    """Point sets of the rods' cylinders (``arr.rod_radius_mm``, from ``arr.rod_z_mm[0]``
    to ``[1]``), one per rod, assembly frame, mm."""
    from pipeline.geom import solid as so

    z0, z1 = arr.rod_z_mm
    return Bodies([so.cylinder_points(p, arr.rod_radius_mm, z0, z1) for _, p in arr.rods])


class Bodies(list):
    """Point sets of convex bodies (a list, mm), with every body's box made once
    (``lo``, ``hi``: (n, 3) arrays, which :func:`bodies_near` reads) and the hulls made
    of them (``memo``, a :class:`pipeline.geom.clearance.HullMemo`, which
    :func:`hull_overlap` makes them through), shared with the subsets taken (``index``:
    each body's index in the first set)."""

    def __init__(self, point_sets, memo=None, lo=None, hi=None, index=None):
        from pipeline.geom.clearance import HullMemo

        super().__init__(point_sets)
        self.index = np.arange(len(self)) if index is None else np.asarray(index, dtype=np.int64)
        if lo is None:
            sets = [np.asarray(p, dtype=np.float64) for p in self]
            lo = np.array([p.min(axis=0) for p in sets]).reshape(-1, 3)
            hi = np.array([p.max(axis=0) for p in sets]).reshape(-1, 3)
        self.lo, self.hi = lo, hi
        self.memo = memo if memo is not None else HullMemo()

    def subset(self, indices):
        """The bodies at ``indices``, sharing this one's memo (``index``: their indices in
        the first set)."""
        return Bodies([self[i] for i in indices], self.memo, self.lo[indices], self.hi[indices], self.index[indices])


def _simplify(p, tol):
    keep = np.zeros(len(p), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(p) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        d = b - a
        ll = float(d @ d)
        seg = p[i + 1:j] - a
        if ll > 0:
            u = np.clip(seg @ d / ll, 0.0, 1.0)
            dist = np.linalg.norm(seg - u[:, None] * d, axis=1)
        else:
            dist = np.linalg.norm(seg, axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return p[keep]


def bodies_near(point_sets, box, move=(0.0, 0.0, 0.0)) -> list:
    """The convex bodies (point sets) whose sweep by ``move`` can meet ``box`` (x0, y0, z0,
    x1, y1, z1): the others are disjoint from anything inside it, so leaving them out of a
    boolean changes no overlap (and the tube a piece is tested against stays small).
    ``point_sets``: a :class:`Bodies` (its boxes made once) or a plain list."""
    b = np.asarray(box, dtype=np.float64)
    mv = np.asarray(move, dtype=np.float64)
    if not isinstance(point_sets, Bodies):
        point_sets = Bodies(point_sets)
    lo = np.minimum(point_sets.lo, point_sets.lo + mv)
    hi = np.maximum(point_sets.hi, point_sets.hi + mv)
    near = np.all(lo <= b[3:], axis=1) & np.all(hi >= b[:3], axis=1)
    return point_sets.subset(np.flatnonzero(near))


def hull_overlap(solid, point_sets, move=(0.0, 0.0, 0.0), union=None) -> float:
    """``overlap_volume(solid, swept_union(point_sets, move))`` (mm³; ``union``: that
    union if already made), with the boolean skipped where the solid is certainly
    disjoint from every hull (:func:`hulls_clear`), whose overlap is then exactly 0.0."""
    from pipeline.geom import solid as so

    if not point_sets:
        return 0.0
    if hulls_clear(solid, point_sets, move):
        return 0.0
    return so.overlap_volume(solid, union if union is not None else so.swept_union(point_sets, move))


def hulls_clear(solid, point_sets, move=(0.0, 0.0, 0.0)) -> bool:
    """:func:`pipeline.geom.clearance.hulls_clear` of ``solid`` and the hulls of
    ``point_sets`` swept by ``move`` (mm): True only where they certainly share no point.
    For :class:`Bodies`, each answer is kept in their memo, keyed by the solid, the move
    and the bodies, so the same question asked again (a piece's first removal move,
    which the string-in-place checks ask first, :mod:`pipeline.verify.string_in_place`)
    costs nothing."""
    from pipeline.geom import clearance
    from pipeline.geom.grid import snap

    if not point_sets:
        return True
    memo = getattr(point_sets, "memo", None)
    key = None
    if memo is not None:
        key = (id(solid), snap(move).tobytes(), point_sets.index.tobytes())
        if key in memo.answers:
            return memo.answers[key]
    clear = clearance.hulls_clear(solid, *clearance.swept_hulls(point_sets, move, memo), memo=memo)
    if memo is not None:
        memo.answers[key] = clear
        memo.keep.append(solid)  # its id stays its own while the memo lives
    return clear
