"""Powered rods (thesis §4.4, the Ruyi fix): a rod where the layout's capstan estimate
leaves the string too little tension (below ``fixture.min_tension_ratio`` of the end
tension: ``Layout.low_tension_rods``) is spun by a motor of its own, so that it carries
tension on to the string's inner segments rather than holding it back.

A powered stationary rod turns in a 606ZZ bearing pressed into the base plate; under
the plate a rigid coupler joins its lower end to an N20 gear motor's shaft, and a
printed bracket — a disc holding the motor's face, on two columns screwed to the
plate's underside — holds the motor on the rod's axis. The bracket is a fixed part
under the plate like a mount's column: the mechanism's moving parts must clear it
(:func:`pipeline.geom.mechanism.check.fixed_clearance`), and so must the columns and legs.

A rod on a slider cannot carry its motor along the track here: such a rod is named in
the drive's notes (turn it by hand, or change the layout so that a stationary rod
takes the wrap).
"""

from __future__ import annotations

import numpy as np

BEARING_OD_MM = 17.0  # 606ZZ: 6 × 17 × 6 mm
COUPLER_MM = (12.5, 20.0)  # rigid coupler 3 → 6 mm: diameter, length
BRACKET_R_MM = 13.0  # the bracket's disc, and its reach in plan (the motor's 12 × 10 mm body is inside it)
BRACKET_T_MM = 4.0
COLUMN_R_MM = 3.5
COLUMN_AT_MM = 9.5  # the two columns, either side of the axis along x
N20_SCREWS_MM = 9.0  # the gearbox face's two M1.6 holes
N20_BOSS_MM = 4.5  # the clearance around its shaft's boss
FIXED_PREFIX = "powered rod"


def seats(layout, stationary) -> tuple:
    """((rod id, (x, y)), ...) of the stationary rods the layout flags, and the notes on
    the flagged rods that ride sliders."""
    low = set(layout.low_tension_rods)
    out = tuple((r, tuple(map(float, stationary[r]))) for r in sorted(low) if r in stationary)
    moving = sorted(r for r in low if r not in stationary)
    notes = [f"rod {r} carries less than the set share of the end tension but rides a slider, where no motor is "
             "built: spin it by hand while the drive runs" for r in moving]
    return out, notes


def seats_in(fixed) -> tuple:
    """The powered rods' seats ((rod id, (x, y)), ...) named in a drive's fixed parts."""
    return tuple((int(n.split()[-1]), tuple(p)) for n, p, _ in fixed if n.startswith(FIXED_PREFIX))


def fixed_items(powered) -> list:
    """The brackets as fixed parts (name, (x, y), radius mm) for the clearance checks."""
    return [(f"{FIXED_PREFIX} {r}", p, BRACKET_R_MM) for r, p in powered]


def clash(fixed, mech, stack):
    """What keeps the brackets from their places, or None: a column or leg (or another
    bracket) standing on one, or a bracket's screw hole in a track's slot."""
    from pipeline.geom.mechanism.check import _seg_point
    from pipeline.drive.mounts import screw_reach

    brackets = [(n, np.asarray(p), r) for n, p, r in fixed if n.startswith(FIXED_PREFIX)]
    for k, (name, p, r) in enumerate(fixed):
        for bn, bp, br in brackets:
            if bn != name and float(np.hypot(*(np.asarray(p) - bp))) < r + br + stack.clearance:
                return f"{name} stands on the motor bracket of {bn}"
    reach = screw_reach(stack)
    for bn, bp, _ in brackets:
        for q in column_points(bp):
            for s in mech.sliders:
                a = np.asarray(s.tight)[None, :]
                b = a + s.stroke_mm * np.asarray(s.u)[None, :]
                if float(_seg_point(a, b, np.asarray(q)[None, :])[0]) < reach:
                    return f"a screw of the motor bracket of {bn} falls in the track of slider {s.index}"
    return None


def column_points(p) -> list:
    c = np.asarray(p, dtype=np.float64)
    return [tuple(c + np.array([s * COLUMN_AT_MM, 0.0])) for s in (-1.0, 1.0)]


def plate_holes(powered, stack) -> list:
    """Holes through the base plate: the bearing's seat (pressed) and the bracket's two
    M3 clearance holes, per powered rod."""
    from pipeline.drive import parts as pp
    from pipeline.drive import prisms

    out = []
    for _, p in powered:
        out.append(prisms.circle(p, BEARING_OD_MM / 2 + stack.hole_comp / 2, 96))
        out += [prisms.circle(q, (pp.M3_CLEAR_MM + stack.hole_comp) / 2, 24) for q in column_points(p)]
    return out


def bracket_top(stack) -> float:
    """z (mm) of a bracket's disc top: the coupler's length under the plate, and a gap."""
    return -stack.plate_t - COUPLER_MM[1] - stack.gap


def parts(powered, stack) -> list:
    """One bracket per powered rod, printed disc down, columns up."""
    from pipeline.drive import prisms

    out = []
    top = bracket_top(stack)
    height = -stack.plate_t - top
    for r, p in powered:
        c = np.asarray(p)
        disc = prisms.circle(c, BRACKET_R_MM, 96).difference(prisms.circle(c, N20_BOSS_MM / 2 + stack.hole_comp / 2, 32))
        for s in (-1.0, 1.0):
            disc = disc.difference(prisms.circle(c + np.array([0.0, s * N20_SCREWS_MM / 2]), 0.9 + stack.hole_comp / 2, 16))
        cols = [prisms.circle(q, COLUMN_R_MM, 32).difference(prisms.circle(q, 1.25, 16)) for q in column_points(p)]
        for q in column_points(p):  # the screws' pilot holes run through the disc too
            disc = disc.difference(prisms.circle(q, 1.25, 16))
        out.append(prisms.footed_part(f"rod-motor-mount-{r}", "motor-mount", disc, BRACKET_T_MM, cols, height,
                                      top - BRACKET_T_MM))
    return out


def hardware(powered, stack) -> list:
    """The bought parts of the powered rods: (item, quantity, spec)."""
    n = len(powered)
    if not n:
        return []
    d = 2 * stack.rod_r
    return [("N20 gear motor", n, "6 V, about 30 rpm, 3 mm D-shaft: spins a powered rod (" +
             ", ".join(str(r) for r, _ in powered) + ")"),
            ("606ZZ ball bearing (6 × 17 × 6 mm)", n, "pressed into the base plate; the powered rod turns in it"),
            ("rigid shaft coupler", n, f"3 mm to ⌀{d:g} mm, ⌀{COUPLER_MM[0]:g} × {COUPLER_MM[1]:g} mm"),
            ("M3 × 10 screw", 2 * n, "motor brackets to plate"), ("M1.6 × 4 screw", 2 * n, "N20 motors to brackets")]


def notes(powered) -> list:
    if not powered:
        return []
    rods = ", ".join(str(r) for r, _ in powered)
    which = f"rod {rods} is" if len(powered) == 1 else f"rods {rods} are"
    return [f"{which} powered (the string's tension there falls below the set share): each turns in a bearing in "
            "the plate on its N20 motor; run the motors (turning the way the string leaves the rod toward the nearer "
            "end) while the drive tightens"]
