"""The numbered steps from printing to a tied knot, written from the stages' artifacts.

Shared by the PDF sheet and the build README, so the two never disagree. Each group is
(heading, [step text, ...]); steps are numbered through all groups by the caller. The
words come from the data the drawings use: the removal order and moves are the
arrangement's own (``Arrangement.removal_notes``), the threading steps the spool plan's,
the motion the drive's input range. All lengths in mm.
"""

from __future__ import annotations


def printing_steps(plates, coupon) -> list:
    """Print the plates (``plates``: [(file, [part, ...]), ...]) and check the fit first
    (``coupon``: (part names, estimated minutes), or None)."""
    out = []
    if coupon:
        names, minutes = coupon
        out.append(f"Print the fit-test coupon alone first ({', '.join(f'parts/{n}.stl' for n in names)}; about "
                   f"{minutes:.0f} min) and read it as 'Fit and tolerances' says; set tolerance.clearance_mm and "
                   "rebuild if the fits are off.")
    if plates:
        files = ", ".join(f for f, _ in plates)
        count = f"the {len(plates)} build plates" if len(plates) > 1 else "the build plate"
        out.append(f"Print {count} ({files}) with the print settings of the parts list; parts marked "
                   "'supports' need supports from the bed.")
        out.append("Clean the channel grooves, holes and slots of strings and elephant's foot; a rod, "
                   "dowel or slider must slide in its hole by hand.")
    return out


def arrangement_steps(arrangement) -> list:
    """Assemble the arrangement fixture around the string's channel, or follow the spool plan."""
    a = arrangement
    if a.variant == "spool":
        return ["No arrangement fixture is printed for this knot: the string is arranged by hand (or a robot's "
                "gripper) with the threading plan of section 3, step by step, around the rods of the "
                "tightening fixture."]
    six = a.variant == "six-piece"
    out = []
    if a.tiles_y:
        out.append("Join the tiles of each piece at their dovetails (numbered strip by strip from x = 0, and "
                   "from y = 0 within a strip): first each strip's tiles, then the strips; a drop of glue is optional.")
    elif a.tiles:
        out.append("Join the tiles of each piece at their dovetails (numbered from x = 0); a drop of glue is optional.")
    if six:
        out.append("Stand the rods in the tightening fixture at their loose positions; set the seat spacers on it "
                   "and lower the bottom halves (front and back) onto the spacers around the rods.")
        out.append("Lay the middle halves on them, closing the staircase cut through every rod, then the top halves.")
    else:
        out.append("Lay the bottom piece on the table, channel up; set the two middle pieces on it, their "
                   "stepped cut closed, keys in their slots; lay the top piece on them, channel down.")
    manifolds = sorted({p.piece for p in a.parts if p.role == "air-manifold"})
    if manifolds:
        out.append(f"Put the air manifold plate{'s' if len(manifolds) > 1 else ''} ({', '.join(manifolds)}) against "
                   "the block faces they fit, grooves to the block.")
    if a.bolts:
        out.append(f"Clamp the stack with the {len(a.bolts)} M3 bolts, a washer under each head and nut; tighten by hand "
                   "until the pieces close without a gap, no more.")
    fittings = [p.name for p in a.parts if p.role == "inlet-fitting"]
    if fittings:
        out.append(f"Press the inlet fitting{'s' if len(fittings) > 1 else ''} ({', '.join(fittings)}) against the "
                   "channel inlets and push the air tube onto each barb.")
    return out


def threading_steps(arrangement, string_diameter_mm: float) -> list:
    """Put the string in place: blow it through the channel, or follow the threading plan."""
    a = arrangement
    if a.variant == "spool":
        steps = a.spool.steps
        return [f"Follow the threading plan of section 3, steps {steps[0].index}–{steps[-1].index}: "
                f"{len(a.spool.strands)} strand{'s' if len(a.spool.strands) != 1 else ''}, "
                f"{a.spool.regrasps} regrasps of the spool, {a.spool.route_length_mm:.0f} mm of route."]
    ball = a.slider.diameter_mm if a.slider is not None else 0.0
    lead = f"the ⌀{ball:g} mm leading slider" if ball else "the leading slider"
    return [f"Tie {lead} to the end of the ⌀{string_diameter_mm:g} mm string and push both into the inlet fitting's "
            "bore.",
            "Open the air (0.5–1 bar) and feed the string in as the air carries the slider along the channel; "
            "the slider comes out at the outlet, with the string behind it.",
            "Pull the string through until equal tails hang out at both ends; close the air and take off the slider."]


def opening_steps(arrangement, drive) -> list:
    """Take the arrangement fixture apart in its order, by its moves: the string stays."""
    if arrangement.variant == "spool":
        return []
    seat = [n[0].upper() + n[1:] for n in drive.seat_notes]
    return seat + [n.split(". ", 1)[1] if n[:1].isdigit() and ". " in n else n for n in arrangement.removal_notes]


def tightening_steps(drive, layout) -> list:
    """Tighten: the drive's motion with the ends pulled, then take the knot off."""
    out = []
    if drive.mechanism == "none":
        if layout.pull_length_mm > 0.05:
            out.append(f"Pull both string ends evenly: {layout.pull_length_mm:.0f} mm of string come in as the knot "
                       "closes around its rods.")
        else:
            out.append("Pull both string ends evenly until the knot closes.")
    elif drive.mechanism == "tilted":
        out.append("Hang the weights of section 7 on the two string ends.")
        out += [n[0].upper() + n[1:] + "." for n in drive.notes if n not in drive.seat_notes]
    else:
        mech = drive.mech
        sense = "counter-clockwise" if mech.sense >= 0 else "clockwise"
        out.append("Hang the weights of section 7 on the two string ends.")
        if drive.mechanism == "passive":
            out.append("Let go of the sliders: the string's pull carries each to the closed end of its track.")
        else:
            out.append(f"Turn the input {mech.input_deg:g}° {sense} (seen from above), slowly: every slider runs "
                       "from its loose to its tight end stop" + (", in the layout's order" if len(layout.groups) > 1
                                                                 else "") + ".")
        out.append(f"{drive.pull_length_mm:.0f} mm of string come in over the motion.")
    off = "Lift the knot off the rod tops" if drive.mechanism != "none" else "Take the knot off the bottom piece"
    out.append(f"{off}, and dress it by pulling each part in turn.")
    return out


def drive_steps(drive) -> list:
    """Put the tightening fixture together from its parts, bottom up: the base plate and
    its legs, the stationary (and powered) rods, the sliders, then what moves them (the
    drive's parts and notes say which). The tilted fixture's steps are its notes, given
    with the tightening."""
    if drive.mechanism in ("none", "tilted"):
        return []
    names = [p.name for p in drive.parts]
    tiles = sum(1 for n in names if n.startswith("base-plate"))
    legs = sum(1 for n in names if n.startswith("leg-"))  # (a sliding cam's guide stands are its own step)
    first = (f"glue the {tiles} base-plate tiles together at their dovetails; " if tiles > 1 else "") + \
        f"screw the {legs} legs under the base plate (M3 × 12 from above)."
    out = [first[0].upper() + first[1:]]
    seats = {int(n.split()[-1]) for n, _, _ in drive.fixed if n.startswith("powered rod")}
    still = [r for r, _ in drive.stationary if r not in seats]
    if still:
        out.append(f"Press the stationary rods ({', '.join(map(str, still))}) into their holes, square to the plate.")
    if seats:
        out.append(f"Press a 606ZZ bearing into each powered rod's seat ({', '.join(map(str, sorted(seats)))}); "
                   "put the rod through it into its coupler, on the N20 motor held in its bracket under the plate.")
    arms = sum(1 for n in names if n.startswith("arm-"))
    out.append(f"Put each of the {len(drive.mech.sliders)} sliders' rods through its carriage, its track slot and "
               "its collar" + (" or arm" if arms else "") + " under the plate, the carriage at the track's open "
               "(loose) end.")
    if drive.mechanism == "passive":
        out.append("Nothing drives the sliders: check that each runs freely along its track to the end stop.")
        return out
    if drive.mechanism == "linkage":
        cranks = sum(1 for n in names if n.startswith("crank"))
        out.append(f"Pin each coupler to its crank disc and its slider (e-clips on the pins), the couplers in their "
                   f"layers from the plate down; the {cranks} crank disc{'s' if cranks > 1 else ''} on "
                   f"{'their shafts' if cranks > 1 else 'the motor shaft'}, turned to the start as the drive "
                   "preview shows them.")
    else:
        out += [n[0].upper() + n[1:] + "." for n in drive.notes if n not in drive.seat_notes
                and not n.startswith(("rod ", "rods "))]
    mounts = [n for n in names if n == "motor-mount" or n.startswith("shaft-mount")]
    out.append("Bolt the motor to its mount (M3 × 8) and screw the mount's columns under the plate (M3 × 12)"
               + (", then the other shaft mounts and the timing belt" if len(mounts) > 1 else "") + ".")
    return out


def all_steps(knot, layout, arrangement, drive, material, plates, coupon) -> list:
    """[(heading, [step, ...]), ...] from the print bed to a tied knot."""
    groups = [("Print", printing_steps(plates, coupon)),
              ("Assemble the tightening fixture", drive_steps(drive)),
              ("Assemble the arrangement" if arrangement.variant != "spool" else "Arrange the string",
               arrangement_steps(arrangement)),
              ("Put the string in" if arrangement.variant != "spool" else "Thread the string",
               threading_steps(arrangement, float(material.string_diameter_mm))),
              ("Open the fixture", opening_steps(arrangement, drive)),
              ("Tighten and take the knot off", tightening_steps(drive, layout))]
    return [(h, s) for h, s in groups if s]
