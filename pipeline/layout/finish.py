"""Steps 4–5 of the layout for one laid candidate: tracks, the certified motion, and
the :class:`pipeline.artifacts.Layout` (thesis §4.2.2, §4.4; DESIGN §2).

4. **Tracks**: one straight slot per moving rod, loose → tight, crossing no other and
   clear of every other rod; slider carriages that would touch at the tight end back
   off along their track (bisection), the rope length given up reported. Rods whose
   slots would merge ride one slider.
5. **Motion** (:mod:`pipeline.layout.motion`): every sampled step keeps the signed Gauss
   code and never lengthens the rope; groups, pull schedule, tension. The motion must
   end where the design says.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.artifacts import Layout, LayoutRod
from pipeline.errors import KnotError
from pipeline.geom.polyline import frozen
from pipeline.layout.loose import discs_overlap
from pipeline.layout.motion import STEP_FRACTION, crossing_tracks, motion_report, slot_conflicts, tracks_and_backoff


@dataclass(frozen=True)
class Setting:
    """What every candidate's finish shares: the stage's inputs, the certifier
    (:func:`pipeline.layout.tight.certifier`), the tight configuration
    (:class:`pipeline.layout.tight.Tight`), the knot units and which unit each rod is
    in, and whether the fixture is passive (``tightening: none``)."""

    diagram: object
    rods: object
    material: dict
    fixture: dict
    tolerance: object
    certify: object
    tight: object
    units: list
    rod_unit: dict
    passive: bool


def finish(s: Setting, chosen, tight, tight_strands, candidates) -> Layout:
    """Tracks, motion and the Layout for one laid candidate (a
    :class:`pipeline.layout.loose.LooseResult`); ``tight`` rod id → (2,) mm.

    Raises
    ------
    KnotError
        Its tracks cross or lose the knot, or its motion fails or ends off the design.
    """
    loose_strands, loose = chosen.strands, chosen.loose
    # 4. tracks, 5. motion. The string's ends leave through eyelets at the loose
    # strands' ends (to their weights) in both configurations.
    tracks, tight, backoffs, backoff_loss = _tracks(s, loose, tight, tight_strands, loose_strands)
    motion, order_note, tight, tracks, sliders = _motion(s, loose, tight, tracks, loose_strands, tight_strands)
    tight_strands, deviation = _motion_end(s, motion, tight, tight_strands, loose_strands)
    layout_rods = tuple(
        LayoutRod(id=i, stationary=i in s.tight.stationary, loose=tuple(map(float, loose[i])),
                  tight=tuple(map(float, tight[i])), group=motion.group_of.get(i, -1),
                  finish_t=motion.finish_of.get(i, 0.0), height_mm=float(s.fixture.rod_height_mm),
                  tilt_deg=0.0)
        for i in sorted(tight))
    plan = chosen.plan
    return Layout(
        tight_mode=s.fixture.tight, loose_scale=float(chosen.lam),
        unit_centres=tuple(tuple(map(float, u.centre)) for u in s.units),
        tight_strands=tuple(frozen(x) for x in tight_strands), loose_strands=tuple(frozen(x) for x in loose_strands),
        rods=layout_rods, loose_paths=motion.loose_paths, tight_paths=tuple(motion.tight_paths),
        loose_length_mm=float(sum(p.length for p in motion.loose_paths)),
        tight_length_mm=float(sum(p.length for p in motion.tight_paths)),
        pull_length_mm=float(sum(p.length for p in motion.loose_paths) - sum(p.length for p in motion.tight_paths)),
        deviation_mm=float(deviation), constraints=tuple(s.tight.constraints), stacking=s.tight.stacking,
        variant=chosen.variant, channel_mm=float(chosen.channel), fits_bed=bool(chosen.fits),
        vertical_sections=tuple(chosen.sections), occlusion=plan,
        occlusion_elements=chosen.elements, forced_block_length_mm=float(chosen.block_mm),
        candidates=tuple(candidates),
        tracks=tuple(tracks), backoffs=tuple(backoffs), backoff_loss_mm=backoff_loss,
        slot_conflicts=tuple(c for c in slot_conflicts(tracks, s.fixture, s.tolerance)
                             if not any(c[0] in g and c[1] in g for g in sliders)),
        shared_sliders=tuple(tuple(g) for g in sliders), groups=motion.groups, order_note=order_note,
        schedule=motion.schedule,
        steps=motion.steps, tension=motion.tension, low_tension_rods=motion.low_tension_rods)


def _tracks(s, loose, tight, tight_strands, loose_strands):
    """(tracks, tight, backoffs, rope length the backed-off rods give up, mm)."""
    ideal = dict(tight)
    tracks, backoffs = [], []
    if not s.passive:
        tracks, tight, backoffs = tracks_and_backoff(loose, tight, s.tight.stationary, s.rods, s.fixture, s.tolerance)
    backoff_loss = 0.0
    if backoffs:  # the rope length the backed-off rods give up, all together
        ends = [np.vstack([ls[:1], x, ls[-1:]]) for x, ls in zip(tight_strands, loose_strands)]
        got = s.certify(ends, [tight[i] for i in sorted(tight)])[0]
        want = s.certify(ends, [ideal[i] for i in sorted(ideal)])[0]
        if got is None or want is None:
            raise KnotError("backing off the slider carriages loses the knot", where="fixture.slider_carriage_mm",
                            fix="use smaller carriages or thinner rods")
        backoff_loss = float(sum(p.length for p in got) - sum(p.length for p in want))
    return tracks, tight, backoffs, backoff_loss


def _run_motion(s, loose, tight_now, loose_strands):
    """The certified motion to ``tight_now`` and how its order was chosen."""
    rod_unit = s.rod_unit
    try:
        m = motion_report(s.diagram, s.rods, loose, tight_now, s.tight.stationary, loose_strands, s.certify,
                          s.material, s.fixture, rod_unit)
        return m, "by knot unit, deepest first" if len(set(rod_unit.values())) > 1 else "one group"
    except KnotError as exc:
        if len(set(rod_unit.values())) < 2:
            raise
        # The ordered motion fails (rods meet, or the string loses the knot): all rods
        # finish together instead, and the layout says why.
        m = motion_report(s.diagram, s.rods, loose, tight_now, s.tight.stationary, loose_strands, s.certify,
                          s.material, s.fixture, {i: 0 for i in rod_unit})
        return m, f"one group: the ordered motion failed ({exc.what})"


def _motion(s, loose, tight, tracks, loose_strands, tight_strands):
    """(motion, order note, tight, tracks, shared sliders): shared sliders first where
    they leave fewer slot conflicts and their motion holds."""
    sliders = ()
    shared = None if s.passive else _shared_sliders(tracks, loose, tight, s.fixture, s.tolerance,
                                                    s.rods.disc_radius_mm)
    if s.passive:
        # No tightening fixture (§4.2: pulling the ends suffices): the rods only describe
        # the cells; there are no tracks and no rod motion to certify.
        motion, order_note = _passive_motion(loose, tight, loose_strands, tight_strands, s.certify), \
            "no tightening fixture: the string's ends are pulled"
    elif shared is not None and not _shift_keeps_design(s, tight, shared[0], tight_strands, loose_strands):
        shared = None
    elif shared is not None:
        trial_tight, trial_tracks, groups = shared
        try:
            motion, order_note = _run_motion(s, loose, trial_tight, loose_strands)
            # a slider shared by rods moves them by their mean displacement, off their own
            # tight positions: the string must still end where the design says (the Ruyi's
            # shared rods left it wrapped round three rods, 0.6 m of rope too long)
            _end_as_designed(s, motion, trial_tight, tight_strands, loose_strands)
            tight, tracks, sliders = trial_tight, trial_tracks, groups
        except KnotError:
            shared = None
    if not s.passive and shared is None:
        motion, order_note = _run_motion(s, loose, tight, loose_strands)
    for a, b in crossing_tracks(tracks, together=sliders):  # shallow ones that no slider shares
        raise KnotError(f"the tracks of rods {a} and {b} cross", where="fixture",
                        fix="use fixture.tight: reduce, or report this knot")
    return motion, order_note, tight, tracks, sliders


def _end_as_designed(s, motion, tight, tight_strands, loose_strands):
    """(the tight strands with the eyelet ends, their taut solve or None); raises
    KnotError when the motion ends in another configuration than that solve."""
    tight_strands = _with_eyelets(tight_strands, loose_strands)
    direct, _ = s.certify(tight_strands, [tight[i] for i in sorted(tight)])
    # The trace stops being a valid string shape for the tight rods when shared sliders
    # moved them off it, and then the motion's own (certified) end is the design.
    for got, want in zip(motion.tight_paths, direct or ()):
        if not _same_length(got, want):
            raise KnotError(f"the tightening motion ends in a different configuration than designed "
                            f"({got.length:.1f} mm of rope instead of {want.length:.1f} mm)", where="fixture",
                            fix="report this knot; try fixture.tight: reduce")
    return tight_strands, direct


def _motion_end(s, motion, tight, tight_strands, loose_strands):
    """The tight strands (with the eyelet ends) and their Hausdorff distance (mm) from
    the motion's end; the motion must end where the design says."""
    tight_strands, direct = _end_as_designed(s, motion, tight, tight_strands, loose_strands)
    deviation = _hausdorff([p.sample(1.0) for p in motion.tight_paths], tight_strands)
    if direct is None:  # the string shape for the tight rods is where the motion left it
        tight_strands = [p.sample(0.5) for p in motion.tight_paths]
    return tight_strands, deviation


def _passive_motion(loose, tight, loose_strands, tight_strands, certify):
    """The loose and tight taut strings when nothing moves the rods (tightening none)."""
    from pipeline.layout.motion import Motion

    ids = sorted(loose)
    ends = _with_eyelets(tight_strands, loose_strands)
    lp, lok = certify(loose_strands, [loose[i] for i in ids])
    tp, tok = certify(ends, [tight[i] for i in ids])
    if lok is None or tok is None:
        raise KnotError("the loose or the tight configuration does not keep the knot", where="fixture",
                        fix="report this knot")
    la, ta = float(sum(p.length for p in lp)), float(sum(p.length for p in tp))
    return Motion(loose_paths=tuple(lp), tight_paths=tuple(tp), groups=(), group_of={}, finish_of={},
                  schedule=((0.0, la), (1.0, ta)), steps=0, tension=(), low_tension_rods=())


def _shift_keeps_design(s, tight, trial, tight_strands, loose_strands) -> bool:
    """Whether the tight string, carried as the shared sliders shift their rods from
    ``tight`` to ``trial`` (steps of a quarter disc radius, each re-tautened as the motion's
    are, :func:`pipeline.geom.follow.carry_curve`), ends as long as the design's string
    solved at ``trial`` (:func:`_end_as_designed`'s test). When it does not, the string
    wraps the shifted rods otherwise than the design, as the whole motion to ``trial`` then
    leaves it too, and following that is spared (the Ruyi's: 26 s, then refused)."""
    import math

    from pipeline.geom.follow import carried_paths
    from pipeline.geom.taut.strings import taut_strings

    ids = sorted(tight)
    ends = _with_eyelets(tight_strands, loose_strands)
    paths, found = s.certify(ends, [tight[i] for i in ids])
    direct, _ = s.certify(ends, [trial[i] for i in ids])
    if found is None or direct is None:
        return True  # no design to compare with: the motion's own end decides
    r = s.rods.disc_radius_mm
    longest = max(float(np.hypot(*(trial[i] - tight[i]))) for i in ids)
    steps = max(1, int(math.ceil(longest / (STEP_FRACTION * r))))
    before = [tight[i] for i in ids]
    for n in range(1, steps + 1):
        after = [tight[i] + n / steps * (trial[i] - tight[i]) for i in ids]
        try:
            paths = taut_strings(carried_paths(paths, before, after, r), after, r, warm=paths)
        except (ValueError, RuntimeError):
            return False
        before = after
    return all(_same_length(a, b) for a, b in zip(paths, direct))


def _with_eyelets(strands, loose_strands) -> list:
    """The tight ``strands`` with the loose strands' two ends, where the string runs through
    its eyelets to the weights."""
    return [np.vstack([ls[:1], x, ls[-1:]]) for x, ls in zip(strands, loose_strands)]


def _same_length(got, want) -> bool:
    """Whether taut path ``got`` is as long as ``want``, to 1e-6 relative (1e-6 mm below 1 mm)."""
    return abs(got.length - want.length) <= 1e-6 * max(1.0, want.length)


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
    from pipeline.geom.neighbours import directed_hausdorff
    from pipeline.geom.polyline import resample

    a = np.vstack([resample(c, 1.0) for c in curves_a])
    b = np.vstack([resample(c, 1.0) for c in curves_b])
    return max(directed_hausdorff(a, b), directed_hausdorff(b, a))
