"""Stacked passes: where two passes of the string share a rod, the outer lies on the inner.

The taut solver (:mod:`pipeline.geom.taut.path`) lays every pass of a rod on the same disc
(radius R: rod + string radius + clearance), so two passes that wrap the rod over a
common angle overlap there. A real string cannot: over that angle the outer pass lies
on the inner string, its centreline one string diameter d further out, and a length
measured along the outer pass is longer than the solver's by about d per radian shared
plus its climb on and off the inner string (issue #11: 2.4 mm on a 200 mm bow of the
cloverleaf).

Model
-----
Each pass that shares an angle with passes below it on its rod wraps an *obstacle*:
the convex hull of the rod's disc and the lower passes' contact curves, each lifted
radially by d. With one pass below, that is the disc plus the arc of radius R + d over
the inner pass's contact: the outer pass rides the lifted arc, and where the inner
pass leaves the rod the outer comes down from the lifted arc's end along a straight
edge to its tangent point on the disc, crossing the inner pass's departing leg (the
crossing the knot has at that rod, at two heights). Passes whose contacts share no
angle are independent: they cross at two heights without one resting on the other.
Three or more passes stack the same way, each on the hull of those below.

Which pass is inner is the loose string's order: along the ray from the rod through
the middle of the shared angle, the pass whose plan curve (the homotopy representative,
the loose channel's shape scaled about its unit) comes nearer the rod is inner; it stays
inner as the string tightens (:func:`pipeline.geom.stack_order.pass_order`).

Geometry
--------
Every obstacle is a convex set given by its *elements*: arcs centred on the rod (the
disc, lifted arcs) valid over a range of outward normals, and points (lifted arc ends).
Its support function is the elements' maximum, ``h(φ) = max_e (c_e·n(φ) + r_e)``,
n(φ) = (cos φ, sin φ). A taut piece between two obstacles is their common supporting
line on the sides of the solved path (a 1-D root in the line's direction, Brent on the
support functions); a wrap follows the hull boundary from the arrival normal to the
departure normal: the element arcs ``r_e·Δφ`` plus the straight edges where the maximum
passes from one element to the next (switch angles in closed form). Both are exact to
the root finder's 1e-13 rad. The contacts kept are the solver's; a pass that the lift
would push off its rod, or a lifted piece that would cut another disc, raises
:class:`StackingError` (the caller keeps the unstacked measure and says so).
The lifted curves and the passes on them depend on each other through the strand; a
fixed-point iteration runs until no tangent point moves by more than 1e-9 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geom.brent import brentq
from pipeline.geom.stack_order import OVERLAP_MIN_RAD, TWO_PI, shared_angle
from pipeline.geom.taut.discs import seg_dist

GRID_RAD = 0.002  # switch search along a wrap: no element of a hull is active over less
ARC_SAMPLE_MM = 0.25  # chord length of a wrap's samples (chord sag ≤ 0.25²/(8·5) ≈ 0.002 mm)
MAX_ROUNDS = 30
MOVE_TOL_MM = 1e-9


class StackingError(ValueError):
    """The stacked passes change the path's contacts (a pass pushed off its rod, a
    lifted piece cutting another disc): the stacking model does not apply as solved."""


@dataclass(frozen=True)
class StackedStrands:
    """The strands with stacked passes.

    ``curves``: per strand, the (n, 2) plan polyline (mm), wraps sampled at chords of
    :data:`ARC_SAMPLE_MM`; ``lengths``: per strand, its exact length (mm); ``order``: per
    rod disc with stacked passes, its passes ``(strand, piece)`` inner first;
    ``lift_mm``: d.
    """

    curves: tuple
    lengths: tuple
    order: dict
    lift_mm: float


class Shape:
    """A convex obstacle by its elements: rows ``(cx, cy, r, lo, span)`` — an arc of
    radius r ≥ 0 (mm; 0: a point) about (cx, cy), valid for outward normals lo … lo + span
    (rad; span ≥ 2π: all of them). Its support function is the rows' maximum."""

    __slots__ = ("rows", "cx", "cy", "r", "lo", "span")

    def __init__(self, rows):
        self.rows = tuple(tuple(float(x) for x in row) for row in rows)
        a = np.asarray(self.rows, dtype=np.float64).reshape(-1, 5)
        self.cx, self.cy, self.r, self.lo, self.span = a.T

    def values(self, phi) -> np.ndarray:
        """(len(phi), n) support values of every row, −inf where it is not valid."""
        phi = np.atleast_1d(np.asarray(phi, dtype=np.float64))[:, None]
        h = self.cx[None, :] * np.cos(phi) + self.cy[None, :] * np.sin(phi) + self.r[None, :]
        valid = (self.span[None, :] >= TWO_PI - 1e-12) | \
            (np.mod(phi - self.lo[None, :], TWO_PI) <= self.span[None, :] + 1e-12)
        return np.where(valid, h, -np.inf)

    def value(self, i: int, phi: float):
        """Row i's support value (mm) at normal ``phi``, or None where it is not valid."""
        cx, cy, r, lo, span = self.rows[i]
        if span < TWO_PI - 1e-12 and (phi - lo) % TWO_PI > span + 1e-12:
            return None
        return cx * math.cos(phi) + cy * math.sin(phi) + r

    def support(self, phi: float) -> tuple[float, int]:
        """Support value (mm) at outward normal ``phi`` and the row attaining it."""
        best, arg = -math.inf, 0
        for i in range(len(self.rows)):
            v = self.value(i, phi)
            if v is not None and v > best:
                best, arg = v, i
        return best, arg

    def point(self, i: int, phi: float) -> np.ndarray:
        """Support point ((2,) mm) of row i at normal phi."""
        cx, cy, r = self.rows[i][:3]
        return np.array([cx + r * math.cos(phi), cy + r * math.sin(phi)])


def _once(f):
    """``f`` evaluated once per argument: the bracket search and Brent then see the same
    values, so a root found stays found when the last bits of sin and cos differ between
    calls (tests/noise.py, other CPUs)."""
    seen: dict = {}

    def once(x):
        key = float(x).hex()
        if key not in seen:
            seen[key] = f(x)
        return seen[key]

    return once


def _normal(side: str, psi: float) -> float:
    """Outward normal at a contact on ``side`` for a line of direction psi (rad)."""
    return psi - math.pi / 2 if side == "ccw" else psi + math.pi / 2


def common_tangent(a, side_a, b, side_b, psi0: float):
    """The directed line that leaves obstacle ``a`` on ``side_a`` and meets ``b`` on
    ``side_b``, nearest direction ``psi0`` (rad).

    Returns
    -------
    (psi, phi_a, phi_b, x_a, x_b): its direction, the outward normals (rad) and the
    tangent points ((2,) mm) on each.
    """
    sigma = 1.0 if side_a == side_b else -1.0

    @_once
    def f(psi):
        return a.support(_normal(side_a, psi))[0] - sigma * b.support(_normal(side_b, psi))[0]

    f0 = f(psi0)
    lo = hi = None
    if f0 == 0.0:
        lo = hi = psi0
    step = 1e-4
    while lo is None and step < 1.6:
        for s in (step, -step):
            if f(psi0 + s) * f0 <= 0.0:
                lo, hi = sorted((psi0, psi0 + s))
                break
        step *= 2.0
    if lo is None:
        raise StackingError("no common tangent near the solved one")
    psi = lo if lo == hi else brentq(f, lo, hi, xtol=1e-13)
    pa, pb = _normal(side_a, psi), _normal(side_b, psi)
    xa, xb = a.point(a.support(pa)[1], pa), b.point(b.support(pb)[1], pb)
    if (xb - xa) @ np.array([math.cos(psi), math.sin(psi)]) < -1e-9:
        raise StackingError("the tangent runs backwards")
    return psi, pa, pb, xa, xb


def wrap(el, phi_in: float, phi_out: float, direction: int, sweep_near: float, spacing: float = ARC_SAMPLE_MM):
    """Follow the obstacle's boundary from normal ``phi_in`` to ``phi_out``.

    ``direction`` +1 walks ccw (a 'ccw' contact), −1 cw; the sweep taken is the one
    nearest ``sweep_near`` (≥ 0, rad: windings kept).

    Returns
    -------
    (length_mm, points, pieces): the exact boundary length, its samples ((k, 2) mm,
    chords ≤ ``spacing`` on arcs, straight edges as one chord), and the active pieces
    ``(element, normal from, normal to)`` in walk order; ``spacing`` None: the pieces
    only (length and points None).
    """
    w = direction * (phi_out - phi_in)
    w += TWO_PI * round((sweep_near - w) / TWO_PI)
    if w < -1e-9:
        raise StackingError("a stacked pass leaves its rod")
    w = max(w, 0.0)
    pieces = _active_pieces(el, phi_in, phi_in + direction * w, direction, w)
    if spacing is None:
        return None, None, pieces
    length, pts = 0.0, []
    for i, a, b in pieces:
        cx, cy, r = el.rows[i][:3]
        m = max(1, int(math.ceil(r * abs(b - a) / spacing))) if r > 0 else 1
        phis = np.linspace(a, b, m + 1)
        arc_pts = np.stack([cx + r * np.cos(phis), cy + r * np.sin(phis)], axis=1)
        if pts:
            length += float(np.hypot(*(arc_pts[0] - pts[-1][-1])))  # the straight edge
        length += r * abs(b - a)
        pts.append(arc_pts)
    return length, np.concatenate(pts), pieces


def _active_pieces(el, phi_in, phi_end, direction, w) -> list:
    """The rows active along a wrap of ``w`` rad from ``phi_in``: ``(row, from, to)``."""
    if len(el.rows) == 1:
        return [(0, phi_in, phi_end)]
    n = max(2, int(math.ceil(w / GRID_RAD)) + 1)
    grid = phi_in + direction * np.linspace(0.0, w, n)
    active = np.argmax(el.values(grid), axis=1)
    pieces, start, cur = [], phi_in, int(active[0])
    for j in np.flatnonzero(active[1:] != active[:-1]):
        nxt = int(active[j + 1])
        s = _switch(el, cur, nxt, grid[j], grid[j + 1])
        pieces.append((cur, start, s))
        start, cur = s, nxt
    pieces.append((cur, start, phi_end))
    return pieces


def _switch(el, e, f, a, b) -> float:
    """The normal between grid angles a and b where row f takes over from row e."""
    @_once
    def g(phi):
        vf, ve = el.value(f, phi), el.value(e, phi)
        return vf - ve if vf is not None and ve is not None else (1.0 if vf is not None else -1.0)

    if a == b or g(a) * g(b) > 0:
        return float(b)
    return float(brentq(g, min(a, b), max(a, b), xtol=1e-13))


def lifted(el, pieces, centre, lift: float) -> list:
    """Rows of the elements of a pass's contact curve lifted radially by ``lift`` (mm):
    each active arc at radius + lift over its normals, each end and each point element
    moved out along its ray from ``centre``."""
    c = np.asarray(centre, dtype=float)
    rows = []
    for i, a, b in pieces:
        cx, cy, r = el.rows[i][:3]
        ends = [np.array([cx + r * math.cos(x), cy + r * math.sin(x)]) for x in (a, b)]
        if r > 0 and abs(b - a) > 0:
            lo = min(a, b) % TWO_PI
            rows.append((cx, cy, r + lift, lo, abs(b - a)))
        for p in ends:
            v = p - c
            rho = math.hypot(*v)
            q = p + lift * v / rho if rho > 0 else p
            rows.append((q[0], q[1], 0.0, 0.0, TWO_PI))
    return rows


# -- the stacked strands ---------------------------------------------------------------

def stacked_strands(paths, centres, disc_radius: float, lift_mm: float, order: dict) -> StackedStrands:
    """The strands with every stacked pass on the passes below it.

    Parameters
    ----------
    paths : list of TautPath — the solver's strands (every pass on its disc)
    centres : (m, 2) float, mm — the rod discs' centres
    disc_radius : float, mm — R
    lift_mm : float, mm — d, the string diameter: how far a pass lies outside the one below
    order : dict disc → list of (strand, piece), inner first
        (:func:`pipeline.geom.stack_order.pass_order`)

    Returns
    -------
    StackedStrands

    Raises
    ------
    StackingError
        The lift changes a path's contacts (see the module docstring).
    """
    C = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    below, arcs = {}, {}
    for disc, passes in order.items():
        for i, p in enumerate(passes):
            arcs[p] = paths[p[0]].pieces[p[1]]
            below[p] = [q for q in passes[:i] if shared_angle(arcs[q], arcs[p])[1] > OVERLAP_MIN_RAD]
    disc_row = {d: (C[d, 0], C[d, 1], disc_radius, 0.0, TWO_PI) for d in range(len(C))}
    curve = {}
    for p, arc in arcs.items():
        el = Shape([disc_row[arc.disc]])
        curve[p] = lifted(el, [(0, arc.start_angle, arc.start_angle + arc.sweep)], arc.centre, lift_mm)
    moving = sorted({p[0] for p, b in below.items() if b})
    state = {k: None for k in moving}
    for _ in range(MAX_ROUNDS):
        moved = 0.0
        for k in moving:
            result = _realize(paths[k], k, C, disc_radius, disc_row, below, curve, False)
            if state[k] is not None:
                moved = max(moved, max(float(np.max(np.abs(a - b))) for a, b in zip(result["ends"], state[k]["ends"])))
            else:
                moved = math.inf
            state[k] = result
        for k in moving:
            for piece, (el, pieces, centre) in state[k]["wraps"].items():
                if (k, piece) in curve:
                    curve[(k, piece)] = lifted(el, pieces, centre, lift_mm)
        if moved <= MOVE_TOL_MM:
            break
    else:
        raise StackingError("the stacked passes did not settle")
    for k in moving:
        state[k] = _realize(paths[k], k, C, disc_radius, disc_row, below, curve, True)
    curves, lengths = [], []
    for k, path in enumerate(paths):
        if k in state:
            curves.append(state[k]["curve"])
            lengths.append(state[k]["length"])
        else:
            curves.append(path.sample(ARC_SAMPLE_MM))
            lengths.append(float(path.length))
    return StackedStrands(tuple(curves), tuple(lengths), {d: list(v) for d, v in order.items()}, float(lift_mm))


def _realize(path, k, C, disc_r, disc_row, below, curve, final: bool) -> dict:
    """One strand's stacked path from the current lifted curves: its tangents, and the
    wraps of its stacked passes (every wrap, its samples and its length when ``final``)."""
    pieces = path.pieces
    contacts = sorted(path.contacts, key=lambda c: c.piece)
    start, end = np.asarray(pieces[0].start, dtype=float), np.asarray(pieces[-1].end, dtype=float)
    shapes = []
    for c in contacts:
        rows = [disc_row[c.disc]] + [row for q in below.get((k, c.piece), []) for row in curve[q]]
        shapes.append(Shape(rows))
    nodes = [(Shape([(start[0], start[1], 0.0, 0.0, TWO_PI)]), None)] + \
            [(el, c) for el, c in zip(shapes, contacts)] + \
            [(Shape([(end[0], end[1], 0.0, 0.0, TWO_PI)]), None)]
    tangents = []
    for j in range(len(nodes) - 1):
        (ea, ca), (eb, cb) = nodes[j], nodes[j + 1]
        side_a = ca.side if ca is not None else (cb.side if cb is not None else "ccw")
        side_b = cb.side if cb is not None else side_a
        psi0 = _segment_direction(pieces, 2 * j)
        if len(ea.rows) == 1 and len(eb.rows) == 1:  # two plain discs (or ends): the solver's piece
            seg = pieces[2 * j]
            tangents.append((psi0, _normal(side_a, psi0), _normal(side_b, psi0),
                             np.asarray(seg.start, dtype=float), np.asarray(seg.end, dtype=float)))
        else:
            tangents.append(common_tangent(ea, side_a, eb, side_b, psi0))
    a = np.array([t[3] for t in tangents])
    b = np.array([t[4] for t in tangents])
    dist = seg_dist(a, b, C)
    for j in range(len(tangents)):
        own = {c.disc for c in (nodes[j][1], nodes[j + 1][1]) if c is not None}
        for d in range(len(C)):
            if d not in own and dist[j, d] < disc_r * (1 - 1e-9):
                raise StackingError("a lifted piece cuts another rod's disc")
    length = float(np.sum(np.hypot(*(b - a).T)))
    pts, wraps = [start[None, :]], {}
    for j, (el, c) in enumerate(nodes[1:-1]):
        if not final and (k, c.piece) not in curve:
            continue
        phi_in, phi_out = tangents[j][2], tangents[j + 1][1]
        arc = pieces[c.piece]
        w_len, w_pts, w_pieces = wrap(el, phi_in, phi_out, 1 if c.side == "ccw" else -1, abs(arc.sweep),
                                      ARC_SAMPLE_MM if final else None)
        wraps[c.piece] = (el, w_pieces, arc.centre)
        if final:
            length += w_len
            pts.append(w_pts)
    if not final:
        return {"wraps": wraps, "ends": [np.concatenate([t[3], t[4]]) for t in tangents]}
    pts.append(end[None, :])
    curve_pts = np.concatenate(pts)
    keep = np.concatenate(([True], np.hypot(*np.diff(curve_pts, axis=0).T) > 1e-9))
    return {"curve": curve_pts[keep], "length": length, "wraps": wraps,
            "ends": [np.concatenate([t[3], t[4]]) for t in tangents]}


def _segment_direction(pieces, n) -> float:
    """Direction (rad) of segment piece ``n``; along the neighbouring arc's end where
    the segment has no length."""
    seg = pieces[n]
    dx, dy = seg.end[0] - seg.start[0], seg.end[1] - seg.start[1]
    if math.hypot(dx, dy) > 1e-9:
        return math.atan2(dy, dx)
    arc = pieces[n - 1] if n > 0 else pieces[n + 1]
    end = arc.start_angle + arc.sweep if n > 0 else arc.start_angle
    return end + (math.pi / 2 if arc.sweep >= 0 else -math.pi / 2)
