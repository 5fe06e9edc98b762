"""The drive's bought parts (item, quantity, spec): rods cut to length, pins, the motor
sized from the torque, screws, belts and pulleys, and the string's end weights."""

from __future__ import annotations

import math

from pipeline.geom.mechanism import check as ck
from pipeline.geom.mechanism import slide

TORQUE_MARGIN = 2.0
NEMA17_TORQUE_NM = 0.40  # a 48 mm NEMA 17's holding torque
RUN_SECONDS = 20.0  # the tightening's duration the motor speed is given for


def hardware(mech, rod_len, stack, fixture, torque_nm, schedule, fixed, mount_bottom=0.0):
    """Bought parts: (item, quantity, spec); ``torque_nm`` the motor's (with its margin)."""
    out = []
    d = 2 * stack.rod_r
    lengths = {}
    for r, length in rod_len.items():
        key = math.ceil(length / 5.0) * 5.0
        lengths[key] = lengths.get(key, 0) + 1
    for key, n in sorted(lengths.items()):
        out.append(("steel rod", n, f"⌀{d:g} mm × {key:g} mm, ground (h6), ends chamfered"))
    if mech.kind == "linkage":
        pins = {}
        for s in mech.sliders:
            length = stack.disc_t + (stack.link_t + stack.gap if ck.is_stacked(mech) else
                                     stack.layer_top(s.layer) - stack.disc_top(len(mech.sliders)))
            key = math.ceil(length / 2.0) * 2.0
            pins[key] = pins.get(key, 0) + 1
        for key, n in sorted(pins.items()):
            out.append(("dowel pin (crank pin)", n, f"⌀{2 * stack.pin_r:g} mm × {key:g} mm, steel"))
        out.append(("e-clip", 2 * len(mech.sliders), f"for ⌀{2 * stack.pin_r:g} mm pins and ⌀{d:g} mm rod ends"))
    if mech.slide:
        armed = sum(1 for s in mech.sliders if s.arm_mm)
        if armed:
            length = math.ceil((stack.collar_h + stack.gap + stack.link_t) / 2.0) * 2.0
            out.append(("dowel pin (cam pin)", armed, f"⌀{2 * stack.pin_r:g} mm × {length:g} mm, steel, pressed "
                        "into its arm, riding in the cam plate's slot"))
        guides = sum(1 for n, _, _ in fixed if n.startswith("guide"))
        stands = sum(1 for n, _, _ in fixed if n.startswith(slide.STAND_PREFIX))
        if guides > stands:
            out.append(("M3 × 12 screw", guides - stands, "flanged guide columns to plate (the cam plate rests on "
                        "their flanges)"))
        if stands:
            out.append(("M3 × 25 screw", stands, "through the plate and a guide column into the stand under it "
                        "(the cam plate rests on the stands)"))
    if mech.kind != "passive":
        tq = torque_nm
        speed = mech.input_deg / 360.0 / RUN_SECONDS * 60.0
        ratio = max(1, math.ceil(tq / NEMA17_TORQUE_NM))
        motor = "NEMA 17 stepper, 48 mm, 5 mm D-shaft" if fixture.drive_shaft == "d-shaft-5" else \
            "hobby servo (metal gears), 25T horn"
        spec = f"{motor}; needs {tq:.3f} N·m (×{TORQUE_MARGIN:g} margin) over {mech.input_deg:g}° at {speed:.2f} rpm"
        if ratio > 1 and fixture.drive_shaft == "d-shaft-5":
            spec += f"; with a {ratio}:1 planetary gearbox"
        out.append(("motor", 1, spec))
        out.append(("M3 × 8 screw", 4, "motor to its mount"))
        out.append(("M3 × 12 screw", sum(1 for n, _, _ in fixed if n.startswith("mount")), "mount columns to plate"))
        if len(mech.shafts) > 1:
            idle = len(mech.shafts) - 1
            out.append(("GT2 pulley, 20 teeth, 5 mm bore", len(mech.shafts), "one per shaft (1:1, all turn together)"))
            out.append(("625ZZ ball bearing (5 × 16 × 5 mm)", idle, "one per idle shaft, in its mount"))
            lengths = {}
            for s in mech.sliders[1:] if len(mech.sliders) == len(mech.shafts) else ():
                top = stack.level_disc_top(s.layer) if ck.is_stacked(mech) else stack.disc_top(len(mech.sliders))
                key = math.ceil((top - mount_bottom + 20.0) / 5.0) * 5.0  # through the mount, the pulley below
                lengths[key] = lengths.get(key, 0) + 1
            for key, n in sorted(lengths.items()):
                out.append(("steel shaft", n, f"⌀5 mm × {key:g} mm, with a flat for the crank and the pulley"))
            out.append(("GT2 timing belt, closed loop", 1, f"length {_belt_mm(mech.shafts):.0f} mm or the next size up"))
    out.append(("M3 × 12 screw", sum(1 for n, _, _ in fixed if n.startswith("leg")) or 4, "legs to plate"))
    tension = float(fixture.end_tension_n)
    out.append(("weight (or constant-force spring)", 2, f"{tension / 9.81 * 1000:.0f} g ({tension:g} N) on each "
                f"string end; pull length {schedule[0][1] - schedule[-1][1]:.1f} mm in all"))
    return out


def _belt_mm(shafts) -> float:
    from shapely.geometry import MultiPoint

    hull = MultiPoint([tuple(p) for p in shafts]).convex_hull
    r = 6.4  # a 20-tooth GT2 pulley's pitch radius
    return float(hull.length if hull.geom_type != "Point" else 0.0) + 2 * math.pi * r
