"""Tracks, tightening order, the sampled motion, the pull schedule and tension
(thesis §4.2.2, §4.3.2, §4.4).

Motion: every moving rod runs along its straight track, rod i of group g at
u_i(t) = min(1, t / t_g) of the way (groups that finish early then hold still).
The taut string is followed step by step (:func:`pipeline.geom.follow.follow_motion`:
each step re-tautens the previous step's curve among the moved rods, so it follows
the string's real homotopy class) with steps small enough that no rod moves more
than a quarter of a disc radius. Every step must keep the signed Gauss code and cells
(the certificate) and must not lengthen the rope: the thesis' failures in §4.3.2
were strings gone slack.

Tension (capstan, §4.4): walking in from a pulled end, a contact wrapped by φ
leaves T2 = T1·exp(−μφ) (the slip angle is ln(T1/T2)/μ; the thesis' eq. 4.11
has the sign flipped). Each contact sees the larger of the two ends' values;
contacts below ``fixture.min_tension_ratio`` of the end tension get a powered rod.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.compound import host_labels
from pipeline.errors import KnotError
from pipeline.geom.follow import follow_motion
from pipeline.geom.taut.certify import cell_test

STEP_FRACTION = 0.25  # of the disc radius, the largest rod move per step
MIN_STEPS = 24
DEPTH_TIE_MM = 20.0  # units whose distance from the open ends differs less than this lock together


def tracks_and_backoff(loose, tight, stationary, rods, fixture, tolerance):
    """Straight tracks loose → tight; carriages that touch at the tight end back off.

    Returns
    -------
    tracks : list of (rod id, (x0, y0), (x1, y1))
    tight : dict — possibly backed-off tight positions
    backoffs : list of (rod id, fraction of the track kept)
    """
    carriage = float(fixture.slider_carriage_mm)
    need = carriage + tolerance.clearance_mm
    moving = sorted(i for i in tight if i not in stationary)
    ideal, tight = dict(tight), dict(tight)
    kept = {i: 1.0 for i in moving}
    clash = None
    # Back off by bisection on the kept fraction of both clashing tracks.
    for _ in range(64):
        clash = None
        for a in moving:
            for b in moving:
                if a < b and np.hypot(*(tight[a] - tight[b])) < need:
                    clash = (a, b)
                    break
            if clash:
                break
        if clash is None:
            break
        a, b = clash

        def apart(f):
            pa = loose[a] + min(f, kept[a]) * (ideal[a] - loose[a])
            pb = loose[b] + min(f, kept[b]) * (ideal[b] - loose[b])
            return np.hypot(*(pa - pb)) >= need

        if not apart(0.0):
            break  # apart even at their loose places is impossible: reported below
        lo, hi = 0.0, max(kept[a], kept[b])
        for _ in range(40):  # the largest common fraction of their tracks that keeps them apart
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if apart(mid) else (lo, mid)
        for i in clash:
            kept[i] = min(kept[i], lo)
            tight[i] = loose[i] + kept[i] * (ideal[i] - loose[i])
    if clash is not None:
        raise KnotError(f"the slider carriages of rods {clash[0]} and {clash[1]} cannot be kept apart",
                        where="fixture.slider_carriage_mm", fix="use smaller carriages or thinner rods")
    tracks = [(i, tuple(map(float, loose[i])), tuple(map(float, tight[i]))) for i in moving]
    _check_tracks(tracks, tight, stationary, fixture, tolerance)
    backoffs = [(i, float(kept[i])) for i in moving if kept[i] < 1.0]
    return tracks, tight, backoffs


SHALLOW_CROSSING_DEG = 10.0  # tracks crossing at less than this run along one slot


def crossing_tracks(tracks, *, skip_shallow: bool = False, together=()) -> list:
    """Pairs (a, b) of rods whose tracks cross, leaving out pairs riding one slider
    (``together``: groups of rod ids) and, with ``skip_shallow``, pairs crossing at less
    than ``SHALLOW_CROSSING_DEG``: nearly collinear tracks whose slots merge, which the
    layout puts on one shared slider (their slot conflict; ``pipeline.layout``). Whether
    two such tracks cross at all turns on a hair's breadth of their ends."""
    import shapely

    lines = {i: (shapely.LineString([a, b]), np.subtract(b, a)) for i, a, b in tracks if a != b}
    keys = sorted(lines)
    out = []
    for n, a in enumerate(keys):
        for b in keys[n + 1:]:
            if any(a in g and b in g for g in together) or not lines[a][0].crosses(lines[b][0]):
                continue
            da, db = lines[a][1], lines[b][1]
            sin = abs(da[0] * db[1] - da[1] * db[0]) / (np.linalg.norm(da) * np.linalg.norm(db))
            if skip_shallow and sin < math.sin(math.radians(SHALLOW_CROSSING_DEG)):
                continue
            out.append((a, b))
    return out


def _check_tracks(tracks, tight, stationary, fixture, tolerance):
    """No two tracks cross (shallow crossings are slot conflicts, resolved by sharing a
    slider); every track keeps a slot and a wall from stationary rods."""
    import shapely

    slot = fixture.rod_diameter_mm + tolerance.clearance_mm
    lines = {i: shapely.LineString([a, b]) for i, a, b in tracks if a != b}
    keys = sorted(lines)
    for a, b in crossing_tracks(tracks, skip_shallow=True):
        raise KnotError(f"the tracks of rods {a} and {b} cross", where="fixture",
                        fix="use fixture.tight: reduce, or report this knot")
    for i in keys:
        for s in stationary:
            if lines[i].distance(shapely.Point(tight[s])) < slot / 2 + fixture.rod_diameter_mm / 2 + \
                    tolerance.min_wall_mm:
                raise KnotError(f"the track of rod {i} runs into stationary rod {s}", where="fixture",
                                fix="use thinner rods or a larger knot")


def slot_conflicts(tracks, fixture, tolerance) -> list:
    """Track pairs whose slots (rod diameter + clearance wide) come nearer than a wall."""
    import shapely

    slot = fixture.rod_diameter_mm + tolerance.clearance_mm
    need = slot + tolerance.min_wall_mm
    lines = [(i, shapely.LineString([a, b]) if a != b else shapely.Point(a)) for i, a, b in tracks]
    out = []
    for n, (a, la) in enumerate(lines):
        for b, lb in lines[n + 1:]:
            d = la.distance(lb)
            if d < need:
                out.append((a, b, float(d)))
    return out


@dataclass(frozen=True)
class Motion:
    loose_paths: tuple
    tight_paths: tuple
    groups: tuple  # ((finish_t, (rod ids)), ...)
    group_of: dict
    finish_of: dict
    schedule: tuple  # ((t, rope length mm), ...)
    steps: int
    tension: tuple  # ((strand, rod, ratio), ...)
    low_tension_rods: tuple


def tightening_groups(diagram, rods, stationary, rod_unit, moving):
    """Groups of moving rods that finish together (thesis §4.4).

    One group unless the knot is compound: then the rods of units farther along the
    string from the open ends lock first (the thesis' Ruyi: ordered by contact pairs
    5/5, unit by unit 1/5); here, per atomic unit, by the unit's distance from the
    nearer end. A compound knot's host (:func:`pipeline.compound.host_labels`) is one
    more unit, as deep as its visit nearest an end: the Ruyi's unit 4 locks last.
    """
    atomic = [u for u in diagram.units if u.atomic]
    if len(atomic) < 2:
        return [(1.0, tuple(moving))]
    depth = []
    for n, u in enumerate(atomic):
        strand = diagram.strands[u.strand]
        depth.append(min(strand.visit_s[u.first], strand.length_mm - strand.visit_s[u.last]))
    host = host_labels(diagram)
    if host:  # the host (index len(atomic)): its visits nearest an end set its depth
        depth.append(min(min(s, strand.length_mm - s) for strand in diagram.strands
                         for token, s in zip(strand.visits, strand.visit_s) if int(token[:-1]) in host))
    # Units about as deep (within DEPTH_TIE_MM) lock together.
    levels = []
    for d in sorted(depth, reverse=True):
        if not levels or levels[-1] - d > DEPTH_TIE_MM:
            levels.append(d)
    groups = []
    for level in levels:
        members = tuple(i for i in moving if 0.0 <= level - depth[rod_unit[i]] <= DEPTH_TIE_MM
                        and all(i not in g for g in groups))
        if members:
            groups.append(members)
    return [((g + 1) / len(groups), members) for g, members in enumerate(groups)]


def motion_times(speeds, finish, step_mm: float) -> list:
    """The motion's sample times: 0, then steps over each stretch between two groups'
    finishes, as many as the fastest rod still moving there needs so that no rod moves
    more than ``step_mm`` per step (and ``MIN_STEPS`` over the whole motion, pro rata).

    ``speeds``: rod → mm per unit of t while it moves; ``finish``: rod → its group's t.
    With one group this is the uniform grid of ``max(MIN_STEPS, ⌈longest / step⌉)``
    steps. With G groups finishing at g/G, a rod of the first moves G times as fast as
    over the whole motion, and sizing every step by it kept the steps that small long
    after it stopped: the Ruyi's three groups took 528 steps, now 312. (A chain of
    overhands gains nothing: its outer units' strokes grow with their depth, so the
    fastest rod still moving is about as fast in every stretch.)
    """
    ends = sorted({0.0, 1.0} | set(finish.values()))
    times = {0.0}
    for a, b in zip(ends, ends[1:]):
        fastest = max((v for i, v in speeds.items() if finish[i] > a), default=0.0)
        steps = max(int(math.ceil(MIN_STEPS * (b - a) - 1e-9)), int(math.ceil(fastest * (b - a) / step_mm)))
        times |= set(np.linspace(a, b, steps + 1)[1:-1].round(12)) | {b}
    return sorted(times)


def motion_report(diagram, rods, loose, tight, stationary, loose_strands, certify, material, fixture, rod_unit):
    """Sample the tightening motion and check it (module docstring)."""

    ids = sorted(tight)
    moving = [i for i in ids if i not in stationary]
    groups = tightening_groups(diagram, rods, stationary, rod_unit, moving)
    test = cell_test(diagram, material.string_diameter_mm, straight=True)  # a verdict per step
    finish = {i: t for t, members in groups for i in members}
    speeds = {i: float(np.hypot(*(tight[i] - loose[i]))) / finish[i] for i in moving}
    times = motion_times(speeds, finish, STEP_FRACTION * rods.disc_radius_mm)

    def centres_at(t):
        return [loose[i] + min(1.0, t / finish[i]) * (tight[i] - loose[i]) if i in finish else loose[i] for i in ids]

    paths, found = certify(loose_strands, centres_at(0.0))
    if found is None:
        raise KnotError("the loose layout does not keep the knot", where="fixture")
    loose_paths = tuple(paths)
    schedule, paths = follow_motion(paths, centres_at, 0.0, times[1:], ids, rods.disc_radius_mm, test,
                                    what="motion parameter")
    tension, low = _tension(paths, ids, stationary, material, fixture)
    group_of = {i: g for g, (_, members) in enumerate(groups) for i in members}
    return Motion(loose_paths=loose_paths, tight_paths=tuple(paths), groups=tuple((float(t), tuple(m)) for t, m in groups),
                  group_of=group_of, finish_of=finish, schedule=tuple(schedule), steps=len(times) - 1,
                  tension=tuple(tension), low_tension_rods=tuple(low))


def _tension(paths, ids, stationary, material, fixture):
    """Capstan tension ratio T/T_end at every contact (module docstring)."""
    mu = float(material.friction_mu)
    threshold = float(fixture.min_tension_ratio)
    out, low = [], set()
    for k, path in enumerate(paths):
        wraps = [c.wrap for c in path.contacts]
        before = np.concatenate(([0.0], np.cumsum(wraps)[:-1])) if wraps else np.array([])
        after = (np.sum(wraps) - np.cumsum(wraps)) if wraps else np.array([])
        for c, wl, wr in zip(path.contacts, before, after):
            ratio = float(max(math.exp(-mu * wl), math.exp(-mu * wr)))
            rod = ids[c.disc]
            out.append((k, rod, ratio))
            if ratio < threshold:
                low.add(rod)
    return out, sorted(low)
