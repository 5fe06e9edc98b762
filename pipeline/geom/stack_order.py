"""Which of two passes sharing a rod lies inside: the loose string's order.

Two passes of the string that wrap one rod over a common angle lie one on the other
(:mod:`pipeline.geom.stacking`). The inner one is the pass that the string's plan curve
(the homotopy representative: the trace carried with the rods, of which the loose
channel is a per-unit scaling) has nearer the rod along the ray through the middle of
the shared angle: as the string tightens each pass closes on the rod without crossing
the other there, so the inner pass stays inner. One strand may pass a rod twice at the
same polar angles (there and back); the ray crossing of each pass is then told apart by
its turning direction and its place along the string.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi
OVERLAP_MIN_RAD = 1e-9  # two passes share an angle when their contacts overlap by more


def arc_range(arc) -> tuple[float, float]:
    """(low, span) of an arc's outward normals, rad: the ccw interval it covers."""
    lo = arc.start_angle if arc.sweep >= 0 else arc.start_angle + arc.sweep
    return lo % TWO_PI, min(abs(arc.sweep), TWO_PI)


def shared_angle(a, b) -> tuple[float, float]:
    """(middle, measure) of the angle two arcs on one disc both cover, rad; measure 0
    when they share none (the middle of the larger piece when they share two)."""
    (la, sa), (lb, sb) = arc_range(a), arc_range(b)
    best = (0.0, 0.0)
    for shift in (-TWO_PI, 0.0, TWO_PI):
        lo, hi = max(la, lb + shift), min(la + sa, lb + shift + sb)
        if hi - lo > best[1]:
            best = (((lo + hi) / 2) % TWO_PI, hi - lo)
    return best


# -- the pass order ------------------------------------------------------------------

class PlanStrands(tuple):
    """Plan curves (a tuple of (n, 2) arrays, never changed) that remember their polar
    views about rod centres (:meth:`_Views.polar`) from one :func:`pass_order` call to the
    next. The rods stage asks for the loose order of the same strands among hundreds of
    rod sets whose centres do not move: each view was computed again per call, 19 % of a
    chain of 30 overhands' rods stage."""

    def __new__(cls, curves):
        out = super().__new__(cls, (np.asarray(c, dtype=float) for c in curves))
        out.polar_memo = {}
        return out


class _Views:
    """What :func:`pass_order` needs of the paths and strands, each computed once per call:
    a strand's polar angles (unwrapped), radii and arc lengths about a rod, and a path's
    unwrapped polar angle at the start of each of its pieces about a rod. Every value is the
    one the per-pass computation gives (the same operations on the same numbers), so the
    order is the same; passes of one rod share the work instead of repeating it over the
    whole strand, which made the hint cost O(rods × samples) per pass."""

    def __init__(self, paths, strands):
        self.paths, self.strands = paths, strands
        self._polar, self._pieces, self._ends = {}, {}, {}

    def polar(self, k, disc, centre):
        """(unwrapped polar angle from the strand's own start, radius, arc length) per sample,
        about ``centre`` (the arc lengths too: from the samples less the centre, as the
        per-pass computation took them, since (x₁ − c) − (x₀ − c) is not always x₁ − x₀)."""
        if (k, disc) not in self._polar:
            c = np.asarray(centre, dtype=float)
            kept = getattr(self.strands, "polar_memo", None)
            key = (k, c.tobytes())
            if kept is not None and key in kept:
                self._polar[(k, disc)] = kept[key]
                return kept[key]
            p = np.asarray(self.strands[k], dtype=float) - c[None, :]
            cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
            self._polar[(k, disc)] = (np.unwrap(np.arctan2(p[:, 1], p[:, 0])), np.hypot(p[:, 0], p[:, 1]), cum)
            if kept is not None:
                kept[key] = self._polar[(k, disc)]
        return self._polar[(k, disc)]

    def piece_angles(self, k, disc, centre) -> list:
        """Unwrapped polar angle about ``centre`` at the start of each piece of path ``k``
        (and after its last), from the path's start, rad. (Python floats: the same
        products and differences as on numpy scalars, at a fraction of the cost.)"""
        if (k, disc) not in self._pieces:
            cx, cy = float(centre[0]), float(centre[1])
            first = self.paths[k].pieces[0].start
            u = math.atan2(first[1] - cy, first[0] - cx)
            out = [u]
            for arc_centre, sweep, (ax, ay), (bx, by) in self.ends(k):
                if arc_centre is not None and math.hypot(arc_centre[0] - cx, arc_centre[1] - cy) < 1e-9:
                    u += sweep
                else:
                    vax, vay, vbx, vby = ax - cx, ay - cy, bx - cx, by - cy
                    u += math.atan2(vax * vby - vay * vbx, vax * vbx + vay * vby)
                out.append(u)
            self._pieces[(k, disc)] = out
        return self._pieces[(k, disc)]

    def ends(self, k) -> list:
        """Per piece of path ``k``: (arc centre or None, sweep, start point, end point)."""
        if k not in self._ends:
            rows = []
            for pc in self.paths[k].pieces:
                arc = hasattr(pc, "sweep")
                a, b = (pc.point(pc.start_angle), pc.point(pc.start_angle + pc.sweep)) if arc else (pc.start, pc.end)
                rows.append((pc.centre if arc else None, pc.sweep if arc else 0.0,
                             (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
            self._ends[k] = rows
        return self._ends[k]

    def ray_radius(self, k, disc, centre, u_target, u_start, sign: float, fraction: float) -> float:
        """Distance from ``centre`` (mm) at which strand ``k`` crosses polar angle ``u_target``
        (unwrapped like the path, from the same start) turning the pass's way (``sign``
        +1 ccw, −1 cw), at the crossing nearest ``fraction`` of its length; inf if none.

        One strand may pass a rod several times at the same unwrapped angle (there and
        back); the turning direction and the place along the string tell the passes apart."""
        raw, r, cum = self.polar(k, disc, centre)
        u = raw + (u_start - raw[0])
        a, b = u[:-1] - u_target, u[1:] - u_target
        hit = np.flatnonzero(((a < 0) & (b >= 0) if sign > 0 else (a > 0) & (b <= 0)))
        if not len(hit):
            return math.inf
        w = a[hit] / (a[hit] - b[hit])
        at = cum[hit] + w * (cum[hit + 1] - cum[hit])
        j = int(np.argmin(np.abs(at / max(cum[-1], 1e-12) - fraction)))
        return float(r[hit[j]] + w[j] * (r[hit[j] + 1] - r[hit[j]]))


def passes_by_disc(paths) -> dict:
    """disc index → its passes ``(strand, arc piece)``, in strand order, then path order."""
    by_disc: dict = {}
    for k, path in enumerate(paths):
        for c in path.contacts:
            by_disc.setdefault(c.disc, []).append((k, c.piece))
    return by_disc


def pass_order(paths, strands) -> dict:
    """Per rod disc, its passes that share an angle with another, inner first.

    Parameters
    ----------
    paths : list of TautPath (one per strand)
    strands : list of (n, 2) float, mm — the strands' plan curves in the same
        configuration (homotopy representatives, starting where the paths start).

    Returns
    -------
    dict disc index → list of (strand, arc piece) — inner first. For a pair, the pass
    whose curve crosses the ray through the middle of their shared angle nearer the
    rod is inner (ties: path order).
    """
    order, views = {}, _Views(paths, strands)
    for disc, passes in sorted(passes_by_disc(paths).items()):
        if len(passes) < 2:
            continue
        arcs = {p: paths[p[0]].pieces[p[1]] for p in passes}
        centre = arcs[passes[0]].centre
        below: dict = {p: set() for p in passes}
        stacked = set()
        for i, p in enumerate(passes):
            for q in passes[i + 1:]:
                mid, measure = shared_angle(arcs[p], arcs[q])
                if measure <= OVERLAP_MIN_RAD:
                    continue
                rp, rq = (_pass_radius(views, x, disc, arcs[x], centre, mid) for x in (p, q))
                inner, outer = (p, q) if rp <= rq else (q, p)
                below[outer].add(inner)
                stacked |= {p, q}
        if stacked:
            order[disc] = _ranked([p for p in passes if p in stacked], below)
    return order


def _pass_radius(views, p, disc, arc, centre, mid) -> float:
    k, piece = p
    paths = views.paths
    lo = arc.start_angle
    alpha = lo + ((mid - lo) % TWO_PI if arc.sweep >= 0 else -((lo - mid) % TWO_PI))
    u = views.piece_angles(k, disc, centre)[piece] + (alpha - lo)
    start = paths[k].pieces[0].start
    u0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    contact = next(c for c in paths[k].contacts if c.piece == piece)
    s_mid = contact.s_start + arc.radius * abs(alpha - lo)
    return views.ray_radius(k, disc, centre, u, u0, 1.0 if arc.sweep >= 0 else -1.0, s_mid / paths[k].length)


def _ranked(passes, below) -> list:
    """Passes ordered so that each comes after every pass it lies on (ties: given order;
    a cycle, which crossing rays cannot make for two passes, breaks at the first)."""
    out, left = [], list(passes)
    while left:
        ready = [p for p in left if not (below[p] & set(left))] or left[:1]
        out.append(ready[0])
        left.remove(ready[0])
    return out
