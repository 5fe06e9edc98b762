"""The string along the drive's motion: followed at the mechanism's own schedule, its
pull on every rod, the passive sliders' certificate and the motor's torque (DESIGN §5
"The drive works"; thesis §4.3.3 for the capstan tensions)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.mechanism import check as ck
from pipeline.geom.mechanism import synthesis as sy
from pipeline.drive.hardware import TORQUE_MARGIN

PASSIVE_MARGIN = 2.0
STEP_FRACTION = 0.25  # of the disc radius: the largest rod move per re-solved step
FINE_DEG = 0.25
ROD_DENSITY_G_MM3 = 7.85e-3  # steel


def follow(mech, layout, rods, diagram, material, memo=None):
    """Follow the taut string through the mechanism's own schedule.

    The input range is walked on a ``FINE_DEG`` grid and a step is taken whenever some
    rod has moved ``STEP_FRACTION`` of a disc radius since the last: the steps are
    dense where the sliders move fast and sparse where they dwell. Returns the schedule
    ((θ deg, rope mm), ...) and per step the string's force on every moving rod (per
    unit end tension: ((θ, {rod: (fx, fy)}), ...)).

    When every slider of ``mech`` covers the same share of its track at every input
    angle (one group, one profile, as the in-line crank–sliders of a stacked linkage),
    the mechanism passes through exactly the configurations of the layout's linear
    motion, only at other times: the string followed along that motion (kept in
    ``memo`` by the passive attempt) is the same string, its steps re-timed by inverting
    the profile.
    """
    retimed = _retimed(mech, memo)
    if retimed is not None:
        return retimed
    out = _follow(mech, layout, rods, diagram, material)
    if memo is not None and mech.kind == "passive":
        memo["linear"] = out
    return out


def _retimed(mech, memo):
    """The memo's linear run re-timed to ``mech`` (:func:`follow`), or None."""
    if memo is None or "linear" not in memo or mech.kind == "passive":
        return None
    th = np.linspace(0.0, mech.input_deg, int(round(mech.input_deg / FINE_DEG)) + 1)
    shares = [1.0 - sy.slider_s_at(mech, s, th) / s.stroke_mm for s in mech.sliders]
    first = shares[0]
    if any(np.max(np.abs(x - first)) > 1e-9 for x in shares[1:]) or np.any(np.diff(first) < 0.0):
        return None
    first = np.clip(first, 0.0, 1.0)
    schedule, forces = memo["linear"]
    to_theta = lambda t: float(np.interp(t / 180.0, first, th))  # the passive run's θ is 180·t
    return (tuple((to_theta(t), length) for t, length in schedule),
            tuple((to_theta(t), f) for t, f in forces))


def _follow(mech, layout, rods, diagram, material):
    from pipeline.geom.taut.certify import cell_test
    from pipeline.geom.follow import follow_motion

    ids = sorted(r.id for r in layout.rods)
    loose = {r.id: tuple(r.loose) for r in layout.rods}
    end = mech.input_deg if mech.kind != "passive" else 180.0
    fine = np.linspace(0.0, end, int(round(end / FINE_DEG)) + 1)
    stationary = {i: loose[i] for i in ids if all(i not in s.rods for s in mech.sliders)}

    def centres_at(theta):
        return sy.rod_positions(mech, mech.sliders, ids, stationary, float(theta))

    limit = STEP_FRACTION * rods.disc_radius_mm
    grid = sy.rod_positions_over(mech, mech.sliders, ids, stationary, fine)  # every fine angle at once
    steps, last = [], grid[0]
    for k in range(1, len(fine)):
        if np.max(np.hypot(*(grid[k] - last).T)) >= limit or k == len(fine) - 1:
            steps.append(float(fine[k]))
            last = grid[k]
    forces = []
    mu = float(material.friction_mu)

    def on_step(theta, paths, centres):
        forces.append((float(theta), string_forces(paths, ids, mu)))

    test = cell_test(diagram, material.string_diameter_mm, straight=True)  # a verdict per step
    schedule, _ = follow_motion(list(layout.loose_paths), centres_at, 0.0, steps, ids, rods.disc_radius_mm, test,
                                what="input angle", on_step=on_step)
    return tuple(schedule), tuple(forces)


def string_forces(paths, ids, mu: float) -> dict:
    """The string's force on each rod per unit end tension, (fx, fy): at a contact the
    string pulls the rod by T·(t_out − t_in), with T the capstan tension there (the
    smaller of the values walking in from either end, as in the layout's estimate)."""
    out = {}
    for path in paths:
        wraps = [c.wrap for c in path.contacts]
        total = float(sum(wraps))
        before = 0.0
        for c in path.contacts:
            t = max(math.exp(-mu * before), math.exp(-mu * (total - before - c.wrap))) * math.exp(-mu * c.wrap)
            before += c.wrap
            arc = path.pieces[c.piece]
            sg = 1.0 if arc.sweep > 0 else -1.0
            a0, a1 = arc.start_angle, arc.start_angle + arc.sweep
            t_in = np.array([-math.sin(a0), math.cos(a0)]) * sg
            t_out = np.array([-math.sin(a1), math.cos(a1)]) * sg
            f = t * (t_out - t_in)
            rod = ids[c.disc]
            prev = out.get(rod, (0.0, 0.0))
            out[rod] = (prev[0] + float(f[0]), prev[1] + float(f[1]))
    return out


def _slider_force(s, f):
    """(along the track toward tight, across it) components of the string's force on a
    slider (the sum over its rods), per unit end tension."""
    fx = sum(f.get(r, (0.0, 0.0))[0] for r in s.rods)
    fy = sum(f.get(r, (0.0, 0.0))[1] for r in s.rods)
    along = -(fx * s.u[0] + fy * s.u[1])
    across = abs(fx * s.u[1] - fy * s.u[0])
    return along, across


def _weight_n(s, stack, fixture) -> float:
    length = float(fixture.rod_height_mm) + stack.carriage_h + stack.plate_t + stack.collar_h + 10.0
    grams = ROD_DENSITY_G_MM3 * math.pi * stack.rod_r ** 2 * length * len(s.rods) + 2.0
    return grams * 9.81e-3


def passive_certificate(mech, forces, fixture, stack):
    """(ok, note): every slider's pull along its track beats friction by the margin at
    every step before it arrives (module docstring)."""
    tension = float(fixture.end_tension_n)
    mu_s = float(fixture.slider_friction_mu)
    worst = (math.inf, None, None)
    for theta, f in forces:
        for s in mech.sliders:
            if float(sy.slider_s_at(mech, s, np.array([theta]))[0]) <= ck.END_MM:
                continue  # at its end stop
            along, across = _slider_force(s, f)
            along, across = along * tension, across * tension
            friction = mu_s * (across + _weight_n(s, stack, fixture))
            ratio = along / friction if friction > 0 else math.inf
            if ratio < worst[0]:
                worst = (ratio, s, theta)
    ratio, s, theta = worst
    if s is None:
        return True, "no slider left its stop"
    if ratio < PASSIVE_MARGIN:
        return False, (f"slider {s.index} (rod {s.rods[0]}) is pulled only {max(ratio, 0.0):.2f}× its friction at "
                       f"t = {theta / 180:.2f} (margin {PASSIVE_MARGIN:g}×): it would stop short, as in the thesis' "
                       "Fig 4.30c")
    return True, f"the least pull is {ratio:.2f}× the friction (slider {s.index}, t = {theta / 180:.2f})"


def torque(mech, forces, stack, fixture):
    """(largest input torque N·m with the margin, at θ deg): the string's pull and the
    sliders' friction through each slider's speed ds/dθ (virtual work)."""
    tension = float(fixture.end_tension_n)
    mu_s = float(fixture.slider_friction_mu)
    best = (0.0, 0.0)
    for theta, f in forces:
        total = 0.0
        for s in mech.sliders:
            h = 0.5
            a = float(sy.slider_s_at(mech, s, np.array([max(theta - h, 0.0)]))[0])
            b = float(sy.slider_s_at(mech, s, np.array([min(theta + h, mech.input_deg)]))[0])
            speed = abs(b - a) / math.radians(min(theta + h, mech.input_deg) - max(theta - h, 0.0))  # mm/rad
            along, across = _slider_force(s, f)
            total += speed * (abs(along) * tension + mu_s * (abs(across) * tension + _weight_n(s, stack, fixture)))
        if total > best[0]:
            best = (total, theta)
    return TORQUE_MARGIN * best[0] / 1000.0, best[1]
