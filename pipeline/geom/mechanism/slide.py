"""The sliding cam: one slotted plate that a rack and pinion moves in a straight line
under the base plate, for layouts whose tracks run side by side (thesis §4.3.4 asks
for one motor; DESIGN §1 drive).

A cam plate that *turns* cannot serve parallel tracks that pass its shaft: where a
track runs across the plate's turning, the slot's normal turns away from the track
and the pressure angle reaches 90° (the sounding line's units: 89.7° at best of 4000
shaft positions). A plate that *slides* across the tracks keeps the angle low
everywhere. With the plate moving along the unit vector ``m`` and a pin moving along
its track ``u`` at ``ds/dD`` per mm of plate travel, the slot runs along
``(ds/dD)·u − m`` in the plate's frame; for ``u ⟂ m`` the pressure angle is
``atan |ds/dD|``, so the 50° limit asks ``|ds/dD| ≤ tan 50° = 1.19``.

**Profile.** Modified constant velocity (:func:`pipeline.geom.mechanism.kinematics.ramped`):
cosine ramps over ``RAMP`` of the window at each end and a constant speed between, a
peak speed of ``1/(1 − RAMP)`` times the mean (cycloidal motion peaks at 2×). A
slider of a group finishing at ``t_g`` moves over ``[0, Θ·t_g]`` and dwells after.

**Arms.** Two neighbouring sliders of the earlier group dwell in slots parallel to the
travel, only as far apart as their tight positions along ``u`` (6.1 mm for the
sounding line's sliders 5 and 6: no wall fits between two pin slots). Each slider
therefore carries its cam pin on an arm under the base plate, ``arm_mm`` along its
track (either way; 0: the rod's own end rides in the slot). The arms are searched,
shortest first, by backtracking over the sliders so that every two slots keep a wall
between them and no two arms touch at any step.

**Plate, rack, guides.** The plate is the rectangle (axes ``m`` and its normal) around
every slot, printed as tiles (:func:`pipeline.drive.parts.base_plate_parts`) whose
cuts keep clear of the slots. One long edge is a rack; the motor's pinion meshes it
from outside the plate's sweep, so the motor mount's columns and the legs stand
clear of the plate (:mod:`pipeline.drive.slide_fixed`). Guide columns hang from the base plate
through straight guide slots in the cam plate, which rests on their flanges: the
plate can only slide along ``m``. Its certificate is :mod:`pipeline.geom.mechanism.slide_check`,
its parts :mod:`pipeline.drive.slide_parts`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pipeline.geom.mechanism import kinematics as kin
from pipeline.geom.mechanism.synthesis import PRESSURE_LIMIT_DEG, Mechanism
from pipeline.geom.grid import GRID_MM, snap, snap_float, snap_region

TRAVELS_MM = (140.0, 160.0, 180.0, 200.0)  # plate travels tried, shortest first
ARMS_MM = (0.0, 10.0, -10.0, 20.0, -20.0, 30.0, -30.0, 40.0, -40.0)  # shortest first
SEARCH_STEP_MM = 1.0  # plate travel step of the synthesis (the certificate runs at 1° of the pinion)
PLATE_MARGIN_MM = 8.0  # plate beyond the slots' walls
PINION_MODULE_MM = 1.5
PINION_TEETH = 18  # ≥ 17: no undercut at 20°
PRESSURE_ANGLE_GEAR_DEG = 20.0
BACKLASH_MM = 0.15  # taken off each rack tooth's flank
GUIDE_R_MM = 5.0  # guide column radius (M3 screw through it)
GUIDE_FLANGE_R_MM = 9.0  # the flange under the cam plate it rests on
GUIDE_FLANGE_T_MM = 3.0
GUIDE_GRID_MM = 5.0
GUIDES = 3
STAND_PREFIX = "stand under guide"  # fixed parts: a stand from a guide column's foot to the table
MAX_NODES = 20000  # backtracking budget per candidate
INPUT_STEP_DEG = 10.0  # input ranges are whole multiples of this (group finishes land on the 1° grid)
CLUSTER_GAP_MM = 12.0  # room for a tile joint's dovetail between two clusters of slots


def pitch_radius() -> float:
    return PINION_MODULE_MM * PINION_TEETH / 2.0


def frame_of(m):
    """(e1, e2): the plate's axes, e2 = m (the travel), e1 = m turned −90°."""
    m = np.asarray(m, dtype=np.float64)
    return np.array([m[1], -m[0]]), m


def direction(sliders) -> np.ndarray:
    """The travel: normal to the stroke-weighted principal axis of the tracks (the sign
    fixed so that its larger component is positive)."""
    a = sum(np.outer(s.u, s.u) * s.stroke_mm for s in sliders)
    w, v = np.linalg.eigh(a)
    d = v[:, int(np.argmax(w))]
    m = np.array([-d[1], d[0]])
    k = int(np.argmax(np.abs(m)))
    return m if m[k] > 0 else -m


def travel_mm(mech, theta_deg):
    """Plate travel (mm) at pinion angles ``theta_deg``."""
    return mech.pitch_mm * np.radians(np.asarray(theta_deg, dtype=np.float64))


def plate_offset(mech, theta_deg) -> np.ndarray:
    """(steps, 2): where the plate has moved at ``theta_deg``."""
    return travel_mm(mech, theta_deg)[:, None] * np.asarray(mech.slide)[None, :]


def pin_paths(mech, s, x):
    """World positions (steps, 2) of slider ``s``'s cam pin, its rod at ``x``."""
    return x + s.arm_mm * np.asarray(s.u)[None, :]


def slot_line(mech, s, th, x):
    """Slider ``s``'s slot centreline in the plate's frame at θ = 0 (steps, 2)."""
    return pin_paths(mech, s, x) - plate_offset(mech, th)


def pin_radius(s, stack) -> float:
    """What rides in the slot: the arm's dowel pin, or with no arm the rod's end."""
    return stack.pin_r if s.arm_mm else stack.rod_r


def slot_need(a, b, stack) -> float:
    """Least centreline distance between the slots of sliders ``a`` and ``b``."""
    return pin_radius(a, stack) + pin_radius(b, stack) + 2 * stack.clearance + stack.wall


def plate_rects(mech, stack, th, table) -> list:
    """The plate at θ = 0 as rectangles in its axes, (e1 lo, e1 hi, e2 lo, e2 hi) mm, in
    order along e1: one per cluster of slots (clusters split where their e1 ranges leave a
    gap for a tile joint), each as tall as its own slots, widened to meet its neighbour
    halfway across the gap; a lane for a guide column at both outer ends."""
    e1, e2 = frame_of(mech.slide)
    grow = max(pin_radius(s, stack) for s in mech.sliders) + stack.clearance / 2 + stack.wall + PLATE_MARGIN_MM
    spans = []
    for s in mech.sliders:
        pts = slot_line(mech, s, th, table[s.index][1])
        spans.append((float((pts @ e1).min()), float((pts @ e1).max()), float((pts @ e2).min()),
                      float((pts @ e2).max())))
    spans.sort()
    clusters = [list(spans[0])]
    for a0, a1, b0, b1 in spans[1:]:
        c = clusters[-1]
        if a0 - c[1] > 2 * grow + CLUSTER_GAP_MM:
            clusters.append([a0, a1, b0, b1])
        else:
            c[1], c[2], c[3] = max(c[1], a1), min(c[2], b0), max(c[3], b1)
    lane = 2 * GUIDE_FLANGE_R_MM + stack.wall  # a lane at each outer end for a guide column
    rects = []
    for k, (a0, a1, b0, b1) in enumerate(clusters):
        lo = a0 - grow - (lane if k == 0 else 0.0)
        hi = a1 + grow + (lane if k == len(clusters) - 1 else 0.0)
        if k > 0:
            lo = 0.5 * (clusters[k - 1][1] + a0)
        if k < len(clusters) - 1:
            hi = 0.5 * (a1 + clusters[k + 1][0])
        rects.append(tuple(snap_float(v) for v in (lo, hi, b0 - grow, b1 + grow)))
    return rects


def to_world(region, m):
    """A region in the plate's axes (x = e1, y = e2) turned into the world frame, on the grid."""
    from shapely import affinity

    e1, e2 = frame_of(m)
    return snap_region(affinity.affine_transform(region, [e1[0], e2[0], e1[1], e2[1], 0.0, 0.0]))


def to_plate(region, m):
    """A world-frame region turned into the plate's axes (e1 → x, e2 → y), on the grid:
    the inverse of :func:`to_world`."""
    from shapely import affinity

    e1, e2 = frame_of(m)
    return snap_region(affinity.affine_transform(region, [e1[0], e1[1], e2[0], e2[1], 0.0, 0.0]))


def plate_outline(rects):
    """The plate's outline in its own axes (θ = 0): the union of its rectangles, made
    there, where they are axis-aligned and neighbours share their edges exactly (turned
    first, their corners would be a few ulps or, snapped, a grid cell off a common line)."""
    from shapely.geometry import box
    from shapely.ops import unary_union

    return unary_union([box(a0, b0, a1, b1) for a0, a1, b0, b1 in rects])


def plate_polygon(rects, m):
    """The plate's outline (world frame, θ = 0): :func:`plate_outline` turned."""
    return to_world(plate_outline(rects), m)


def sweep_rect(mech, rect):
    """A rectangle (plate axes) grown by the plate's whole travel along e2."""
    t = float(travel_mm(mech, np.array([mech.input_deg]))[0])
    a0, a1, b0, b1 = rect
    return (a0, a1, b0, b1 + t)


def sweep_polygon(mech, rects):
    """What the plate covers over its travel (world frame)."""
    return to_world(plate_outline([sweep_rect(mech, r) for r in rects]), mech.slide)


def rack_rect(mech, rects):
    """The rectangle whose outer edge carries the rack (the pinion's side), and the side:
    +1 its e1-high edge (the last rectangle), −1 the low (the first)."""
    e1, _ = frame_of(mech.slide)
    a = float(np.asarray(mech.shafts[0]) @ e1)
    return (rects[-1], 1) if a > 0.5 * (rects[0][0] + rects[-1][1]) else (rects[0], -1)


def pinion_at(rect, m, side: int, travel: float):
    """The pinion's axis: a pitch radius outside the rack's pitch line (the plate's edge),
    at the middle of the edge's span that stays in mesh over the whole travel."""
    e1, e2 = frame_of(m)
    a0, a1, b0, b1 = rect
    edge = a1 if side > 0 else a0
    ra = pitch_radius() + PINION_MODULE_MM
    lo, hi = b0 + ra + travel, b1 - ra  # plate-frame e2 of the pinion is (world e2 − D)
    if hi < lo:
        return None
    pitch = math.pi * PINION_MODULE_MM  # the rack's spaces sit at multiples of its pitch (slide_parts.rack_teeth)
    mid = round(0.5 * (lo + hi) / pitch) * pitch
    if not lo <= mid <= hi:
        mid = math.ceil(lo / pitch) * pitch
        if mid > hi:
            return None
    return (edge + side * pitch_radius()) * e1 + mid * e2


def candidates(sliders, stack):
    """Sliding-cam mechanisms, made as they are asked for (a generator: each costs an arm
    search): every travel in ``TRAVELS_MM`` and both senses of travel, each with the
    first set of arms that keeps the slots apart (module docstring), the pinion on
    either outer edge. The kinematic certificate decides among them."""
    from pipeline.geom.mechanism.slide_check import pressure_deg

    m0 = direction(sliders)
    last = max(s.finish_t for s in sliders)
    r = pitch_radius()
    for want in TRAVELS_MM:
        # whole multiples of INPUT_STEP_DEG, so that every group's finish falls on the 1° certificate's grid
        input_deg = math.ceil(math.degrees(want / r) / INPUT_STEP_DEG) * INPUT_STEP_DEG
        travel = r * math.radians(input_deg)
        for sign in (1.0, -1.0):
            m = sign * m0
            made = tuple(replace(s, finish_deg=input_deg * s.finish_t / last, arm_mm=0.0) for s in sliders)
            probe = Mechanism("cam", ((0.0, 0.0),), input_deg, 1, made, slide=tuple(map(float, m)), pitch_mm=r)
            if max(pressure_deg(probe, s, *_search_profile(probe, s)) for s in made) > PRESSURE_LIMIT_DEG:
                continue
            arms = _arms(probe, stack)
            if arms is None:
                continue
            made = tuple(replace(s, arm_mm=a) for s, a in zip(made, arms))
            probe = replace(probe, sliders=made)
            from pipeline.geom.mechanism.check import motion_table, thetas

            th = thetas(probe)
            rects = plate_rects(probe, stack, th, motion_table(probe, th))
            for side in (1, -1):
                p = pinion_at(rects[-1] if side > 0 else rects[0], m, side, travel)
                if p is None:
                    continue
                # the contact point moves with the plate: the pinion turns cw on the e1-high edge
                yield replace(probe, shafts=(tuple(map(float, p)),), sense=-side)


def _search_profile(mech, s):
    th = np.linspace(0.0, mech.input_deg, int(round(mech.input_deg * mech.pitch_mm * math.pi / 180.0
                                                     / SEARCH_STEP_MM)) + 1)
    return th, kin.ramped_s(s.stroke_mm, s.finish_deg, th)


def _arms(mech, stack):
    """Per slider an arm (mm) from ``ARMS_MM`` such that every two slots keep
    :func:`slot_need` apart and every two arms (capsules of the carriage's radius, in
    the band under the base plate) keep the clearance, at every step; None if the
    search finds none within ``MAX_NODES``."""
    from scipy.spatial import cKDTree

    from pipeline.geom.mechanism.check import _seg_seg

    sl = list(mech.sliders)
    th, _ = _search_profile(mech, sl[0])
    rods = {s.index: np.asarray(s.tight)[None, :] + kin.ramped_s(s.stroke_mm, s.finish_deg, th)[:, None] * np.asarray(s.u)[None, :]
            for s in sl}
    off = plate_offset(mech, th)
    slots, trees = {}, {}
    for s in sl:
        for a in ARMS_MM:
            line = rods[s.index] + a * np.asarray(s.u)[None, :] - off
            slots[(s.index, a)] = line
            trees[(s.index, a)] = cKDTree(line)
    boxes = {k: (v.min(axis=0), v.max(axis=0)) for k, v in slots.items()}
    memo = {}

    def fits(i, ai, j, aj):
        key = (i, ai, j, aj)
        if key in memo:
            return memo[key]
        si, sj = sl[i], sl[j]
        need = slot_need(replace(si, arm_mm=ai), replace(sj, arm_mm=aj), stack)
        (lo_a, hi_a), (lo_b, hi_b) = boxes[(si.index, ai)], boxes[(sj.index, aj)]
        ok = True
        if not (np.any(lo_a - need > hi_b) or np.any(lo_b - need > hi_a)):
            ok = float(trees[(sj.index, aj)].query(slots[(si.index, ai)])[0].min()) >= need
        if ok:
            ri, rj = rods[si.index], rods[sj.index]
            gap = _seg_seg(ri, ri + ai * np.asarray(si.u)[None, :], rj, rj + aj * np.asarray(sj.u)[None, :])
            ok = float(gap.min()) >= 2 * stack.carriage_r + stack.clearance
        memo[key] = ok
        return ok

    nodes = [0]

    def place(k, chosen):
        if k == len(sl):
            return chosen
        for a in ARMS_MM:
            nodes[0] += 1
            if nodes[0] > MAX_NODES:
                return None
            if all(fits(j, chosen[j], k, a) for j in range(k)):
                got = place(k + 1, chosen + [a])
                if got is not None:
                    return got
        return None

    return place(0, [])


def guide_paths(mech, q):
    """A guide column at world ``q`` runs through the plate (plate frame) from ``q`` to
    ``q − travel·m``: (start, end)."""
    t = float(travel_mm(mech, np.array([mech.input_deg]))[0])
    q = np.asarray(q, dtype=np.float64)
    return q, q - t * np.asarray(mech.slide)


def slot_regions(mech, stack, th, table):
    """[(slider, region)] of the pin slots in the plate's frame (θ = 0)."""
    from shapely.geometry import LineString

    def centreline(s):
        # on the grid, then simplified within a grid step: where the pin dwells its samples
        # coincide to the last bits, and a segment between them would point anywhere
        pts = snap(slot_line(mech, s, th, table[s.index][1]))
        return LineString([tuple(p) for p in pts]).simplify(GRID_MM)

    return [(s, snap_region(centreline(s).buffer(pin_radius(s, stack) + stack.clearance / 2, quad_segs=16)))
            for s in mech.sliders]


def guide_slot(mech, q, stack):
    from shapely.geometry import LineString

    a, b = guide_paths(mech, q)
    return snap_region(LineString([tuple(a), tuple(b)]).buffer(GUIDE_R_MM + stack.clearance / 2, quad_segs=16))
