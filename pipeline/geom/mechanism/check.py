"""The drive's kinematic certificate (DESIGN §5 "The drive works"), shared by the drive
stage (to choose a mechanism) and verify (to re-check the one written).

The mechanism is simulated at ``STEP_DEG`` steps of the input, from its own numbers
(shaft, crank radius, coupler length, phases; cam profiles) and nothing else:

* every slider runs monotonically from its loose to its tight position and ends
  within ``END_MM`` of it;
* the finish order meets the layout's groups: a slider arrives at the input angle of
  its group (``Θ·t_g``), and sliders of earlier groups hold still from there on;
* pressure angles stay within ``PRESSURE_LIMIT_DEG``;
* nothing that moves touches anything else, on the parts' real outlines in plan, per
  height band (:class:`Stack`): carriages above the plate and collars below it (discs),
  couplers (capsules, each in its own layer) against the rods and crank pins that pass
  through that layer, every moving part against the mount's columns and the legs, and
  the cam plates' slots, which must keep a wall between each other. Each pair is
  measured over all steps at once, with ``clearance_mm`` of play required.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.mechanism import cam_plate, kinematics as kin
from pipeline.geom.mechanism.stack import Stack, stack_of  # noqa: F401  (ck.stack_of, for the drive and tests)
from pipeline.geom.mechanism.synthesis import PRESSURE_LIMIT_DEG, slider_s_at

STEP_DEG = 1.0
END_MM = 0.2
HOLD_MM = 1e-6  # a slider "holds still" when it moves less than this after its finish


def thetas(mech, step_deg: float = STEP_DEG) -> np.ndarray:
    end = mech.input_deg if mech.kind != "passive" else 180.0
    n = int(math.ceil(end / step_deg - 1e-9))
    return np.linspace(0.0, end, n + 1)


def _seg_point(a, b, p):
    """Distance (steps,) from points p to segments ab, all (steps, 2)."""
    ab, ap = b - a, p - a
    t = np.clip(np.einsum("ij,ij->i", ap, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
    q = a + t[:, None] * ab
    return np.hypot(*(p - q).T)


def _seg_seg(a, b, c, d):
    """Distance between segments ab and cd per step: the least endpoint distance, 0 where they cross."""
    out = np.minimum.reduce([_seg_point(a, b, c), _seg_point(a, b, d), _seg_point(c, d, a), _seg_point(c, d, b)])
    def orient(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])
    cross = (np.sign(orient(a, b, c)) * np.sign(orient(a, b, d)) < 0) & (np.sign(orient(c, d, a)) * np.sign(orient(c, d, b)) < 0)
    return np.where(cross, 0.0, out)


def motion_table(mech, th) -> dict:
    """Per slider: s (mm from tight) and pin positions (steps, 2) at input angles ``th``."""
    out = {}
    for s in mech.sliders:
        sv = slider_s_at(mech, s, th)
        out[s.index] = (sv, np.asarray(s.tight)[None, :] + sv[:, None] * np.asarray(s.u)[None, :])
    return out


def crank_pins(mech, s, th):
    shaft = mech.shafts[s.shaft]
    psi = math.radians(s.dead_deg) - mech.sense * np.radians(mech.input_deg - th)
    return kin.crank_pin(shaft, s.crank_mm, psi)


def kinematic_report(mech, stack: Stack, stationary, fixed=(), bed=None, step_deg: float = STEP_DEG,
                     screen: bool = False) -> dict:
    """Simulate ``mech`` at ``STEP_DEG`` steps and measure every check (module docstring).

    Parameters
    ----------
    mech : Mechanism
    stack : Stack
    stationary : dict of rod id → (x, y)
        Stationary rods (they stand in the plate; only carriages can meet them).
    fixed : sequence of (name, (x, y), radius mm)
        Columns and legs under the plate.
    bed : (short, long) mm, optional
        The cam plates must fit it.
    step_deg : float
        The simulation step; the certificate is ``STEP_DEG``, coarser steps only screen
        candidates.
    screen : bool
        Stop at the first check that fails, with only ``failures`` in the report: for
        choosing among candidates, which says only the first reason (the same one). A
        chain of 60 overhands' 20-odd turning plates each failed their group order and
        then still measured every clearance and slot pair.

    Returns
    -------
    dict: ``end_error_mm``, ``monotone`` (worst forward step, mm: ≤ 0 is monotone),
    ``hold_mm`` (worst move after a finish), ``order_ok``, ``pressure_deg``,
    ``clearance_mm`` (least gap found) and ``clash`` (what met, or None), ``failures``
    (list of str: each check that failed).
    """
    th = thetas(mech, step_deg)
    table = motion_table(mech, th)
    fails = []
    end = max(abs(float(sv[-1])) for sv, _ in table.values())
    worst_step = max((float(np.max(np.diff(sv))) for sv, _ in table.values()), default=0.0)
    if end > END_MM:
        fails.append(f"a slider ends {end:.3f} mm from its tight position (limit {END_MM} mm)")
    if worst_step > HOLD_MM:
        fails.append(f"a slider moves back by {worst_step:.3f} mm during the motion (not monotone)")
    if screen and fails:
        return {"failures": fails}
    hold, order_ok = _order(mech, th, table)
    if not order_ok:
        fails.append("the sliders do not finish in the layout's group order")
    if screen and fails:
        return {"failures": fails}
    pressure = _pressure(mech, th, table)
    if pressure > PRESSURE_LIMIT_DEG:
        fails.append(f"pressure angle {pressure:.1f}° (limit {PRESSURE_LIMIT_DEG:g}°)")
    if screen and fails:
        return {"failures": fails}
    gap, clash = _clearances(mech, stack, th, table, stationary, fixed)
    if gap < stack.clearance:
        fails.append(f"{clash} come {gap:.2f} mm close (need {stack.clearance:g} mm)")
    if screen and fails:
        return {"failures": fails}
    size, plate = None, {}
    if mech.kind == "cam" and mech.slide:
        from pipeline.geom.mechanism.slide_check import certificate

        more, plate = certificate(mech, stack, th, table, fixed)
        fails += more
    elif mech.kind == "cam":
        need = 2 * (stack.rod_r + stack.clearance) + stack.wall
        size, slot_gap, slot_clash = cam_plate.plates(mech, stack, th, table, need)
        if slot_gap < need:
            fails.append(f"cam slots {slot_clash} come {slot_gap:.2f} mm apart centre to centre (need {need:.2f} mm)")
        if bed is not None and 2 * size > min(bed):
            fails.append(f"a cam plate {2 * size:.0f} mm across does not fit the {min(bed):.0f} mm bed (a cut "
                         "through its slots would snag the pins)")
    return {"end_error_mm": end, "monotone": worst_step, "hold_mm": hold, "order_ok": order_ok,
            "pressure_deg": pressure, "clearance_mm": gap, "clash": clash, "cam_radius_mm": size,
            "steps": len(th), **plate, "failures": fails}


def _order(mech, th, table):
    """(hold mm, order kept): each slider is at its tight position at its group's angle
    and holds still from there on (``hold``: the most any moves after), and no slider of
    a later group is there yet. Passive sliders keep no order: (0, True)."""
    hold, order_ok = 0.0, True
    if mech.kind == "passive":
        return hold, order_ok
    at = {}
    for s in mech.sliders:
        sv, _ = table[s.index]
        k = int(np.argmin(np.abs(th - s.finish_deg)))
        at[s.index] = k
        if abs(float(sv[k])) > END_MM:
            order_ok = False
        hold = max(hold, float(np.ptp(sv[k:])))
    for s in mech.sliders:
        for o in mech.sliders:
            if o.finish_t > s.finish_t and abs(float(table[o.index][0][at[s.index]])) <= END_MM:
                order_ok = False
    return hold, order_ok and hold <= HOLD_MM


def _pressure(mech, th, table) -> float:
    if mech.kind == "passive":
        return 0.0
    worst = 0.0
    for s in mech.sliders:
        sv, x = table[s.index]
        if mech.kind == "cam" and mech.slide:
            from pipeline.geom.mechanism.slide_check import pressure_deg

            worst = max(worst, pressure_deg(mech, s, th, sv))
            continue
        if mech.kind == "linkage":
            force = x + s.arm_mm * np.asarray(s.u)[None, :] - crank_pins(mech, s, th)
        else:
            moving = th < s.finish_deg
            if not np.any(moving):
                continue
            ds = np.gradient(sv, np.radians(th))
            tangent = kin.cam_slot_direction(s.tight, s.u, mech.shafts[s.shaft], sv, ds * mech.sense)
            force = kin.normal_of(tangent)[moving]
        worst = max(worst, float(kin.pressure_angle_deg(force, s.u).max()))
    return worst


def _clearances(mech, st: Stack, th, table, stationary, fixed):
    """The least gap (mm) between moving parts and what they could meet, and who."""
    best, who = math.inf, None

    def note(gap, what):
        nonlocal best, who
        g = float(np.min(gap))
        if g < best:
            best, who = g, what

    rods = []  # (name, slider, points (steps, 2))
    for s in mech.sliders:
        _, x = table[s.index]
        rods.append((f"rod {s.rods[0]}", s, x))
        for rod, off in zip(s.rods[1:], s.offsets):
            rods.append((f"rod {rod}", s, x + np.asarray(off)[None, :]))
    # carriages above the plate and collars below it: discs around every rod
    for a in range(len(rods)):
        for b in range(a + 1, len(rods)):
            if rods[a][1] is rods[b][1]:
                continue  # one carriage
            note(np.hypot(*(rods[a][2] - rods[b][2]).T) - 2 * st.carriage_r,
                 f"the carriages of {rods[a][0]} and {rods[b][0]}")
        for sid, p in sorted(stationary.items()):
            note(np.hypot(*(rods[a][2] - np.asarray(p)[None, :]).T) - st.carriage_r - st.rod_r,
                 f"the carriage of {rods[a][0]} and stationary rod {sid}")
    if mech.kind == "cam" and mech.slide:  # the cam pins' arms, one band under the plate
        from pipeline.geom.mechanism.slide_check import arm_gaps

        for gap, what in arm_gaps(mech, st, table):
            note(gap, what)
    if is_stacked(mech):
        paths = {s.index: level_paths(mech, s, th) for s in mech.sliders}
        sl = list(mech.sliders)
        for k, s in enumerate(sl):
            for o in sl[k + 1:]:
                note(_seg_seg(table[s.index][1], paths[s.index][1], table[o.index][1], paths[o.index][1])
                     - arm_radius(s, st) - arm_radius(o, st), f"the arms of sliders {s.index} and {o.index}")
                hi, lo = (s, o) if s.layer < o.layer else (o, s)
                gap, what = stacked_pair_gap(hi, lo, mech.shafts[hi.shaft], mech.shafts[lo.shaft], paths[hi.index],
                                             paths[lo.index], st)
                note(np.array([gap]), what)
    elif mech.kind == "linkage":
        layer = {s.index: s.layer for s in mech.sliders}
        pins = {s.index: crank_pins(mech, s, th) for s in mech.sliders}
        arm = {s.index: table[s.index][1] + s.arm_mm * np.asarray(s.u)[None, :] for s in mech.sliders}
        sl = list(mech.sliders)
        for k, s in enumerate(sl):  # the arms, all in one band under the plate
            for o in sl[k + 1:]:
                note(_seg_seg(table[s.index][1], arm[s.index], table[o.index][1], arm[o.index]) - st.link_w,
                     f"the arms of sliders {s.index} and {o.index}")
        for s in mech.sliders:
            a, b = pins[s.index], arm[s.index]
            for o in mech.sliders:
                if o is s:
                    continue
                if layer[o.index] > layer[s.index]:  # o's arm pin reaches down through s's layer
                    note(_seg_point(a, b, arm[o.index]) - st.link_w / 2 - st.pin_r,
                         f"the coupler of slider {s.index} and the arm pin of slider {o.index}")
                if layer[o.index] < layer[s.index]:  # o's crank pin rises through s's layer
                    note(_seg_point(a, b, pins[o.index]) - st.link_w / 2 - st.pin_r,
                         f"the coupler of slider {s.index} and the crank pin of slider {o.index}")
                if layer[o.index] <= layer[s.index]:  # o's crank pin beside s's arm pin
                    note(np.hypot(*(pins[o.index] - b).T) - 2 * st.pin_r,
                         f"the crank pin of slider {o.index} and the arm pin of slider {s.index}")
    discs = crank_discs(mech, st) if mech.kind == "linkage" else []
    for a in range(len(discs) if not is_stacked(mech) else 0):  # crank discs sharing one band
        for b in range(a + 1, len(discs)):
            note(np.array([np.hypot(*(np.asarray(discs[a][0]) - np.asarray(discs[b][0])))]) - discs[a][1] - discs[b][1],
                 f"crank discs {a + 1} and {b + 1}")
    if fixed:
        gaps, whats = fixed_clearance(mech, st, th, table, [p for _, p, _ in fixed])
        for k, (name, _, r) in enumerate(fixed):
            note(np.array([gaps[k] - r]), f"{whats[k]} and {name}")
    return best, who


def moving_outlines(mech, st, th, table) -> list:
    """Everything under the plate that a column or leg could meet: (name, geometry, radius)
    with geometry (steps, 2) points or a (start, end) pair of them (a capsule's axis)."""
    out = []
    for s in mech.sliders:
        _, x = table[s.index]
        out.append((f"rod {s.rods[0]}", x, st.carriage_r))  # the collar or arm's eye around it
        for rod, off in zip(s.rods[1:], s.offsets):
            out.append((f"rod {rod}", x + np.asarray(off)[None, :], st.carriage_r))
    if mech.kind == "cam" and mech.slide:
        from pipeline.geom.mechanism.slide_check import arm_outlines

        out += arm_outlines(mech, st, table)
    if mech.kind != "linkage":
        return out
    for s in mech.sliders:
        c = crank_pins(mech, s, th)
        p = table[s.index][1] + s.arm_mm * np.asarray(s.u)[None, :]
        out.append((f"the coupler of slider {s.index}", (c, p), st.link_w / 2))
        out.append((f"the arm of slider {s.index}", (table[s.index][1], p), st.link_w / 2))
    for k, (centre, radius) in enumerate(crank_discs(mech, st)):
        out.append((f"crank disc {k + 1}", np.asarray(centre, dtype=np.float64)[None, :], radius))
    return out


def fixed_clearance(mech, st, th, table, points):
    """Per point: the least distance (mm) to the outline of anything moving under the plate
    (:func:`moving_outlines`), and what it is; all points at once."""
    allq = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    best = np.full(len(allq), np.inf)
    what = [""] * len(allq)
    for name, geom, r in moving_outlines(mech, st, th, table):
        pts = np.vstack(geom) if isinstance(geom, tuple) else geom
        # the distance to the outline's bounding box bounds it from below: only points it may beat are measured
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        bound = np.hypot(*np.maximum(np.maximum(lo[None, :] - allq, allq - hi[None, :]), 0.0).T) - r
        idx = np.nonzero(bound < best)[0]
        q = allq[idx]
        if isinstance(geom, tuple):
            a, b = geom  # (steps, 2) each
            ab = b - a
            ap = q[:, None, :] - a[None, :, :]
            t = np.clip(np.einsum("psk,sk->ps", ap, ab) / np.maximum(np.einsum("sk,sk->s", ab, ab), 1e-18)[None, :],
                        0.0, 1.0)
            d = np.hypot(*(ap - t[:, :, None] * ab[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        else:
            d = np.hypot(*(q[:, None, :] - geom[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        d = d - r
        better = d < best[idx]
        best[idx[better]] = d[better]
        for k in idx[better]:
            what[k] = name
    return best, what


SHAFT_R_MM = 2.5  # the 5 mm shafts


def is_stacked(mech) -> bool:
    """A linkage with a shaft, a crank disc and a level per slider."""
    return mech.kind == "linkage" and len(mech.shafts) > 1 and len(mech.shafts) == len(mech.sliders)


def pin_radius(s, st) -> float:
    """The radius of what hangs from slider ``s`` to its coupler: the arm's pin, or, with no
    arm, the rod's own lower end."""
    return st.pin_r if s.arm_mm else st.rod_r


def arm_radius(s, st) -> float:
    """Half the width of slider ``s``'s arm under the plate, or its collar's radius."""
    return st.link_w / 2 if s.arm_mm else st.carriage_r


def disc_radius(s, st) -> float:
    return s.crank_mm + st.pin_r + 2 * st.wall + 2.0


def level_paths(mech, s, th):
    """(crank pin, arm pin) positions (steps, 2) of slider ``s`` at input angles ``th``."""
    sv = slider_s_at(mech, s, th)
    pin = np.asarray(s.tight)[None, :] + (sv + s.arm_mm)[:, None] * np.asarray(s.u)[None, :]
    return crank_pins(mech, s, th), pin


def stacked_pair_gap(hi, lo, shaft_hi, shaft_lo, paths_hi, paths_lo, st):
    """The least gap (mm) between slider ``hi``'s level and the lower slider ``lo``'s, and
    what meets: hi's shaft passes down through lo's level (its disc, its coupler), lo's
    arm pin passes through hi's level (its disc, its coupler)."""
    c_hi, p_hi = paths_hi
    c_lo, p_lo = paths_lo
    o_hi = np.broadcast_to(np.asarray(shaft_hi, dtype=np.float64), p_lo.shape)
    o_lo = np.asarray(shaft_lo, dtype=np.float64)
    rows = [
        (np.hypot(*(np.asarray(shaft_hi) - o_lo)) - disc_radius(lo, st) - SHAFT_R_MM,
         f"the shaft of slider {hi.index} and the crank disc of slider {lo.index}"),
        (np.min(_seg_point(c_lo, p_lo, o_hi)) - st.link_w / 2 - SHAFT_R_MM,
         f"the shaft of slider {hi.index} and the coupler of slider {lo.index}"),
        (np.min(np.hypot(*(p_lo - np.asarray(shaft_hi)[None, :]).T)) - disc_radius(hi, st) - pin_radius(lo, st),
         f"the arm pin of slider {lo.index} and the crank disc of slider {hi.index}"),
        (np.min(_seg_point(c_hi, p_hi, p_lo)) - st.link_w / 2 - pin_radius(lo, st),
         f"the arm pin of slider {lo.index} and the coupler of slider {hi.index}"),
    ]
    gap, what = min(rows, key=lambda r: r[0])
    return float(gap), what


def crank_discs(mech, st):
    """(centre, radius) of each shaft's crank disc: it holds its sliders' crank pins."""
    out = []
    for k, shaft in enumerate(mech.shafts):
        reach = max((s.crank_mm for s in mech.sliders if s.shaft == k), default=0.0)
        out.append((shaft, reach + st.pin_r + 2 * st.wall + 2.0))
    return out
