"""Stage ``layout``: where every rod stands when the string is arranged (loose) and
when it is tight, the tracks between, and the checked tightening motion.

Thesis §4.2.1 (Fig 4.14), §4.2.2, §4.3.3 (ReduceRopeLength), §4.4; DESIGN §2 "Loose
and tight". The steps interact, so they run in one loop here:

1. **Tight.** By default the traced geometry at the rods stage's scale (the knot as
   photographed, scaled up just enough that every rod fits); with
   ``fixture.tight: reduce``, ReduceRopeLength: each moving rod slides along the line
   to its unit's centre and stops k·d + rod radius + clearance from it (k = crossings
   of that line with the drawing), backed off (bisection) until the taut string keeps
   the knot. Then the distance constraints (:mod:`pipeline.constraints`).
2. **Loose.** The tight layout scaled about one centre per atomic knot unit by the
   smallest λ ≥ 1 at which every rod stands in its cell with clearance and strand
   pieces that do not cross are a channel plus a wall apart. Stationary rods stand in
   both configurations, so they are not scaled.
3. **Occlusion removal** (:mod:`pipeline.geom.occlusion`): every vertical element
   needs its own interval on one axis; the loose layout is stretched along the axis
   when the elements do not fit. Stretching moves the loose layout only.
4. **Tracks**: one straight slot per moving rod, loose → tight, crossing no other and
   clear of every other rod; slider carriages that would touch at the tight end back
   off along their track (bisection), the rope length given up reported.
5. **Motion** (:mod:`pipeline.tightening`): every sampled step keeps the signed Gauss
   code and never lengthens the rope; groups, pull schedule, tension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.artifacts import Layout, LayoutRod
from pipeline.constraints import meet_constraints
from pipeline.curve import taut_strings
from pipeline.errors import KnotError
from pipeline.geom.deform import UnitScaling, displacements
from pipeline.geom.planar import min_pair_distance
from pipeline.geom.polyline import cumulative_length, frozen
from pipeline.geom.tautcheck import certified_curves
from pipeline.occlusion_plan import arrangement_candidates, occlusion_for, vertical_elements
from pipeline.tightening import motion_report, slot_conflicts, tracks_and_backoff

LOOSE_GROWTH = 1.04  # λ search: geometric growth, then bisection
MAX_LOOSE_SCALE = 6.0
CARRY_STEPS = 8
UNIT_REACH = 0.3  # share of each neighbouring bridge that scales with a knot unit  # stationary rods return to their place in this many pushes of the string
TRACE_SAMPLE_MM = 1.0


class Frame:
    """The tight frame: diagram mm → the rods stage's working frame."""

    def __init__(self, rods):
        self.c = np.asarray(rods.scale_centre)
        self.s = rods.scale

    def __call__(self, points):
        return self.c + (np.asarray(points, dtype=np.float64) - self.c) * self.s


def layout(diagram, rods, knot, material, fixture, tolerance, printer) -> Layout:
    """Loose and tight configurations, tracks, order, pull schedule (module docstring).

    Parameters
    ----------
    diagram : Diagram
    rods : RodSet
    knot : KnotSpec
        Its length constraints.
    material, fixture, printer : dict
    tolerance : Tolerance

    Returns
    -------
    Layout

    Raises
    ------
    KnotError
        An unreachable constraint, or no loose layout within the print bed.
    """
    string_d = material["string_diameter_mm"]
    wall, clearance = tolerance.min_wall_mm, tolerance.clearance_mm
    channel = fixture["channel_mm"]
    frame = Frame(rods)
    reference = diagram.signed_code()
    expected_cells = len(diagram.crossings) - len(diagram.strands) + 1
    min_area = string_d ** 2

    def certify(strands, centres):
        """Taut paths and their certificate; (None, None) when the solver refuses the
        configuration (a rod's disc cut by the string, overlapping discs)."""
        try:
            paths = taut_strings(strands, centres, rods.disc_radius_mm)
        except (ValueError, RuntimeError):
            return None, None
        return paths, certified_curves(paths, reference, expected_cells, min_area)

    # 1. tight
    tight_strands = [np.asarray(s) for s in rods.strands]
    tight = {r.id: np.asarray(r.centre) for r in rods.rods}
    stationary = {r.id for r in rods.rods if r.stationary}
    if fixture.get("tight", "traced") == "reduce":
        tight = _reduce_rope_length(diagram, rods, frame, tight, stationary, tight_strands, certify, string_d,
                                    clearance)
    tight, tight_strands, constraint_report = meet_constraints(
        knot, diagram, rods, tight, stationary, tight_strands, certify)
    tight_paths, found = certify(tight_strands, [tight[i] for i in sorted(tight)])
    if found is None:
        raise KnotError("the tight configuration does not keep the knot", where="constraints",
                        fix="relax the distance constraints or trace rounder cells")

    # 2. loose
    units = _unit_scalings(diagram, rods, frame, tight_strands)
    rod_unit = _rod_units(diagram, rods, units)
    units = _centred_on_rods(units, rod_unit, tight)
    carriage = float(fixture.get("slider_carriage_mm", 2.0 * fixture["rod_diameter_mm"])) + clearance
    setup = _Setup(diagram, rods, frame, units, rod_unit, tight, stationary, tight_strands, carriage, certify,
                   wall, clearance, string_d, printer, fixture)
    chosen, candidates, laid = None, [], []
    for variant, chan in arrangement_candidates(fixture, string_d):
        if chosen is not None:
            candidates.append((variant, chan, None, None, "not needed: an earlier candidate fits"))
            continue
        try:
            result = setup.loose_for(variant, chan)
        except KnotError as exc:
            candidates.append((variant, chan, None, False, exc.what))
            continue
        candidates.append((variant, chan, result.block_mm, result.fits, result.note))
        laid.append(result)
        if result.fits:
            chosen = result
    if chosen is None and not laid:
        raise KnotError("no arrangement variant works for this knot: " + "; ".join(
            f"{v} {c:g} mm: {note}" for v, c, _, _, note in candidates), where="fixture.arrangement",
            fix="use thinner rods, a smaller channel_mm, or trace the knot with rounder cells")
    if chosen is None:
        # Nothing fits one plate: keep the most compact layout and say so; tiling the parts
        # or one module per knot unit is the arrangement stage's call (DESIGN §5, §2).
        chosen = min(laid, key=lambda r: r.area_mm2)
    lam, loose_strands, loose = chosen.lam, chosen.strands, chosen.loose
    plan, sections = chosen.plan, chosen.sections
    loose_paths, _ = certify(loose_strands, [loose[i] for i in sorted(loose)])

    # 4. tracks, 5. motion. The string's ends leave through eyelets at the loose
    # strands' ends (to their weights) in both configurations.
    ideal = dict(tight)
    tracks, tight, backoffs = tracks_and_backoff(loose, tight, stationary, rods, fixture, tolerance)
    backoff_loss = 0.0
    if backoffs:  # the rope length the backed-off rods give up, all together
        ends = [np.vstack([ls[:1], s, ls[-1:]]) for s, ls in zip(tight_strands, loose_strands)]
        got, want = certify(ends, [tight[i] for i in sorted(tight)])[0], certify(ends, [ideal[i] for i in sorted(ideal)])[0]
        if got is None or want is None:
            raise KnotError("backing off the slider carriages loses the knot", where="fixture.slider_carriage_mm",
                            fix="use smaller carriages or thinner rods")
        backoff_loss = float(sum(p.length for p in got) - sum(p.length for p in want))
    def run_motion(tight_now):
        try:
            m = motion_report(diagram, rods, loose, tight_now, stationary, loose_strands, certify, material, fixture,
                              rod_unit)
            return m, "by knot unit, deepest first" if len(set(rod_unit.values())) > 1 else "one group"
        except KnotError as exc:
            if len(set(rod_unit.values())) < 2:
                raise
            # The ordered motion fails (rods meet, or the string loses the knot): all rods
            # finish together instead, and the layout says why.
            m = motion_report(diagram, rods, loose, tight_now, stationary, loose_strands, certify, material,
                              fixture, {i: 0 for i in rod_unit})
            return m, f"one group: the ordered motion failed ({exc.what})"

    sliders = ()
    shared = _shared_sliders(tracks, loose, tight, fixture, tolerance, rods.disc_radius_mm)
    if shared is not None:
        trial_tight, trial_tracks, groups = shared
        try:
            motion, order_note = run_motion(trial_tight)
            tight, tracks, sliders = trial_tight, trial_tracks, groups
        except KnotError:
            shared = None
    if shared is None:
        motion, order_note = run_motion(tight)
    tight_strands = [np.vstack([loose_s[:1], s, loose_s[-1:]]) for s, loose_s in zip(tight_strands, loose_strands)]
    direct, _ = certify(tight_strands, [tight[i] for i in sorted(tight)])
    # The motion must end where the design says; the trace stops being a valid string
    # shape for the tight rods when shared sliders moved them off it, and then the
    # motion's own (certified) end is the design.
    for got, want in zip(motion.tight_paths, direct or ()):
        if abs(got.length - want.length) > 1e-6 * max(1.0, want.length):
            raise KnotError(f"the tightening motion ends in a different configuration than designed "
                            f"({got.length:.1f} mm of rope instead of {want.length:.1f} mm)", where="fixture",
                            fix="report this knot; try fixture.tight: reduce")
    deviation = _hausdorff([p.sample(1.0) for p in motion.tight_paths], tight_strands)
    if direct is None:  # the string shape for the tight rods is where the motion left it
        tight_strands = [p.sample(0.5) for p in motion.tight_paths]
    layout_rods = tuple(
        LayoutRod(id=i, stationary=i in stationary, loose=tuple(map(float, loose[i])),
                  tight=tuple(map(float, tight[i])), group=motion.group_of.get(i, -1),
                  finish_t=motion.finish_of.get(i, 0.0), height_mm=float(fixture.get("rod_height_mm", 60.0)),
                  tilt_deg=0.0)
        for i in sorted(tight))
    return Layout(
        tight_mode=fixture.get("tight", "traced"), loose_scale=float(lam),
        unit_centres=tuple(tuple(map(float, u.centre)) for u in units),
        tight_strands=tuple(frozen(s) for s in tight_strands), loose_strands=tuple(frozen(s) for s in loose_strands),
        rods=layout_rods, loose_paths=tuple(loose_paths), tight_paths=tuple(motion.tight_paths),
        loose_length_mm=float(sum(p.length for p in loose_paths)),
        tight_length_mm=float(sum(p.length for p in motion.tight_paths)),
        pull_length_mm=float(sum(p.length for p in loose_paths) - sum(p.length for p in motion.tight_paths)),
        deviation_mm=float(deviation), constraints=tuple(constraint_report),
        arrangement=chosen.variant, channel_mm=float(chosen.channel), fits_bed=bool(chosen.fits),
        vertical_sections=tuple(sections), occlusion=plan.to_dict() if plan is not None else {},
        occlusion_elements=chosen.elements, forced_block_length_mm=float(chosen.block_mm),
        candidates=tuple(candidates),
        tracks=tuple(tracks), backoffs=tuple(backoffs), backoff_loss_mm=backoff_loss,
        slot_conflicts=tuple(c for c in slot_conflicts(tracks, fixture, tolerance)
                             if not any(c[0] in g and c[1] in g for g in sliders)),
        shared_sliders=tuple(tuple(g) for g in sliders), groups=motion.groups, order_note=order_note,
        schedule=motion.schedule,
        steps=motion.steps, tension=motion.tension, low_tension_rods=motion.low_tension_rods)


# ----------------------------------------------------------------------- helpers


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


class _Setup:
    """Everything the loose layout of one candidate variant needs."""

    def __init__(self, diagram, rods, frame, units, rod_unit, tight, stationary, tight_strands, carriage, certify,
                 wall, clearance, string_d, printer, fixture):
        self.__dict__.update(locals())
        del self.__dict__["self"]

    def loose_for(self, variant: str, channel: float) -> LooseResult:
        """The loose layout for one candidate: λ, occlusion removal, bed check.

        Six-piece: rods stand through the block, so each keeps a wall between its hole
        and the channel. Spool: no channel; the string must only clear the rods, and the
        cells must let a spool of ``fixture.spool_diameter_mm`` through (IncreaseCellSizes).
        """
        rods, wall, clearance = self.rods, self.wall, self.clearance
        if variant == "six-piece":
            rod_gap, spacing = rods.rod_radius_mm + channel / 2 + wall, channel + wall
        elif variant == "four-piece":
            rod_gap, spacing = rods.disc_radius_mm, channel + wall
        else:
            rod_gap, spacing = rods.disc_radius_mm, self.string_d + clearance
        spool = float(self.fixture.get("spool_diameter_mm", 20.0)) if variant == "spool" else 0.0
        args = (self.tight, self.stationary, self.tight_strands, spacing, self.carriage, rod_gap, self.certify, spool)
        try:
            lam, strands, loose = _loose_scale(self.diagram, rods, self.frame, self.units, self.rod_unit, *args)
        except KnotError:
            if len(self.units) < 2:
                raise
            # Units scaled about their own centres collide: spread the centres too (one
            # centre for the whole knot); the tight spacing is still what the rods end at.
            centre = tuple(np.mean([self.tight[i] for i in self.tight], axis=0))
            whole = [UnitScaling(k, -1.0, 1e9, centre, 1.0) for k in range(len(self.tight_strands))]
            lam, strands, loose = _loose_scale(self.diagram, rods, self.frame, whole,
                                               {i: 0 for i in self.tight}, *args)
        plan, sections, block, count = None, (), 0.0, 0
        if variant != "spool":
            elements = vertical_elements(self.diagram, strands, loose, self.stationary, rods, channel, wall,
                                         clearance)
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
        size = sorted((pts.max(axis=0) - pts.min(axis=0) + 2 * margin).tolist())
        bed = sorted(self.printer["bed_mm"][:2])
        fits = size[0] <= bed[0] and size[1] <= bed[1]
        note = (f"λ {lam:.2f}, {size[1]:.0f} × {size[0]:.0f} mm loose"
                + (f", {count} vertical elements, axis {plan.axis_deg:.0f}°, stretch {plan.stretch:.2f}, "
                   f"block ≥ {block:.0f} mm" if plan is not None else "")
                + ("" if fits else f": larger than the {bed[1]:.0f} × {bed[0]:.0f} mm bed"))
        return LooseResult(variant, channel, lam, strands, loose, plan, sections, block, count, fits, note,
                           size[0] * size[1])


def _shared_sliders(tracks, loose, tight, fixture, tolerance, disc_r):
    """Rods whose slots would merge ride one slider: each group moves by its mean
    displacement, so its tracks are parallel and one carriage carries them all.
    Returns (tight, tracks, groups) when that leaves fewer conflicts, else None."""
    conflicts = slot_conflicts(tracks, fixture, tolerance)
    if not conflicts:
        return None
    parent = {}

    def find(x):
        parent.setdefault(x, x)
        while parent[x] != x:
            x = parent[x]
        return x

    for a, b, _ in conflicts:
        parent[find(a)] = find(b)
    groups = {}
    for i in sorted(parent):
        groups.setdefault(find(i), []).append(i)
    groups = [g for _, g in sorted(groups.items(), key=lambda kv: kv[1])]
    trial = dict(tight)
    for g in groups:
        shift = np.mean([tight[i] - loose[i] for i in g], axis=0)
        for i in g:
            trial[i] = loose[i] + shift
    if _discs_overlap(trial, disc_r):
        return None
    new_tracks = [(i, a, tuple(map(float, trial[i]))) for i, a, _ in tracks]
    left = [c for c in slot_conflicts(new_tracks, fixture, tolerance)
            if not any(c[0] in g and c[1] in g for g in groups)]
    return (trial, new_tracks, groups) if len(left) < len(conflicts) else None


def _hausdorff(curves_a, curves_b) -> float:
    """Symmetric Hausdorff distance (mm) between two sets of curves, both sampled ≤ 1 mm."""
    from scipy.spatial.distance import directed_hausdorff

    from pipeline.geom.polyline import resample

    a = np.vstack([resample(c, 1.0) for c in curves_a])
    b = np.vstack([resample(c, 1.0) for c in curves_b])
    return max(directed_hausdorff(a, b)[0], directed_hausdorff(b, a)[0])


def _unit_scalings(diagram, rods, frame, tight_strands):
    """One scaling centre per atomic knot unit (factor set later); one for the whole
    knot when it has fewer than two atomic units."""
    atomic = [u for u in diagram.units if u.atomic]
    if len(atomic) < 2:
        centre = frame(np.mean([c.position for c in diagram.crossings], axis=0))
        return [UnitScaling(k, -1.0, float(cumulative_length(s)[-1]) + 1.0, tuple(centre), 1.0)
                for k, s in enumerate(tight_strands)]
    out = []
    for u in atomic:
        labels = set(u.labels)
        centre = frame(np.mean([c.position for c in diagram.crossings if c.label in labels], axis=0))
        strand = diagram.strands[u.strand]
        # The tight strand may have been stretched along bridges: place the unit by
        # the fraction of the strand's length at which it lies on the trace.
        length = float(cumulative_length(tight_strands[u.strand])[-1])
        s0 = strand.visit_s[u.first] / strand.length_mm * length
        s1 = strand.visit_s[u.last] / strand.length_mm * length
        out.append(UnitScaling(u.strand, s0, s1, tuple(centre), 1.0))
    # A unit's span reaches a share of the way along the bridges beside it, so the string
    # leaving a unit scales with the unit's rods; the middle of a bridge interpolates.
    widened = []
    for n, u in enumerate(out):
        before = out[n - 1].s1 if n and out[n - 1].strand == u.strand else None
        after = out[n + 1].s0 if n + 1 < len(out) and out[n + 1].strand == u.strand else None
        s0 = u.s0 - UNIT_REACH * (u.s0 - before) if before is not None else -1.0
        s1 = u.s1 + UNIT_REACH * (after - u.s1) if after is not None else u.s1 + 1e6
        widened.append(UnitScaling(u.strand, s0, s1, u.centre, u.factor))
    return widened


def _centred_on_rods(units, rod_unit, tight):
    """Compound knots: each unit scales about the centroid of its rods' tight positions
    (which the constraints may have moved with the unit)."""
    if len(units) < 2:
        return units
    out = []
    for n, u in enumerate(units):
        pts = [tight[i] for i, m in rod_unit.items() if m == n]
        centre = tuple(np.mean(pts, axis=0)) if pts else u.centre
        out.append(UnitScaling(u.strand, u.s0, u.s1, centre, u.factor))
    return out


def _rod_units(diagram, rods, units) -> dict:
    """rod id → index into ``units`` (the unit holding all its cell's crossings)."""
    atomic = [u for u in diagram.units if u.atomic]
    if len(units) == 1 or len(atomic) < 2:
        return {r.id: 0 for r in rods.rods}
    out = {}
    for r in rods.rods:
        cell = diagram.cells[r.cell - 1]
        for n, u in enumerate(atomic):
            if set(cell.crossings) <= set(u.labels):
                out[r.id] = n
                break
        else:
            out[r.id] = 0
    return out


def _scaled(units, factor):
    return [UnitScaling(u.strand, u.s0, u.s1, u.centre, factor) for u in units]


def _apply_loose(units, rod_unit, tight, stationary, tight_strands, lam, homes=None, rod_gap=0.0, disc_r=0.0):
    """The loose layout at λ: strands and rods scaled per unit; then the stationary rods
    go back to where they stand in the tight layout (they stand in both), pushing the
    string with them in small steps (:func:`pipeline.tightening.carry_curve`), so the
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
    with them in :data:`CARRY_STEPS` steps (:func:`pipeline.tightening.carry_curve`)."""
    from pipeline.tightening import carry_curve

    ids = sorted(positions)
    start = np.array([positions[i] for i in ids])
    end = np.array([home[i] if i in stationary else positions[i] for i in ids])
    for n in range(CARRY_STEPS):
        a, b = start + (end - start) * n / CARRY_STEPS, start + (end - start) * (n + 1) / CARRY_STEPS
        strands = [_keep_ends(carry_curve(s, a, b), s) for s in strands]
    return strands, {i: end[n] for n, i in enumerate(ids)}


def _clear_towards(p, home, strands, gap, others, spacing):
    """``p``, or the first point on the way to ``home`` that is ``gap`` clear of the
    strands; only points ``spacing`` clear of the other rods count."""
    from pipeline.geom.polyline import polyline_distance

    def clear(x):
        return min(polyline_distance(s, x) for s in strands) >= gap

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


def _keep_ends(new, old):
    new[0], new[-1] = old[0], old[-1]
    return new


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
        if _discs_overlap(loose, rods.disc_radius_mm):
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
        if spool and not _cells_pass(strands, spool / 2 + rods.disc_radius_mm - rods.rod_radius_mm, loose):
            why[lam] = f"a cell without a rod too small for the {spool:g} mm spool"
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


def _cells_pass(strands, radius, rods) -> bool:
    """IncreaseCellSizes (thesis §4.3.3), simplified: every cell without a rod has room
    for a disc of ``radius`` (the spool passed through it, string radius and clearance
    included); a cell with a rod is held open by the rod and is threaded around it."""
    import shapely

    from pipeline.geom.planar import bounded_faces, inscribed_circle

    points = [shapely.Point(p) for p in rods.values()]
    for face in bounded_faces(strands):
        if any(face.contains(p) for p in points):
            continue
        if inscribed_circle(face, 1e-3 * math.sqrt(face.area))[1] < radius:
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


def _discs_overlap(centres, disc_r) -> bool:
    return min_pair_distance(list(centres.values())) < 2 * disc_r


def _rods_clear(strands, centres, disc_r) -> bool:
    from pipeline.geom.polyline import polyline_distance

    return all(polyline_distance(s, p) >= disc_r for p in centres.values() for s in strands)


def _min_channel_gap(diagram, strands, spacing) -> float:
    """Smallest distance between strand points that neither follow each other
    along the string nor meet at a crossing — what the channel walls must fit in."""
    from scipy.spatial import cKDTree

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
    pairs = cKDTree(pts).query_pairs(spacing, output_type="ndarray")
    if not len(pairs):
        return math.inf
    a, b = pairs[:, 0], pairs[:, 1]
    near_along = (owner[a] == owner[b]) & (np.abs(svals[a] - svals[b]) < spacing * 2.0)
    # Near a crossing the two passes must come together: exclude points within reach of
    # one (a crossing at angle θ needs spacing / sin θ of each pass, plus a margin).
    from pipeline.geom.topology import plane_crossings

    hits = plane_crossings(strands, vertex_gap=0.0, eps=1e-9).crossings
    crossings = np.array([h.point for h in hits]).reshape(-1, 2)
    reach = np.array([spacing / max(math.sin(math.radians(h.angle_deg)), 0.2) + spacing for h in hits])
    if len(crossings):
        da = np.hypot(*(pts[a][:, None, :] - crossings[None]).transpose(2, 0, 1))
        db = np.hypot(*(pts[b][:, None, :] - crossings[None]).transpose(2, 0, 1))
        at_crossing = np.any((da < reach) & (db < reach), axis=1)
    else:
        at_crossing = np.zeros(len(a), dtype=bool)
    keep = ~near_along & ~at_crossing
    if not keep.any():
        return math.inf
    return float(np.min(np.hypot(*(pts[a[keep]] - pts[b[keep]]).T)))


def _reduce_rope_length(diagram, rods, frame, tight, stationary, strands, certify, string_d, clearance):
    """ReduceRopeLength (thesis §4.3.3): moving rods slide towards their unit's centre.

    The segment runs from each rod to the centre c; a rod stops at distance
    k·string_d + rod radius + clearance from c, k = crossings of the segment with
    the drawing (the thesis' formula omits the rod radius). If the taut string then
    loses the knot, all moves are scaled back by bisection.
    """
    import shapely

    centre = frame(np.mean([c.position for c in diagram.crossings], axis=0))
    drawing = shapely.MultiLineString([np.asarray(s) for s in strands])
    goal = {}
    for i, p in tight.items():
        if i in stationary:
            goal[i] = p
            continue
        seg = shapely.LineString([p, centre])
        hit = seg.intersection(drawing)
        k = len(shapely.get_parts(hit)) if not hit.is_empty else 0
        stop = k * string_d + rods.rod_radius_mm + clearance
        d = float(np.hypot(*(p - centre)))
        goal[i] = p if d <= stop else centre + (p - centre) * (stop / d)

    def at(f):
        return {i: tight[i] + f * (goal[i] - tight[i]) for i in tight}

    lo, hi = 0.0, 1.0
    if _valid(at(1.0), rods.disc_radius_mm, strands, certify):
        return at(1.0)
    for _ in range(20):
        mid = (lo + hi) / 2
        if _valid(at(mid), rods.disc_radius_mm, strands, certify):
            lo = mid
        else:
            hi = mid
    return at(lo)


def _valid(centres, disc_r, strands, certify) -> bool:
    pts = np.array([centres[i] for i in sorted(centres)])
    if _discs_overlap(centres, disc_r):
        return False
    try:
        return certify(strands, list(pts))[1] is not None
    except (ValueError, RuntimeError):
        return False
