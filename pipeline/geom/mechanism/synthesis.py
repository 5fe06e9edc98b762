"""Synthesis of the one-motor mechanisms and the passive certificate (thesis §4.3.3–§4.3.4).

Each candidate turns the layout's tracks and groups into a :class:`Mechanism`: where
the shaft stands, the input range, and per slider the numbers its kinematics need
(:mod:`pipeline.geom.mechanism.kinematics`). Whether a mechanism *works* — reaches its targets,
monotonically, within the pressure-angle limit, touching nothing — is decided by
:func:`pipeline.geom.mechanism.check.kinematic_report`, the same code verify runs.

* **linkage** (one tightening group): for a shaft ``O`` and an input range ``Θ``, each
  slider gets the crank radius ``r`` and coupler ``l`` that put its tight pin at the
  folded dead centre (``l − r = |T − O|``) and its loose pin ``Θ`` degrees of crank
  earlier (one equation in ``r``, solved by bisection). ``O`` is searched on a grid
  around the tracks' common point (least squares), ``Θ`` from 180° down.
* **stacked linkage** (:mod:`pipeline.drive.stacking`): a crank–slider per slider, each
  on its own shaft and level, the shafts belted together.
* **cam** (any groups): a slotted plate per shaft; slider ``i`` of a group finishing at
  ``t_g`` arrives at ``Θ·t_g`` and dwells. One shaft if every slot fits one plate on
  the bed, else one shaft per knot unit, turned together by a timing belt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from pipeline.geom.mechanism import kinematics as kin

PRESSURE_LIMIT_DEG = 50.0
INPUT_RANGES_DEG = (180.0, 150.0, 120.0)
OPPOSITE_DEG = 20.0  # tracks running at each other within this angle are an opposite pair
CAM_RANGES_DEG = (300.0, 270.0, 240.0, 180.0, 120.0, 90.0, 60.0)
SHAFT_GRID_MM = (0.0, 8.0, 16.0, 30.0)  # radii of the rings searched around the tracks' common point
SHAFT_GRID_DIRECTIONS = 8
MAX_LINKAGES = 48  # candidates kept, best pressure angle first


@dataclass(frozen=True)
class Slider:
    """One slider: the rods it carries and its track.

    ``pin`` is the point the mechanism drives (the first rod's axis, whose lower end is
    the coupler's or the cam's pin); ``tight`` its tight position, ``u`` the unit vector
    from tight to loose, ``stroke_mm`` the track length. ``offsets`` place the other rods
    it carries (shared sliders, mm, constant). ``finish_t`` is the layout's group time.
    """

    index: int
    rods: tuple
    tight: tuple
    u: tuple
    stroke_mm: float
    group: int
    finish_t: float
    offsets: tuple
    # mechanism numbers (0 until synthesised)
    shaft: int = 0
    layer: int = 0
    crank_mm: float = 0.0
    coupler_mm: float = 0.0
    dead_deg: float = 0.0
    finish_deg: float = 0.0
    arm_mm: float = 0.0


@dataclass(frozen=True)
class Mechanism:
    """A drive candidate: ``kind`` (passive, linkage, cam, tilted), the shafts (plan, mm),
    the input range (degrees; for ``tilted`` the carrier's lowering in mm), the turning
    sense (+1 ccw seen from above) and the sliders. ``slide`` and ``pitch_mm`` (a cam
    whose plate slides, :mod:`pipeline.geom.mechanism.slide`): the plate's travel direction and
    the pinion's pitch radius; ``shafts`` then holds the pinion's axis. ``straight_mm`` and ``lean_mm``
    (tilted): how far the carrier lowers before the leans reach the deck, and the leans'
    height, over which every rod's deck crossing runs from loose to tight."""

    kind: str
    shafts: tuple
    input_deg: float
    sense: int
    sliders: tuple
    straight_mm: float = 0.0
    lean_mm: float = 0.0
    slide: tuple = ()  # a sliding cam (pipeline.geom.mechanism.slide): the plate's travel direction
    pitch_mm: float = 0.0  # ... and its pinion's pitch radius: travel = pitch · θ (rad)


def sliders_of(layout) -> tuple:
    """The sliders of a layout: one per rod, or one per shared-slider group."""
    rod = {r.id: r for r in layout.rods}
    tracks = {i: (np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)) for i, a, b in layout.tracks}
    groups, seen = [], set()
    for g in layout.shared_sliders:
        members = tuple(sorted(i for i in g if i in tracks))
        if members:
            groups.append(members)
            seen.update(members)
    groups += [(i,) for i in sorted(tracks) if i not in seen]
    groups.sort()
    out = []
    for k, members in enumerate(groups):
        loose, tight = tracks[members[0]]
        d = loose - tight
        stroke = float(np.hypot(*d))
        if stroke <= 0.0:
            continue
        u = d / stroke
        offsets = tuple(tuple(float(v) for v in tracks[m][1] - tight) for m in members[1:])
        r = rod[members[0]]
        out.append(Slider(index=len(out) + 1, rods=members, tight=tuple(map(float, tight)), u=tuple(map(float, u)),
                          stroke_mm=stroke, group=r.group, finish_t=float(r.finish_t), offsets=offsets))
    return tuple(out)


def common_point(sliders) -> np.ndarray:
    """The point nearest (least squares) to every track's line, weighted by stroke; the
    tight pins' centroid when the lines are near parallel."""
    a, b = np.zeros((2, 2)), np.zeros(2)
    for s in sliders:
        n = np.array([-s.u[1], s.u[0]])
        a += np.outer(n, n) * s.stroke_mm
        b += np.outer(n, n) @ np.asarray(s.tight) * s.stroke_mm
    tights = np.array([s.tight for s in sliders])
    if np.linalg.cond(a) > 1e6:
        return tights.mean(axis=0)
    p = np.linalg.solve(a, b)
    # a common point far outside the tight pins (near-parallel tracks) is no place for a shaft
    span = np.ptp(tights, axis=0).max() + 40.0
    if np.hypot(*(p - tights.mean(axis=0))) > span:
        return tights.mean(axis=0)
    return p


def shaft_candidates(sliders):
    """Shaft positions to try: rings around the common point, nearest first."""
    c = common_point(sliders)
    out = [c]
    for rad in SHAFT_GRID_MM[1:]:
        for k in range(SHAFT_GRID_DIRECTIONS):
            a = 2 * math.pi * k / SHAFT_GRID_DIRECTIONS
            out.append(c + rad * np.array([math.cos(a), math.sin(a)]))
    return out


def pin_tight(slider, arm_mm: float) -> np.ndarray:
    """Where a linkage's coupler meets the slider at the tight position: on the arm under
    the plate, ``arm_mm`` outward along the track from the rod (so the coupler layers
    hold no rod, only the arms' pins, farther from the shaft than the cranks reach)."""
    return np.asarray(slider.tight) + arm_mm * np.asarray(slider.u)


def crank_for(slider, shaft, input_deg: float, sense: int, arm_mm: float = 0.0):
    """(r, l, dead centre angle rad) putting ``slider``'s tight pin at the folded dead
    centre and its loose pin ``input_deg`` of crank earlier; None when no crank does,
    or when the track's angle to the coupler at the dead centre exceeds the limit."""
    t, u = pin_tight(slider, arm_mm), np.asarray(slider.u)
    to_shaft = np.asarray(shaft) - t
    d0 = float(np.hypot(*to_shaft))
    if d0 < 1e-6:
        return None
    # moving out along u must take the pin away from the shaft: u·(T − O) > 0, within the limit
    if float(-(u @ to_shaft)) / d0 < math.cos(math.radians(PRESSURE_LIMIT_DEG)):
        return None
    dead = kin.dead_centre_angle(shaft, t)
    start = dead - sense * math.radians(input_deg)

    def reach(r):
        return float(kin.slider_s(t, u, kin.crank_pin(shaft, r, start), d0 + r))

    lo, hi = 0.0, 4.0 * slider.stroke_mm + d0
    if not reach(hi) >= slider.stroke_mm:
        return None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        val = reach(mid)
        if not math.isfinite(val) or val < slider.stroke_mm:
            lo = mid
        else:
            hi = mid
    r = 0.5 * (lo + hi)
    return r, d0 + r, dead


def opposite_pairs(sliders) -> list:
    """Slider pairs whose tracks run at each other (within ``OPPOSITE_DEG``)."""
    lim = -math.cos(math.radians(OPPOSITE_DEG))
    return [(a.index, b.index) for k, a in enumerate(sliders) for b in sliders[k + 1:]
            if a.u[0] * b.u[0] + a.u[1] * b.u[1] < lim]


def linkage_candidates(sliders, arm_mm: float):
    """One-shaft linkage mechanisms, best first by worst pressure angle (a list; may be
    empty). Only for one tightening group (a crank–slider cannot dwell), and only
    without opposite pairs: at the end every coupler lies folded along the line from its
    slider through the shaft and reaches a crank radius beyond it, which is where the
    opposite slider's crank pin stands (its crank points away from its own slider), and
    one of the two pins must pass through the other's coupler layer."""
    if len({s.finish_t for s in sliders}) > 1 or opposite_pairs(sliders):
        return []
    found = []
    thetas = np.radians(np.arange(0.0, 181.0, 2.0))
    for shaft in shaft_candidates(sliders):
        for input_deg in INPUT_RANGES_DEG:
            for sense in (1, -1):
                made, worst = [], 0.0
                for s in sliders:
                    got = crank_for(s, shaft, input_deg, sense, arm_mm)
                    if got is None:
                        break
                    r, length, dead = got
                    psi = dead - sense * np.radians(input_deg) + sense * thetas * (input_deg / 180.0)
                    pins = kin.crank_pin(shaft, r, psi)
                    tp = pin_tight(s, arm_mm)
                    sv = kin.slider_s(tp, np.asarray(s.u), pins, length)
                    if not np.all(np.isfinite(sv)) or np.any(np.diff(sv) > 1e-9):
                        break
                    x = tp[None, :] + sv[:, None] * np.asarray(s.u)[None, :]
                    worst = max(worst, float(kin.pressure_angle_deg(x - pins, s.u).max()))
                    made.append(replace(s, crank_mm=r, coupler_mm=length, dead_deg=math.degrees(dead),
                                        finish_deg=input_deg, arm_mm=arm_mm))
                else:
                    if worst <= PRESSURE_LIMIT_DEG:
                        found.append((round(worst, 6), len(found),
                                      Mechanism("linkage", (tuple(map(float, shaft)),), input_deg, sense, tuple(made))))
    found.sort(key=lambda f: (f[0], f[1]))
    return [m for _, _, m in found[:MAX_LINKAGES]]


def cam_candidates(sliders, units):
    """Cam mechanisms: one plate on one shaft, then one plate per cluster of sliders
    (each slider to the knot unit nearest its tight pin; ``units``: plan points) on
    shafts a timing belt turns together, 1:1."""
    last = max(s.finish_t for s in sliders)
    plans = [[tuple(range(len(sliders)))]]
    if len(units) > 1:
        near = [int(np.argmin([np.hypot(*(np.asarray(s.tight) - np.asarray(c))) for c in units])) for s in sliders]
        split = [c for c in (tuple(k for k in range(len(sliders)) if near[k] == j) for j in range(len(units))) if c]
        if len(split) > 1:
            plans.append(split)
    out = []
    for plan in plans:
        for input_deg in CAM_RANGES_DEG:
            shafts, made = [], [None] * len(sliders)
            for shaft_index, members in enumerate(plan):
                shafts.append(tuple(map(float, common_point([sliders[k] for k in members]))))
                for k in members:
                    made[k] = replace(sliders[k], shaft=shaft_index, finish_deg=input_deg * sliders[k].finish_t / last)
            for sense in (1, -1):
                out.append(Mechanism("cam", tuple(shafts), input_deg, sense, tuple(made)))
    return out


def passive_candidate(sliders):
    """Passive sliders: pulled by the string to their end stops (no shaft)."""
    return Mechanism("passive", (), 0.0, 0, tuple(sliders))


def slider_s_at(mech, slider, theta_deg):
    """Slider offsets ``s`` (mm from tight) at input angles ``theta_deg`` (array)."""
    th = np.asarray(theta_deg, dtype=np.float64)
    if mech.kind == "linkage":
        shaft = mech.shafts[slider.shaft]
        psi = math.radians(slider.dead_deg) - mech.sense * np.radians(mech.input_deg - th)
        pins = kin.crank_pin(shaft, slider.crank_mm, psi)
        return kin.slider_s(pin_tight(slider, slider.arm_mm), np.asarray(slider.u), pins, slider.coupler_mm)
    if mech.kind == "cam" and mech.slide:
        return kin.ramped_s(slider.stroke_mm, slider.finish_deg, th)
    if mech.kind == "cam":
        return kin.cam_s(slider.stroke_mm, slider.finish_deg, th)
    if mech.kind == "tilted":  # θ: the carrier's lowering, mm
        return slider.stroke_mm * (1.0 - np.clip((th - mech.straight_mm) / mech.lean_mm, 0.0, 1.0))
    # passive: the layout's linear motion, t = θ / 180
    t = th / 180.0
    return slider.stroke_mm * (1.0 - np.clip(t / slider.finish_t, 0.0, 1.0))


def rod_positions(mech, sliders, rods_order, stationary, theta_deg: float) -> list:
    """Every rod centre (plan, mm) at input angle ``theta_deg``, in ``rods_order``."""
    where = dict(stationary)
    for s in sliders:
        sv = float(slider_s_at(mech, s, np.array([theta_deg]))[0])
        pin = np.asarray(s.tight) + sv * np.asarray(s.u)
        where[s.rods[0]] = pin
        for rod, off in zip(s.rods[1:], s.offsets):
            where[rod] = pin + np.asarray(off)
    return [np.asarray(where[i], dtype=np.float64) for i in rods_order]


def rod_positions_over(mech, sliders, rods_order, stationary, theta_deg) -> np.ndarray:
    """Every rod centre (plan, mm) at each input angle of ``theta_deg``: (angles, rods, 2)
    in ``rods_order``, one profile evaluation per slider (the same values, angle for
    angle, as :func:`rod_positions`)."""
    th = np.asarray(theta_deg, dtype=np.float64)
    where = {i: np.broadcast_to(np.asarray(p, dtype=np.float64), (len(th), 2)) for i, p in stationary.items()}
    for s in sliders:
        pin = np.asarray(s.tight)[None, :] + slider_s_at(mech, s, th)[:, None] * np.asarray(s.u)[None, :]
        where[s.rods[0]] = pin
        for rod, off in zip(s.rods[1:], s.offsets):
            where[rod] = pin + np.asarray(off)[None, :]
    return np.stack([where[i] for i in rods_order], axis=1)
