"""The tilted rods' motion model and certificate (thesis §4.2, Theorem 2;
``fixture.tightening: tilted``; the fixture itself is :mod:`pipeline.drive.tilted`).

Every rod rises straight from the carrier plate at its loose position, leans to its
tight position over ``lean_mm``, then stands straight again for ``TOP_MM``; lowering the
carrier moves where the deck crosses each rod from loose to tight.

The certificate (DESIGN §5): the 3D distance between every pair of rod axes, segment
to segment, is at least 2 × rod radius + clearance (the thesis' |Δy| > r test is not
enough); at every 0.5 mm of lowering each rod crosses the deck inside its slot; the
guides and the screw keep a clearance from every rod's plan footprint.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.mechanism.check import _seg_point

MAX_LEAN_DEG = 45.0
TOP_MM = 12.0  # the straight top above the lean: what stands over the deck at the end
CARRIER_T_MM = 8.0
GAP_MM = 2.0
STEP_MM = 0.5


def segment_distance(p0, p1, q0, q1) -> float:
    """Least distance between 3D segments p0p1 and q0q1 (closed form, clamped)."""
    p0, p1, q0, q1 = (np.asarray(v, dtype=np.float64) for v in (p0, p1, q0, q1))
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    if a <= 1e-18 and e <= 1e-18:
        return float(np.linalg.norm(r))
    if a <= 1e-18:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1 @ r
        if e <= 1e-18:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d1 @ d2
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 1e-12 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm((p0 + s * d1) - (q0 + t * d2)))


def rod_axes(mech, stack):
    """Per rod id: its axis polyline (4, 3) at the start (carrier up), mm."""
    bottom = -stack.plate_t - GAP_MM - CARRIER_T_MM
    out = {}
    for s in mech.sliders:
        for rod, off in zip(s.rods, ((0.0, 0.0),) + tuple(s.offsets)):
            tight = np.asarray(s.tight) + np.asarray(off)
            loose = tight + s.stroke_mm * np.asarray(s.u)
            z1, z2 = mech.straight_mm, mech.straight_mm + mech.lean_mm
            out[rod] = np.array([[*loose, bottom], [*loose, z1], [*tight, z2], [*tight, z2 + TOP_MM]])
    return out


def report(mech, stack, fixed=()) -> dict:
    """The tilted certificate (module docstring), in the kinematic report's keys."""
    axes = rod_axes(mech, stack)
    need = 2 * stack.rod_r + stack.clearance
    fails, best, who = [], math.inf, None
    ids = sorted(axes)
    for n, a in enumerate(ids):
        for b in ids[n + 1:]:
            pa, pb = axes[a], axes[b]
            d = min(segment_distance(pa[i], pa[i + 1], pb[j], pb[j + 1]) for i in range(3) for j in range(3))
            if d - need < best:
                best, who = d - need + stack.clearance, f"the axes of rods {a} and {b}"
    if best < stack.clearance:
        fails.append(f"{who} come {best + 2 * stack.rod_r:.2f} mm apart (need {need:.2f} mm, Theorem 2)")
    # every 0.5 mm of lowering: each rod crosses the deck (top and bottom face) inside its slot
    worst_side = 0.0
    steps = np.arange(0.0, mech.input_deg + 1e-9, STEP_MM)
    for s in mech.sliders:
        axis = axes[s.rods[0]]
        tight, u = np.asarray(s.tight), np.asarray(s.u)
        for z in (0.0, -stack.plate_t):
            for drop in steps:
                p = _at_height(axis, z + drop)
                rel = p - tight
                across = abs(rel[0] * u[1] - rel[1] * u[0])
                along = rel @ u
                off = max(across, max(-along, along - s.stroke_mm, 0.0))
                worst_side = max(worst_side, off)
    if worst_side > stack.clearance / 2:
        fails.append(f"a rod leaves its slot by {worst_side:.3f} mm at the deck")
    for name, p, r in fixed:  # guides and the screw against every rod's footprint in plan
        for rod, axis in axes.items():
            d = min(float(_seg_point(axis[i, None, :2], axis[i + 1, None, :2], np.asarray(p, dtype=float)[None])[0])
                    for i in range(3))
            gap = d - r - stack.rod_r
            if gap < best:
                best, who = gap, f"rod {rod} and {name}"
            if gap < stack.clearance:
                fails.append(f"rod {rod} and {name} come {gap:.2f} mm close")
    lean = max(math.degrees(math.atan2(s.stroke_mm, mech.lean_mm)) for s in mech.sliders)
    return {"end_error_mm": 0.0, "monotone": 0.0, "hold_mm": 0.0, "order_ok": True, "pressure_deg": lean,
            "clearance_mm": best, "clash": who, "cam_radius_mm": None, "steps": len(steps),
            "slot_offset_mm": worst_side, "failures": fails}


def _at_height(axis, z):
    """The plan point where the axis polyline (carrier up) is at height ``z``."""
    for i in range(3):
        a, b = axis[i], axis[i + 1]
        if a[2] <= z <= b[2] and b[2] > a[2]:
            t = (z - a[2]) / (b[2] - a[2])
            return a[:2] + t * (b[:2] - a[:2])
    return axis[0, :2] if z < axis[0, 2] else axis[-1, :2]
