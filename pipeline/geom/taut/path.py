"""Taut string: the shortest curve of a given homotopy class among disjoint discs.

A string with fixed ends is laid around rods (Wang 2016, thesis §4.2: rods
are placed per cell, the string is pulled taut, untouched rods are removed).
Rods are discs of *effective* radius (rod + string radius + clearance).  Given
the loose polyline, :func:`taut_path` returns the exact taut string: tangent
segments and circular arcs, its length, and its contacts with the rods.  The
thesis approximates each disc by 8 sample points and runs the point-obstacle
algorithm of Bespamyatnikh (2003, "Computing homotopic shortest paths in the
plane", J. Algorithms 49); here the discs are exact.

Algorithm
---------
1. **Point-obstacle geodesic** (:mod:`pipeline.geom.taut.sleeve`): walk the
   polyline through a Delaunay triangulation of the centres (plus a far frame),
   freely reduce the crossed edges to a sleeve, and run the funnel algorithm
   (Lee & Preparata 1984; Hershberger & Snoeyink 1994, "Computing minimum
   length paths of a given homotopy class").  Output: the bend centres in
   order, each with its side and total turning, windings included.
2. **Radius continuation** to the discs (:mod:`pipeline.geom.taut.discs`).
   The bends become anchors: discs of radius ``t * r_i`` with the same sides.
   For a fixed anchor list the path is closed form (outer tangents between
   same-side discs, inner tangents between opposite sides, point-circle
   tangents at the ends; each arc's sweep is the direction change between its
   tangents on the branch nearest its previous sweep, which carries the whole
   extra turns of a winding).  At a scale ``t`` local fix-ups run to
   convergence: (a) a segment that has slid across a centre (detected as a
   centre inside the loop "segment + reversed reference polyline", the
   reference coming from the last accepted state) or that cuts a disc gets
   that disc inserted, on the side the *reference* passes it -- this is "the
   side fixed by the homotopy"; (b) once nothing is violated, an arc whose
   sweep lost its sign is dropped (the string leaves the disc), two passes of
   a disc that become adjacent merge with their sweeps added.  A step
   ``t -> t'`` is accepted only if the fix-ups converge and the result's
   homotopy word equals the input's; otherwise it is halved.  In practice the
   single step ``0 -> 1`` is accepted (40/40 seeded 200-disc bench
   instances); halving is the safety net.  This improves on the suggested
   "drop/insert by the current geometry" route, which picks the wrong side
   whenever a growing tangent slides over a nearby small disc.

Why this is exact: the plane minus open disjoint discs is locally CAT(0)
(flat, boundary concave as seen from the free space), so its universal cover
is CAT(0) and every locally shortest path is the unique shortest path of its
homotopy class.  The accepted result is locally shortest by construction
(every segment clears every disc, every arc wraps a positive angle on the
correct side, tangent continuity by the tangent formulas) and has the input's
homotopy word, hence it *is* the answer -- the fix-up heuristics only affect
speed, never correctness; failure to converge raises ``RuntimeError``.

Cost: O(n*m) for validation and the homotopy word of the input (vectorised);
O(E) triangulation walk (E edge crossings, ~O(n + m) for polylines of modest
wiggle) and O(K) funnel; each fix-up iteration is O(k) closed-form tangents
plus O(m) clearance / loop tests per *new* segment (clearance is cached per
anchor pair), k = number of contacts; one O(N*m) word check per step.
Measured (``bench/bench_taut.py``): ~2 ms for 20 discs, ~5 ms for 50, ~13 ms
for 200 discs with a path touching ~40 of them.

Tolerance
---------
One constant, :data:`REL_TOL` = 1e-12, scaled by the problem size
``scale = max(1 mm, max |coordinate| + max radius)``: a segment "cuts" a disc
only if it comes closer than ``r - REL_TOL*scale`` to the centre, discs
"overlap" only if closer than ``r_i + r_j - REL_TOL*scale``.  It is ~5000 ulps
of the coordinates -- far above the rounding noise of the tangent formulas, far
below any physical clearance (1e-10 mm at 100 mm).  All combinatorial
decisions (triangulation walk, funnel, homotopy word, insertion side) use
exact orientation signs instead (Shewchuk's filter plus rational fallback).

References
----------
Lee, D.T., Preparata, F.P. (1984) Euclidean shortest paths in the presence of
rectilinear barriers. Networks 14.  Hershberger, J., Snoeyink, J. (1994)
Computing minimum length paths of a given homotopy class. CGTA 4.
Bespamyatnikh, S. (2003) Computing homotopic shortest paths in the plane.
J. Algorithms 49.  Wang, W. (2016) PhD thesis, §4.2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geom.grid import steps
from pipeline.geom.neighbours import close_pairs
from pipeline.geom.taut.discs import WORD_ARC_STEP, continuation, warm_start
from pipeline.geom.taut.intrusion import first_intrusion
from pipeline.geom.taut.sleeve import point_geodesic
from pipeline.geom.taut.word import homotopy_word

__all__ = ["REL_TOL", "Segment", "Arc", "Contact", "TautPath", "taut_path", "homotopy_word",
           "tautpath_homotopy_word"]

#: Relative length tolerance (times the problem scale in mm); see module docstring.
REL_TOL = 1e-12


@dataclass(frozen=True)
class Segment:
    """Straight piece of the taut path. ``start``, ``end``: (x, y), mm."""

    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        """Length, mm."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclass(frozen=True)
class Arc:
    """Circular piece on disc ``disc``: ``centre + radius*(cos a, sin a)`` for a
    from ``start_angle`` to ``start_angle + sweep`` (rad; sweep > 0 ccw, < 0 cw;
    |sweep| > 2 pi for multiple wraps).  ``radius`` in mm."""

    disc: int
    centre: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    @property
    def length(self) -> float:
        """Arc length, mm."""
        return self.radius * abs(self.sweep)

    def point(self, angle: float) -> tuple[float, float]:
        """Point of the circle at ``angle`` (rad), mm."""
        return (self.centre[0] + self.radius * math.cos(angle), self.centre[1] + self.radius * math.sin(angle))


@dataclass(frozen=True)
class Contact:
    """One contact of the taut path with a disc.

    ``side`` is 'ccw' (disc on the path's left, path turns left) or 'cw';
    ``wrap`` (rad, > 0) the angle wrapped; ``piece`` the index of the Arc in
    :attr:`TautPath.pieces`; ``s_start``/``s_end`` arclength (mm) from the
    path's start; ``pass_index`` counts this path's separate contacts with the
    same disc in path order (0, 1, ...).
    """

    disc: int
    side: str
    wrap: float
    piece: int
    s_start: float
    s_end: float
    pass_index: int


@dataclass(frozen=True)
class TautPath:
    """The taut string: ``pieces`` = Segment, Arc, Segment, ..., Segment.

    ``length`` (mm) is exact: segment lengths plus ``radius*|sweep|``.  A
    zero-length segment occurs only between two arcs on tangent discs or where
    an endpoint lies on a disc boundary.
    """

    pieces: tuple
    length: float
    contacts: tuple

    def sample(self, spacing: float) -> np.ndarray:
        """Polyline through the exact pieces.

        Parameters
        ----------
        spacing : float, mm
            Maximum distance between consecutive samples (> 0).

        Returns
        -------
        (k, 2) float, mm
            Endpoints included; arc samples lie exactly on their circle
            (equal arc-length steps, so chords are < spacing); consecutive
            duplicates removed.
        """
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0 mm, got {spacing!r}")
        pts = _piece_samples(self.pieces, spacing)
        keep = np.r_[True, np.any(pts[1:] != pts[:-1], axis=1)]
        pts = pts[keep]
        pts[-1] = self.pieces[-1].end  # exact endpoint (arc sample may differ by an ulp)
        return pts

    def to_dict(self) -> dict:
        """JSON-able dict: ``{"length", "pieces": [...], "contacts": [...]}`` (plain floats/lists)."""
        pieces = []
        for pc in self.pieces:
            if isinstance(pc, Segment):
                pieces.append({"type": "segment", "start": [float(pc.start[0]), float(pc.start[1])],
                               "end": [float(pc.end[0]), float(pc.end[1])]})
            else:
                pieces.append({"type": "arc", "disc": int(pc.disc), "centre": [float(pc.centre[0]), float(pc.centre[1])],
                               "radius": float(pc.radius), "start_angle": float(pc.start_angle),
                               "sweep": float(pc.sweep)})
        contacts = [{"disc": int(c.disc), "side": c.side, "wrap": float(c.wrap), "piece": int(c.piece),
                     "s_start": float(c.s_start), "s_end": float(c.s_end), "pass_index": int(c.pass_index)}
                    for c in self.contacts]
        return {"length": float(self.length), "pieces": pieces, "contacts": contacts}


def _piece_samples(pieces, spacing: float) -> np.ndarray:
    """The samples of :meth:`TautPath.sample` before duplicates go: the first start, then
    per segment of n = steps(length) pieces ``a + (i / n)(b − a)``, i = 1..n, per arc
    ``centre + radius (cos θ, sin θ)``, θ = start + (sweep·i) / n, i = 0..n. Every piece
    at once, with those operations element by element (one numpy call each, not one per
    piece: a string has dozens of pieces)."""
    rows = []   # (first i, n, is_arc, x0, y0, dx or radius, dy or start angle, sweep)
    for pc in pieces:
        n = steps(pc.length, spacing)
        if isinstance(pc, Segment):
            a, b = np.asarray(pc.start), np.asarray(pc.end)
            d = b - a
            rows.append((1, n, False, a[0], a[1], d[0], d[1], 0.0))
        else:
            rows.append((0, n, True, pc.centre[0], pc.centre[1], pc.radius, pc.start_angle, pc.sweep))
    first = np.array([r[0] for r in rows], dtype=np.int64)
    n = np.array([r[1] for r in rows], dtype=np.int64)
    is_arc = np.array([r[2] for r in rows], dtype=bool)
    x0, y0, p, q, sweep = (np.array([r[k] for r in rows], dtype=np.float64) for k in range(3, 8))
    count = n + 1 - first
    start = np.cumsum(count) - count
    i = (np.arange(int(count.sum())) - np.repeat(start, count) + np.repeat(first, count)).astype(np.float64)
    arc = np.repeat(is_arc, count)
    nn, xs, ys, ps, qs = (np.repeat(v, count) for v in (n.astype(np.float64), x0, y0, p, q))
    out = np.empty((len(i) + 1, 2))
    out[0] = np.asarray(pieces[0].start, dtype=float)
    body = out[1:]
    ang = qs[arc] + np.repeat(sweep, count)[arc] * i[arc] / nn[arc]
    body[arc, 0] = xs[arc] + ps[arc] * np.cos(ang)
    body[arc, 1] = ys[arc] + ps[arc] * np.sin(ang)
    seg = ~arc
    t = i[seg] / nn[seg]
    body[seg, 0] = xs[seg] + t * ps[seg]
    body[seg, 1] = ys[seg] + t * qs[seg]
    return out


# --------------------------------------------------------------------------- #
# Validation                                                                   #
# --------------------------------------------------------------------------- #


def _validate(points, centres, radii, intrusion_tol):
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2:
        raise ValueError(f"points must be an (n, 2) array with n >= 2, got shape {P.shape}")
    C = np.asarray(centres, dtype=float)
    if C.size == 0:
        C = C.reshape(0, 2)
    R = np.asarray(radii, dtype=float).reshape(-1)
    if C.ndim != 2 or C.shape[1] != 2 or len(R) != len(C):
        raise ValueError(f"centres must be (m, 2) and radii (m,), got shapes {C.shape} and {R.shape}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(C)) and np.all(np.isfinite(R))):
        raise ValueError("points, centres and radii must be finite")
    if np.any(R <= 0):
        i = int(np.argmin(R))
        raise ValueError(f"radii must be > 0 mm; disc {i} has radius {R[i]!r}")
    scale = max(1.0, float(np.abs(P).max()), float(np.abs(C).max() + R.max()) if len(C) else 0.0)
    tol = REL_TOL * scale
    if len(C) >= 2:
        pairs = close_pairs(C, 2.0 * float(R.max()))
        if len(pairs):
            d = np.hypot(*(C[pairs[:, 0]] - C[pairs[:, 1]]).T)
            bad = d < R[pairs[:, 0]] + R[pairs[:, 1]] - tol
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                i, j = sorted(int(v) for v in pairs[k])
                raise ValueError(f"discs {i} and {j} overlap: centre distance {d[k]:.6g} mm < "
                                 f"radius sum {R[i] + R[j]:.6g} mm")
    allowed = tol if intrusion_tol is None else max(float(intrusion_tol), tol)
    if len(C):
        found = first_intrusion(P, C, R, allowed)
        if found is not None:
            j, i, dist = found
            raise ValueError(f"polyline segment {j} enters disc {i}: distance {dist:.6g} mm "
                             f"from its centre < radius {R[i]:.6g} mm")
    return P, C, R, tol


def _assemble(C, R, ids, sig, g) -> TautPath:
    starts, ends, _, L, sweeps = g
    pieces, contacts = [], []
    s = 0.0
    passes: dict = {}
    for q in range(len(ids) + 1):
        pieces.append(Segment((float(starts[q][0]), float(starts[q][1])), (float(ends[q][0]), float(ends[q][1]))))
        s += float(L[q])
        if q == len(ids):
            break
        dsc = int(ids[q])
        c, r = C[dsc], float(R[dsc])
        a0 = math.atan2(ends[q][1] - c[1], ends[q][0] - c[0])
        sw = float(sweeps[q])
        pieces.append(Arc(dsc, (float(c[0]), float(c[1])), r, a0, sw))
        k = passes.get(dsc, 0)
        passes[dsc] = k + 1
        contacts.append(Contact(dsc, "ccw" if sig[q] > 0 else "cw", abs(sw), len(pieces) - 1, s, s + r * abs(sw), k))
        s += r * abs(sw)
    return TautPath(tuple(pieces), s, tuple(contacts))


# --------------------------------------------------------------------------- #
# Public API                                                                   #
# --------------------------------------------------------------------------- #


def taut_path(points, centres, radii, *, intrusion_tol=None, warm=None) -> TautPath:
    """Shortest path homotopic to a polyline among disjoint discs (the taut string).

    Parameters
    ----------
    points : (n, 2) float, mm
        Loose string, n >= 2; its ends are fixed.  Must not enter any disc.
    centres : (m, 2) float, mm
        Disc centres (m may be 0).
    radii : (m,) float, mm
        Effective radii (rod + string radius + clearance), > 0; discs must be
        pairwise disjoint (tangent allowed).
    intrusion_tol : float, mm, optional
        How deep the polyline may dip into a disc before it is rejected;
        default ``REL_TOL * scale``.  Only needed to re-tauten a sampled
        taut path, whose chords dip ``spacing**2 / (8 r)`` into the discs.
    warm : sequence of (int, int, float), optional
        Anchors (disc, side ±1, sweep rad) of a nearby solution
        (:func:`pipeline.geom.taut.strings.path_anchors`): a warm start
        (:func:`pipeline.geom.taut.discs.warm_start`). The same answer, to the
        last bit; only the cost differs.

    Returns
    -------
    TautPath
        The unique shortest path with the same endpoints homotopic to
        ``points`` in the plane minus the discs (self-crossings ignored).

    Raises
    ------
    ValueError
        Bad shapes, non-finite values, radius <= 0, overlapping discs, or a
        polyline entering a disc.
    RuntimeError
        If the continuation fails to converge (not expected; please report).

    Notes
    -----
    Algorithm, cost and references: see the module docstring.
    """
    P, C, R, tol = _validate(points, centres, radii, intrusion_tol)
    target = homotopy_word(P, C)
    if warm is not None and len(C):
        got = warm_start(P[0], P[-1], C, R, warm, target, tol)
        if got is not None:
            return _assemble(C, R, *got)
    bends = point_geodesic(P, C) if len(C) else []
    ids, sig, g = continuation(P[0], P[-1], C, R, bends, target, tol)
    return _assemble(C, R, ids, sig, g)


def tautpath_homotopy_word(path: TautPath, centres) -> tuple[tuple[int, int], ...]:
    """:func:`homotopy_word` of an exact :class:`TautPath`.

    Arcs are replaced by inscribed chords of angular step <= pi/4: the region
    between an arc and its chords lies inside the arc's own disc, which holds
    no other centre, and a step < pi keeps the winding about its own centre,
    so the word is exact (not a sampling approximation).

    Parameters
    ----------
    path : TautPath
    centres : (m, 2) float, mm

    Returns
    -------
    tuple of (int, int)
    """
    pts = [path.pieces[0].start]
    for pc in path.pieces:
        if isinstance(pc, Segment):
            pts.extend((pc.start, pc.end))
        else:
            n = max(1, math.ceil(abs(pc.sweep) / WORD_ARC_STEP))
            pts.extend(pc.point(pc.start_angle + pc.sweep * i / n) for i in range(1, n))
    return homotopy_word(np.asarray(pts, dtype=float), centres)
