"""The cell test on taut strings: signed Gauss code and cells, robust to shared rods.

Where several passes of the string lie on one rod, the exact taut curves overlap
along the rod (both at the disc radius) and a plane-curve crossing count is
meaningless there; physically the strings lie side by side. A configuration is
certified when *some* ordering of the passes on each shared rod — each pass lifted
a hair (:data:`PERTURB_MM`) further out than the one below it, a symbolic
perturbation — has the input's signed Gauss code and k − s + 1 cells, none smaller
than ``min_area`` (a collapsed cell).

Up to :data:`EXHAUSTIVE_ORDERS` orderings, every one is tried in turn. Beyond (8 rods
each shared by two passes make 256), and when the strands' plan curves are given, only
the loose string's order (:func:`pipeline.geom.stack_order.pass_order`, the order the
passes physically take) and each rod alone in its other orders are tried: 1 + Σ(p! − 1)
checks instead of ∏ p!. A configuration that no ordering certifies, which every removal
trial of the rods stage that breaks the knot is, cost all 256 before: 98.5 % of the
code checks of a chain of 8 overhands (rods stage 28.3 → 4.0 s, 16 overhands 124 → 19.5 s,
the same rods kept).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from pipeline.geom.cells import cell_areas
from pipeline.geom.stack_order import pass_order, passes_by_disc
from pipeline.geom.crossing_update import updated_crossings
from pipeline.geom.topology import CODE_TOL_MM, check_signed_code, plane_crossings, resolve_vertex_crossings

SAMPLE_MM = 0.5  # arc sampling: chord sagitta 0.5²/(8·5 mm) ≈ 0.006 mm
PERTURB_MM = 0.05  # lift of stacked passes: ≫ the sagitta, ≪ any clearance
MAX_PERTURBATION_ORDERS = 256  # orderings tried (2 passes on 8 shared rods)
EXHAUSTIVE_ORDERS = 64  # up to this many orderings all are tried; beyond, the loose string's and its flips


class OrderMemo:
    """The stacking order that last certified, for a run of nearby configurations (the
    steps of a motion): ``order`` maps each shared rod's disc to its passes, inner first.
    Over a small step the passes keep their order on a rod (none can slip past another),
    so :func:`certified_curves` tries it first, before its own search (the loose-order hint
    alone was 19 % of a chain of 20 overhands' layout). The certificate is any order that
    certifies: a configuration the search certifies still passes, and one whose only
    certifying order lies outside the bounded search (beyond 64 orders) but is the
    remembered one now passes too."""

    def __init__(self):
        self.order = None
        self.hint = None   # the loose string's order where the search used it, as ``order``

    def first(self, shared):
        """The remembered order for these shared rods, as a search order, or None."""
        if self.order is None or list(self.order) != list(shared) or any(
                set(self.order[d]) != set(v) for d, v in shared.items()):
            return None
        return tuple(tuple(self.order[d]) for d in shared)


def certified_curves(paths, reference, expected_cells: int, min_area: float, strands=None, plain_too=False,
                     memo: OrderMemo | None = None, flips=None, straight: bool = False):
    """Sampled curves that certify the taut paths, with their CodeCheck; or None.

    Parameters
    ----------
    paths : list of TautPath
        One per strand (:func:`pipeline.geom.taut.taut_path`).
    reference : tuple
        The input's signed code (:meth:`pipeline.artifacts.Diagram.signed_code`).
    expected_cells : int
        k − s + 1.
    min_area : float, mm²
    strands : list of (n, 2) float, mm, optional
        The strands' plan curves (homotopy representatives) the paths were solved from:
        with them, many shared rods are searched in the loose string's order first and
        no further than single-rod flips (module docstring).
    plain_too : bool
        With ``strands`` and many shared rods: where their order and its flips certify
        nothing, then also the first :data:`MAX_PERTURBATION_ORDERS` orders (what the
        search is without ``strands``), so that nothing that search certifies is lost.
    memo : OrderMemo, optional
        Its order is tried first (where it fits these shared rods); the order that
        certifies is remembered in it, with the loose string's order where the search
        used it (``memo.hint``).
    flips : set of int, optional
        With ``strands`` and many shared rods: the discs whose single-rod flips are tried
        after the loose string's order (None: every shared disc). A removal trial of the
        rods stage passes the rods whose passes it changed (or that certified flipped):
        flipping a rod whose passes lie as in the configuration that certified, in the
        order they certified in, only changes that rod's neighbourhood, which was right
        there, so it cannot mend a code broken elsewhere (a trial that fails tries 1 +
        those flips instead of 1 + Σ(p! − 1): a chain of 10 overhands' 21 failing trials
        tried 385 orders).
    straight : bool
        Sample each tangent segment at its two ends only (:func:`lifted_samples`): the
        same plane curves, so the same crossings and cells (tests/test_straight_samples.py
        checks the verdicts agree on every configuration of two knots' rods and layout),
        for callers that use only whether it certifies; the curves returned are coarser.

    Returns
    -------
    (list of (n, 2) float, CodeCheck) or None
        Cost: one code check per ordering tried: ∏ passes! over shared rods up to
        :data:`EXHAUSTIVE_ORDERS`, beyond 1 + Σ(passes! − 1) with ``strands`` (and
        :data:`MAX_PERTURBATION_ORDERS` more with ``plain_too``); at most one more with a
        ``memo`` whose order fits (tried first, then skipped in the search).
    """
    by_disc = passes_by_disc(paths)
    shared = {d: v for d, v in sorted(by_disc.items()) if len(v) > 1}
    orders = _orders(paths, shared, strands, plain_too, memo, flips)
    base = None   # the first order's lifts, sample owners and crossings: later orders update them
    for order in orders:
        lift = {(k, piece): rank * PERTURB_MM for stack in order for rank, (k, piece) in enumerate(stack)}
        lifts = [{n: lift.get((k, n), 0.0) for n in range(len(p.pieces))} for k, p in enumerate(paths)]
        sampled = [lifted_samples(p, SAMPLE_MM, lifts[k], owners=True, straight=straight) for k, p in enumerate(paths)]
        curves, owners = [c for c, _ in sampled], [o for _, o in sampled]
        pc = None
        if base is not None:
            changed = [{n for n in lk if lk[n] != bk[n]} for lk, bk in zip(lifts, base[0])]
            pc = updated_crossings(base[2], base[1], curves, owners, changed, vertex_gap=CODE_TOL_MM,
                                   eps=CODE_TOL_MM)
        if pc is None:
            pc = plane_crossings(curves, vertex_gap=CODE_TOL_MM, eps=CODE_TOL_MM)
            if base is None:
                base = (lifts, owners, pc)
        pc = resolve_vertex_crossings(pc, curves, CODE_TOL_MM)
        check = check_signed_code(curves, reference, crossings=pc)
        if not check.ok:
            continue
        cells = cell_areas(curves, pc)   # the faces of the crossings just checked (pipeline.geom.cells)
        if len(cells) == expected_cells and min(cells) >= min_area:
            if memo is not None:
                memo.order = dict(zip(shared, order))
            return curves, check
    return None


def _orders(paths, shared, strands, plain_too, memo, flips):
    """The stacking orders :func:`certified_curves` tries, in turn (its docstring), lazily:
    the loose string's order is worked out (and kept in ``memo.hint``) only if the search
    gets to it, after a remembered order that did not certify."""
    if memo is not None:
        memo.hint = None
    plain = itertools.islice(itertools.product(*(itertools.permutations(lst) for lst in shared.values())),
                             MAX_PERTURBATION_ORDERS)
    if strands is not None and math.prod(math.factorial(len(lst)) for lst in shared.values()) > EXHAUSTIVE_ORDERS:
        hinted = _hinted_orders(paths, strands, shared, flips, memo)
        orders = itertools.chain(hinted, plain) if plain_too else hinted
    else:
        orders = plain
    remembered = memo.first(shared) if memo is not None else None
    if remembered is not None:   # first, and not again in the search
        orders = itertools.chain([remembered], (o for o in orders if o != remembered))
    return orders


def _hint(paths, strands, shared) -> tuple:
    """The loose string's order on every shared rod (pipeline.geom.stack_order), as a search
    order; ``shared``: disc → its passes."""
    hint = pass_order(paths, strands)
    first = []
    for disc, lst in shared.items():
        h = hint.get(disc)
        first.append(tuple(h + [p for p in lst if p not in h]) if h else tuple(lst))
    return tuple(first)


def _hinted_orders(paths, strands, shared, flips=None, memo=None):
    """The loose string's order (:func:`_hint`, kept in ``memo.hint``), then each rod alone
    in its other orders (only the discs in ``flips``, where given); ``shared``: disc → its
    passes."""
    first = _hint(paths, strands, shared)
    if memo is not None:
        memo.hint = dict(zip(shared, first))
    yield first
    for j, (disc, lst) in enumerate(shared.items()):
        if flips is not None and disc not in flips:
            continue
        for perm in itertools.permutations(lst):
            if perm != first[j]:
                yield tuple(first[:j]) + (perm,) + tuple(first[j + 1:])


def cell_test(diagram, string_diameter_mm: float, straight: bool = False):
    """The cell test of one knot: ``test(paths, strands=None, plain_too=False, memo=None, flips=None)`` →
    :func:`certified_curves` for its signed code, k − s + 1 cells and a collapse area of
    one string cross-section (d²); ``straight``: its segments sampled at their ends only."""
    reference = diagram.signed_code()
    expected = len(diagram.crossings) - len(diagram.strands) + 1
    min_area = string_diameter_mm ** 2

    def test(paths, strands=None, plain_too=False, memo=None, flips=None):
        return certified_curves(paths, reference, expected, min_area, strands, plain_too, memo, flips, straight)

    return test


def shared_passes(paths) -> list:
    """Per disc touched at all, in disc order: [(strand, arc piece index), ...]."""
    by_disc = passes_by_disc(paths)
    return [by_disc[d] for d in sorted(by_disc)]


def lifted_samples(path, spacing, lift, owners: bool = False, straight: bool = False):
    """(k, 2) polyline of a TautPath with arc ``piece`` lifted to radius + ``lift[piece]``;
    with ``owners``, also (k,) int: the piece each sample came from. Arcs are sampled every
    ``spacing`` mm or less; tangent segments too, or with ``straight`` at their two ends
    only (a segment's samples lie on it: the polyline is the same plane curve).

    The tangent segments' ends move out with their arcs, so a lifted pass stays a
    hair outside the pass below it and crosses it cleanly where it leaves the stack.
    """
    pieces = path.pieces

    def lifted_end(n, point):
        if 0 <= n < len(pieces) and lift.get(n, 0.0):
            arc = pieces[n]
            v = np.asarray(point) - np.asarray(arc.centre)
            return np.asarray(point) + lift[n] * v / np.hypot(*v)
        return np.asarray(point, dtype=float)

    # Per piece: its sample count and the numbers of its np.linspace; every piece's samples
    # are then computed at once, with the same operations element by element (so the same bits).
    rows = []   # (count, stop, is_arc, x0, y0, dx or radius, dy or start angle)
    for n, piece in enumerate(pieces):
        if hasattr(piece, "sweep"):
            r = piece.radius + lift.get(n, 0.0)
            steps = max(2, int(math.ceil(abs(piece.sweep) * r / spacing)) + 1)
            rows.append((steps, piece.sweep, True, piece.centre[0], piece.centre[1], r, piece.start_angle))
        else:
            a, b = lifted_end(n - 1, piece.start), lifted_end(n + 1, piece.end)
            steps = 2 if straight else max(2, int(math.ceil(np.hypot(*(b - a)) / spacing)) + 1)
            d = b - a
            rows.append((steps, 1.0, False, a[0], a[1], d[0], d[1]))
    pts = _linspace_samples(rows)
    keep = np.concatenate(([True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9))
    if owners:
        return pts[keep], np.repeat(np.arange(len(rows)), [r[0] for r in rows])[keep]
    return pts[keep]


def _linspace_samples(rows) -> np.ndarray:
    """(sum of counts, 2) float: per row ``(count, stop, is_arc, x0, y0, p, q)`` the points
    of ``np.linspace(0.0, stop, count)`` (numpy's arithmetic: index × (stop / (count − 1)),
    or (index / (count − 1)) × stop where that step is 0, plus 0.0, the last one ``stop``)
    as ``(x0 + p·cos(q + y), y0 + p·sin(q + y))`` on an arc (p its radius, q its start
    angle), ``(x0 + y·p, y0 + y·q)`` on a segment."""
    count = np.array([r[0] for r in rows], dtype=np.int64)
    stop, is_arc, x0, y0, p, q = (np.array([r[k] for r in rows], dtype=dt) for k, dt in
                                  ((1, np.float64), (2, bool), (3, np.float64), (4, np.float64),
                                   (5, np.float64), (6, np.float64)))
    first = np.cumsum(count) - count
    index = (np.arange(int(count.sum())) - np.repeat(first, count)).astype(np.float64)
    div = (count - 1).astype(np.float64)
    step = stop / div
    y = np.where(np.repeat(step == 0, count), index / np.repeat(div, count) * np.repeat(stop, count),
                 index * np.repeat(step, count))
    y += 0.0
    y[first + count - 1] = stop
    arc = np.repeat(is_arc, count)
    xs, ys, ps, qs = (np.repeat(v, count) for v in (x0, y0, p, q))
    out = np.empty((len(y), 2))
    t = qs[arc] + y[arc]
    out[arc, 0] = xs[arc] + ps[arc] * np.cos(t)
    out[arc, 1] = ys[arc] + ps[arc] * np.sin(t)
    seg = ~arc
    out[seg, 0] = xs[seg] + y[seg] * ps[seg]
    out[seg, 1] = ys[seg] + y[seg] * qs[seg]
    return out
