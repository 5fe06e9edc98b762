"""The loose configuration of the layout (DESIGN §2 "Loose and tight").

The tight layout scaled about one centre per atomic knot unit by the smallest λ ≥ 1
at which the candidate variant's clearances hold (:meth:`LooseSetup.loose_for`):
strand pieces a channel plus a wall apart, rods clear of the channel (six-piece: a
wall between each rod hole and the channel), slider carriages apart, no two rods
meeting on their way to the tight layout, the spool through every empty cell, and the
knot kept. Stationary rods stand in both configurations and are carried back to
their place, pushing the string; doubled copies start slid towards their cell centre.
Then occlusion removal stretches the loose layout along the cut axis.

A compound knot with a host (:func:`pipeline.compound.host_labels`: the Ruyi's unit 4,
whose bows hold units 1–3) scales about one centre at once: a unit in the host's bow
cannot grow about its own centre while the bow grows about the host's, short of a gap of
(λ − 1) times their two radii, and scaling the whole knot carries the inner units out on
the host's growth (the Ruyi's unit by unit search failed in 12.7 s; one centre: 1.7 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.compound import host_labels
from pipeline.fits import compensation as hole_compensation
from pipeline.errors import KnotError
from pipeline.geom.deform import UnitScaling, displacements
from pipeline.geom.grid import snap
from pipeline.geom.planar import min_pair_distance
from pipeline.geom.polyline import cumulative_length
from pipeline.layout.units import one_centre
from pipeline.layout.vertical_elements import occlusion_for, vertical_elements

LOOSE_GROWTH = 1.04  # λ search: geometric growth, then bisection
MAX_LOOSE_SCALE = 6.0
CARRY_STEPS = 8  # stationary rods return to their place in this many pushes of the string
TRACE_SAMPLE_MM = 1.0  # sampling of strands for the channel-gap test
NEAR_MARGIN_MM = 1e-3  # a distance test at d mm measures only the segments within d + this: the rest are farther


@dataclass(frozen=True)
class LooseResult:
    variant: str
    channel: float
    lam: float
    strands: list
    loose: dict
    plan: object
    sections: tuple
    block_mm: float
    elements: int
    fits: bool
    note: str
    area_mm2: float


class LooseSetup:
    """Everything the loose layout of one candidate variant needs."""

    def __init__(self, diagram, rods, frame, units, rod_unit, tight, stationary, tight_strands, carriage, certify,
                 wall, clearance, string_d, printer, fixture):
        self.__dict__.update(locals())
        del self.__dict__["self"]

    def loose_for(self, variant: str, channel: float) -> LooseResult:
        """The loose layout for one candidate: λ, occlusion removal, bed check.

        Six-piece: rods stand through the block, so each keeps a wall between its hole (rod
        plus sliding clearance) and the channel. Spool: no channel; the string must only clear the rods, and the
        cells must let a spool of ``fixture.spool_diameter_mm`` through (IncreaseCellSizes).
        """
        rods, wall, clearance = self.rods, self.wall, self.clearance
        comp = hole_compensation(self.printer)  # the rod holes are cut this much wider (pipeline.fits)
        if variant == "six-piece":
            rod_gap, spacing = rods.rod_radius_mm + clearance + comp / 2 + channel / 2 + wall, channel + wall
        elif variant == "four-piece":
            rod_gap, spacing = rods.disc_radius_mm, channel + wall
        else:
            rod_gap, spacing = rods.disc_radius_mm, self.string_d + clearance
        spool = float(self.fixture.spool_diameter_mm) if variant == "spool" else 0.0
        args = (self.tight, self.stationary, self.tight_strands, spacing, self.carriage, rod_gap, self.certify, spool)
        units, rod_unit = self.units, self.rod_unit
        if host_labels(self.diagram):  # straight to one centre (module docstring)
            units, rod_unit = one_centre(self.tight, self.tight_strands)
        try:
            lam, strands, loose = _loose_scale(self.diagram, rods, self.frame, units, rod_unit, *args)
        except KnotError:
            if len(units) < 2 or units is not self.units:
                raise
            # Units scaled about their own centres collide: spread the centres too (one
            # centre for the whole knot); the tight spacing is still what the rods end at.
            lam, strands, loose = _loose_scale(self.diagram, rods, self.frame, *one_centre(self.tight, self.tight_strands), *args)
        plan, sections, block, count = None, (), 0.0, 0
        if variant != "spool":
            elements = vertical_elements(self.diagram, strands, loose, self.stationary, rods, channel, wall,
                                         clearance, hole_comp=comp)
            plan, sections, block, count = occlusion_for(elements, strands, variant == "six-piece")
            if not plan.feasible:
                raise KnotError(f"{count} vertical elements find no cut axis up to stretch {plan.stretch:.1f}")
            if plan.stretch > 1.0 + 1e-9:
                strands = [np.array([plan.stretch_point(p) for p in s]) for s in strands]
                stretched = {i: plan.stretch_point(p) for i, p in loose.items()}
                strands, loose = return_stationary(strands, stretched, loose, self.stationary)
                if self.certify(strands, [loose[i] for i in sorted(loose)])[1] is None:
                    raise KnotError("stretching the loose layout along the cut axis loses the knot")
        margin = (channel + 2 * wall) if variant != "spool" else rods.disc_radius_mm
        pts = np.vstack(strands + [np.array(list(loose.values()))])
        # on the grid, like every number that reaches a decision (the bed test) or a
        # writer (the note)
        size = sorted(snap(pts.max(axis=0) - pts.min(axis=0) + 2 * margin).tolist())
        bed = sorted(self.printer.bed_mm[:2])
        fits = size[0] <= bed[0] and size[1] <= bed[1]
        note = (f"λ {lam:.2f}, {size[1]:.0f} × {size[0]:.0f} mm loose"
                + (f", {count} vertical elements, axis {plan.axis_deg:.0f}°, stretch {plan.stretch:.2f}, "
                   f"block ≥ {block:.0f} mm" if plan is not None else "")
                + ("" if fits else f": larger than the {bed[1]:.0f} × {bed[0]:.0f} mm bed"))
        return LooseResult(variant, channel, lam, strands, loose, plan, sections, block, count, fits, note,
                           size[0] * size[1])


def _scaled(units, factor):
    return [UnitScaling(u.strand, u.s0, u.s1, u.centre, factor) for u in units]


def _apply_loose(units, rod_unit, tight, stationary, tight_strands, lam, homes=None, rod_gap=0.0, disc_r=0.0):
    """The loose layout at λ: strands and rods scaled per unit; then the stationary rods
    go back to where they stand in the tight layout (they stand in both), pushing the
    string with them in small steps (:func:`pipeline.geom.follow.carry_curve`), so the
    loose string keeps the class the motion will carry back to the tight one."""
    scaled = _scaled(units, lam)
    strands = []
    for k, s in enumerate(tight_strands):
        spans = [u for u in scaled if u.strand == k]
        strands.append(s + displacements(s, spans))
    ids = sorted(tight)
    out = {i: scaled[rod_unit[i]].apply(tight[i]) for i in ids}
    for i in ids:  # a doubled copy, pushed towards its pass when tight, starts nearer home
        if i not in stationary and homes is not None:
            others = [out[j] for j in ids if j != i]
            out[i] = _clear_towards(out[i], scaled[rod_unit[i]].apply(homes[i]), strands, rod_gap, others,
                                    2 * disc_r)
    if stationary and lam != 1.0:
        strands, out = return_stationary(strands, out, tight, stationary)
    return strands, out


def return_stationary(strands, positions, home, stationary):
    """Move the stationary rods from ``positions`` back to ``home``, pushing the string
    with them in :data:`CARRY_STEPS` steps (:func:`pipeline.geom.follow.carry_curve`)."""
    from pipeline.geom.follow import carry_curve

    ids = sorted(positions)
    start = np.array([positions[i] for i in ids])
    end = np.array([home[i] if i in stationary else positions[i] for i in ids])
    for n in range(CARRY_STEPS):
        a, b = start + (end - start) * n / CARRY_STEPS, start + (end - start) * (n + 1) / CARRY_STEPS
        strands = [carry_curve(s, a, b) for s in strands]
    return strands, {i: end[n] for n, i in enumerate(ids)}


def _clear_towards(p, home, strands, gap, others, spacing):
    """``p``, or the first point on the way to ``home`` that is ``gap`` clear of the
    strands; only points ``spacing`` clear of the other rods count. (Only the strands'
    segments near the way are measured: the others are farther than ``gap``.)"""
    from pipeline.geom.polyline import Segments

    segments = Segments(strands)
    near = segments.within(np.minimum(p, home), np.maximum(p, home), gap + NEAR_MARGIN_MM)

    def clear(x):
        return segments.distance(x, near) >= gap

    def free(x):
        return all(np.hypot(*(x - q)) >= spacing for q in others)

    if clear(p) or not clear(home):
        return p
    lo, hi = 0.0, 1.0
    for _ in range(30):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if clear(p + mid * (home - p)) else (mid, hi)
    q = p + hi * (home - p)
    return q if free(q) else p


def _loose_scale(diagram, rods, frame, units, rod_unit, tight, stationary, tight_strands, spacing, carriage,
                 rod_gap, certify, spool=0.0):
    """Smallest λ ≥ 1 (growth then bisection to 0.5 %) at which the loose layout
    holds every rod in its cell, keeps non-crossing strand pieces ``spacing`` apart,
    keeps moving rods' slider carriages apart, and keeps the knot."""
    moving = [i for i in sorted(tight) if i not in stationary]
    homes = {r.id: frame(diagram.cells[r.cell - 1].inscribed_centre) for r in rods.rods}

    why = {}

    def ok(lam):
        strands, loose = _apply_loose(units, rod_unit, tight, stationary, tight_strands, lam, homes, rod_gap,
                                      rods.disc_radius_mm)
        if discs_overlap(loose, rods.disc_radius_mm):
            why[lam] = "rods' discs overlap"
            return None
        if any(np.hypot(*(loose[a] - loose[b])) < carriage for n, a in enumerate(moving) for b in moving[n + 1:]):
            why[lam] = "slider carriages touch"
            return None
        if _tracks_collide(loose, tight, moving, 2 * rods.disc_radius_mm):
            why[lam] = "two rods would meet on their way to the tight layout"
            return None
        gap = _min_channel_gap(diagram, strands, spacing)
        if gap < spacing:
            why[lam] = f"strand pieces {gap:.1f} mm apart (need {spacing:.1f})"
            return None
        if not _rods_clear(strands, loose, rod_gap):
            why[lam] = f"a rod nearer the string than {rod_gap:.1f} mm"
            return None
        if spool and not _cells_pass(strands, spool / 2 + rods.disc_radius_mm - rods.rod_radius_mm, loose,
                                     rods.rod_radius_mm):
            why[lam] = f"a cell too small for the {spool:g} mm spool beside its rods"
            return None
        paths, found = certify(strands, [loose[i] for i in sorted(loose)])
        if found is None:
            why[lam] = "the taut string loses the knot"
            return None
        return strands, loose

    lam, good = 1.0, ok(1.0)
    lo = 1.0
    while good is None:
        lo, lam = lam, lam * LOOSE_GROWTH
        if lam > MAX_LOOSE_SCALE:
            first, last = why.get(1.0, "?"), why.get(lo, "?")
            raise KnotError(f"no loose layout up to {MAX_LOOSE_SCALE}×: at 1× {first}; at {lo:.2f}× {last}",
                            where="fixture.channel_mm",
                            fix="use a smaller channel_mm, thinner rods, or trace the knot with rounder cells")
        good = ok(lam)
    hi = lam
    if hi > 1.0:
        while hi / lo > 1.005:
            mid = math.sqrt(lo * hi)
            trial = ok(mid)
            if trial is None:
                lo = mid
            else:
                hi, good = mid, trial
    return hi, good[0], good[1]


def _cells_pass(strands, radius, rods, rod_radius=0.0) -> bool:
    """IncreaseCellSizes (thesis §4.3.3): every cell has room for a disc of ``radius``
    (the spool passed through it, string radius and clearance included) beside the rods
    standing in it — a re-grasp may have to pass the spool through any cell, rod or not
    (the threading plan picks the roomier side of each under-pass)."""
    import shapely

    from pipeline.geom.planar import bounded_faces, inscribed_circle

    discs = [shapely.Point(p).buffer(rod_radius, 32) for p in rods.values()]
    for face in bounded_faces(strands):
        free = face
        for d in discs:
            if free.intersects(d):
                free = free.difference(d)
        pieces = [g for g in getattr(free, "geoms", [free]) if g.geom_type == "Polygon" and not g.is_empty]
        if not pieces or max(inscribed_circle(g, 1e-3 * math.sqrt(g.area))[1] for g in pieces) < radius:
            return False
    return True


def _tracks_collide(loose, tight, moving, spacing) -> bool:
    """Do two rods moving straight and in step from loose to tight come closer than
    ``spacing``? The distance |d0 + t (d1 − d0)| is smallest at a closed-form t."""
    for n, a in enumerate(moving):
        for b in moving[n + 1:]:
            d0 = loose[a] - loose[b]
            dd = (tight[a] - tight[b]) - d0
            t = float(np.clip(-(d0 @ dd) / max(dd @ dd, 1e-12), 0.0, 1.0))
            if np.hypot(*(d0 + t * dd)) < spacing:
                return True
    return False


def discs_overlap(centres, disc_r) -> bool:
    return min_pair_distance(list(centres.values())) < 2 * disc_r


def _rods_clear(strands, centres, disc_r) -> bool:
    from pipeline.geom.polyline import Segments

    segments = Segments(strands)
    return all(segments.distance(p, segments.within(p, p, disc_r + NEAR_MARGIN_MM)) >= disc_r
               for p in centres.values())


def _min_channel_gap(diagram, strands, spacing) -> float:
    """Smallest distance between strand points that neither follow each other
    along the string nor meet at a crossing — what the channel walls must fit in."""
    from pipeline.geom.neighbours import close_pairs

    samples, owner, svals = [], [], []
    for k, s in enumerate(strands):
        cum = cumulative_length(s)
        n = max(2, int(cum[-1] / TRACE_SAMPLE_MM))
        t = np.linspace(0.0, cum[-1], n)
        pts = np.stack([np.interp(t, cum, s[:, 0]), np.interp(t, cum, s[:, 1])], axis=1)
        samples.append(pts)
        owner.append(np.full(n, k))
        svals.append(t)
    pts, owner, svals = np.vstack(samples), np.concatenate(owner), np.concatenate(svals)
    pairs = close_pairs(pts, spacing)
    if not len(pairs):
        return math.inf
    a, b = pairs[:, 0], pairs[:, 1]
    near_along = (owner[a] == owner[b]) & (np.abs(svals[a] - svals[b]) < spacing * 2.0)
    a, b = a[~near_along], b[~near_along]  # those never count: the crossing test needs only the rest
    if not len(a):
        return math.inf
    # Near a crossing the two passes must come together: exclude points within reach of
    # one (a crossing at angle θ needs spacing / sin θ of each pass, plus a margin).
    from pipeline.geom.topology import plane_crossings

    hits = plane_crossings(strands, vertex_gap=0.0, eps=1e-9).crossings
    crossings = np.array([h.point for h in hits]).reshape(-1, 2)
    reach = np.array([spacing / max(math.sin(math.radians(h.angle_deg)), 0.2) + spacing for h in hits])
    if len(crossings):
        # Which points are within reach of which crossing, once per point (not per pair
        # end: a point is in many pairs); the same distances, so the same answer.
        near = np.hypot(*(pts[:, None, :] - crossings[None]).transpose(2, 0, 1)) < reach
        at_crossing = np.any(near[a] & near[b], axis=1)
    else:
        at_crossing = np.zeros(len(a), dtype=bool)
    keep = ~at_crossing
    if not keep.any():
        return math.inf
    return float(np.min(np.hypot(*(pts[a[keep]] - pts[b[keep]]).T)))
