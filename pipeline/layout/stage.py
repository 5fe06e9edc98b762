"""Stage ``layout``: where every rod stands when the string is arranged (loose) and
when it is tight, the tracks between, and the checked tightening motion.

Thesis §4.2.1 (Fig 4.14), §4.2.2, §4.3.3 (ReduceRopeLength), §4.4; DESIGN §2 "Loose
and tight". The steps interact, so they run in one loop here:

1. **Tight.** By default the traced geometry at the rods stage's scale (the knot as
   photographed, scaled up just enough that every rod fits); with
   ``fixture.tight: reduce``, ReduceRopeLength: each moving rod slides along the line
   to its unit's centre and stops k·d + rod radius + clearance from it (k = crossings
   of that line with the drawing), backed off (bisection) until the taut string keeps
   the knot. Then the distance constraints (:mod:`pipeline.layout.constraints`).
2. **Loose** (:mod:`pipeline.layout.loose`). The tight layout scaled about one centre per
   atomic knot unit by the smallest λ ≥ 1 at which every rod stands in its cell with
   clearance and strand pieces that do not cross are a channel plus a wall apart.
   Stationary rods stand in both configurations, so they are not scaled.
3. **Occlusion removal** (:mod:`pipeline.geom.occlusion`): every vertical element
   needs its own interval on one axis; the loose layout is stretched along the axis
   when the elements do not fit. Stretching moves the loose layout only.
4. **Tracks**: one straight slot per moving rod, loose → tight, crossing no other and
   clear of every other rod; slider carriages that would touch at the tight end back
   off along their track (bisection), the rope length given up reported.
5. **Motion** (:mod:`pipeline.layout.motion`): every sampled step keeps the signed Gauss
   code and never lengthens the rope; groups, pull schedule, tension.
"""

from __future__ import annotations

import numpy as np

from pipeline.artifacts import Layout, LayoutRod
from pipeline.layout.constraints import meet_constraints
from pipeline.geom.strings import taut_strings
from pipeline.errors import KnotError
from pipeline.geom.polyline import frozen
from pipeline.geom.tautcheck import cell_test
from pipeline.layout.loose import LooseSetup, centred_on_rods, discs_overlap, rod_units, unit_scalings
from pipeline.layout.candidates import arrangement_candidates
from pipeline.layout.motion import crossing_tracks, motion_report, slot_conflicts, tracks_and_backoff


class Frame:
    """The tight frame: diagram mm → the rods stage's working frame."""

    def __init__(self, rods):
        self.c = np.asarray(rods.scale_centre)
        self.s = rods.scale

    def __call__(self, points):
        return self.c + (np.asarray(points, dtype=np.float64) - self.c) * self.s


def layout(diagram, rods, knot, material, fixture, tolerance, printer, rejected=()) -> Layout:
    """Loose and tight configurations, tracks, order, pull schedule (module docstring).

    Parameters
    ----------
    diagram : Diagram
    rods : RodSet
    knot : KnotSpec
        Its length constraints.
    material, fixture, printer : dict
    tolerance : Tolerance
    rejected : tuple of (variant, channel mm, reason)
        ``auto`` candidates a later stage (arrangement, verify) turned down: skipped here.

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
    frame = Frame(rods)
    test = cell_test(diagram, string_d)

    solved: dict = {}

    def certify(strands, centres):
        """Taut paths and their certificate; (None, None) when the solver refuses the
        configuration (a rod's disc cut by the string, overlapping discs). Both are pure
        in the curves' and centres' values, and the constraints, the loose search and the
        motion ask again for configurations they met before: each is solved once."""
        key = _configuration_key(strands, centres)
        if key not in solved:
            try:
                paths = taut_strings(strands, centres, rods.disc_radius_mm)
            except (ValueError, RuntimeError):
                paths = None
            solved[key] = (None, None) if paths is None else (paths, test(paths))
        paths, found = solved[key]
        return (None, None) if paths is None else (list(paths), found if found is None else (list(found[0]), found[1]))

    # 1. tight
    tight_strands = [np.asarray(s) for s in rods.strands]
    tight = {r.id: np.asarray(r.centre) for r in rods.rods}
    stationary = {r.id for r in rods.rods if r.stationary}
    if fixture["tight"] == "reduce":
        tight = _reduce_rope_length(diagram, rods, frame, tight, stationary, tight_strands, certify, string_d,
                                    clearance)
    tight, tight_strands, constraint_report, stacking = meet_constraints(
        knot, diagram, rods, tight, stationary, tight_strands, certify, string_d)
    _, found = certify(tight_strands, [tight[i] for i in sorted(tight)])
    if found is None:
        raise KnotError("the tight configuration does not keep the knot", where="constraints",
                        fix="relax the distance constraints or trace rounder cells")

    # 2. loose
    units = unit_scalings(diagram, rods, frame, tight_strands)
    rod_unit = rod_units(diagram, rods, units)
    units = centred_on_rods(units, rod_unit, tight)
    passive = fixture["tightening"] == "none"  # pulling the ends tightens it: no rods, no drive
    carriage = 0.0 if passive else float(fixture["slider_carriage_mm"]) + clearance
    setup = LooseSetup(diagram, rods, frame, units, rod_unit, tight, stationary, tight_strands, carriage, certify,
                   wall, clearance, string_d, printer, fixture)
    chosen, candidates, laid = None, [], []
    turned_down = {(v, float(c)): why for v, c, why in rejected}
    for variant, chan in arrangement_candidates(fixture, string_d):
        if (variant, float(chan)) in turned_down:
            candidates.append((variant, chan, None, False, turned_down[(variant, float(chan))]))
            continue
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
    # Nothing may fit one plate: then the most compact layout is kept and said so; tiling
    # the parts or one module per knot unit is the arrangement stage's call (DESIGN §5, §2).
    # A candidate whose tracks or motion fail gives way to the next.
    def finish(chosen, tight, tight_strands, candidates):
        """Tracks, motion and the Layout for one laid candidate."""
        lam, loose_strands, loose = chosen.lam, chosen.strands, chosen.loose
        plan, sections = chosen.plan, chosen.sections

        # 4. tracks, 5. motion. The string's ends leave through eyelets at the loose
        # strands' ends (to their weights) in both configurations.
        ideal = dict(tight)
        tracks, backoffs = [], []
        if not passive:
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
        shared = None if passive else _shared_sliders(tracks, loose, tight, fixture, tolerance, rods.disc_radius_mm)
        if passive:
            # No tightening fixture (§4.2: pulling the ends suffices): the rods only describe
            # the cells; there are no tracks and no rod motion to certify.
            motion, order_note = _passive_motion(loose, tight, loose_strands, tight_strands, certify), \
                "no tightening fixture: the string's ends are pulled"
        elif shared is not None:
            trial_tight, trial_tracks, groups = shared
            try:
                motion, order_note = run_motion(trial_tight)
                tight, tracks, sliders = trial_tight, trial_tracks, groups
            except KnotError:
                shared = None
        if not passive and shared is None:
            motion, order_note = run_motion(tight)
        for a, b in crossing_tracks(tracks, together=sliders):  # shallow ones that no slider shares
            raise KnotError(f"the tracks of rods {a} and {b} cross", where="fixture",
                            fix="use fixture.tight: reduce, or report this knot")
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
                      finish_t=motion.finish_of.get(i, 0.0), height_mm=float(fixture["rod_height_mm"]),
                      tilt_deg=0.0)
            for i in sorted(tight))
        return Layout(
            tight_mode=fixture["tight"], loose_scale=float(lam),
            unit_centres=tuple(tuple(map(float, u.centre)) for u in units),
            tight_strands=tuple(frozen(s) for s in tight_strands), loose_strands=tuple(frozen(s) for s in loose_strands),
            rods=layout_rods, loose_paths=motion.loose_paths, tight_paths=tuple(motion.tight_paths),
            loose_length_mm=float(sum(p.length for p in motion.loose_paths)),
            tight_length_mm=float(sum(p.length for p in motion.tight_paths)),
            pull_length_mm=float(sum(p.length for p in motion.loose_paths) - sum(p.length for p in motion.tight_paths)),
            deviation_mm=float(deviation), constraints=tuple(constraint_report), stacking=stacking,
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

    order = [chosen] if chosen is not None else sorted(laid, key=lambda r: r.area_mm2)
    tight_planned = dict(tight)
    for n, chosen in enumerate(order):
        try:
            return finish(chosen, dict(tight_planned), list(tight_strands), candidates)
        except KnotError as exc:
            if n == len(order) - 1:
                raise
            candidates = [c if (c[0], c[1]) != (chosen.variant, chosen.channel) else
                          (c[0], c[1], c[2], False, f"{c[4]}; its tracks or motion fail: {exc.what}")
                          for c in candidates]


# ----------------------------------------------------------------------- helpers


def _configuration_key(strands, centres) -> bytes:
    """The exact values of some curves and rod centres, as one hashable key (sha256 of
    their float64 bytes and shapes)."""
    import hashlib

    h = hashlib.sha256()
    for points in (*strands, centres):
        arr = np.ascontiguousarray(np.asarray(points, dtype=np.float64))
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    h.update(str(len(strands)).encode())
    return h.digest()


def _passive_motion(loose, tight, loose_strands, tight_strands, certify):
    """The loose and tight taut strings when nothing moves the rods (tightening none)."""
    from pipeline.layout.motion import Motion

    ids = sorted(loose)
    ends = [np.vstack([ls[:1], s, ls[-1:]]) for s, ls in zip(tight_strands, loose_strands)]
    lp, lok = certify(loose_strands, [loose[i] for i in ids])
    tp, tok = certify(ends, [tight[i] for i in ids])
    if lok is None or tok is None:
        raise KnotError("the loose or the tight configuration does not keep the knot", where="fixture",
                        fix="report this knot")
    la, ta = float(sum(p.length for p in lp)), float(sum(p.length for p in tp))
    return Motion(loose_paths=tuple(lp), tight_paths=tuple(tp), groups=(), group_of={}, finish_of={},
                  schedule=((0.0, la), (1.0, ta)), steps=0, tension=(), low_tension_rods=())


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
    if discs_overlap(trial, disc_r):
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
    if discs_overlap(centres, disc_r):
        return False
    try:
        return certify(strands, list(pts))[1] is not None
    except (ValueError, RuntimeError):
        return False
