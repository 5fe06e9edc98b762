"""The fit-test coupon: a small print that checks the fits before the big parts (issue #14).

Three parts, printed flat with every knot that prints anything (the arrangement
fixture, its air accessories or the tightening drive):

* ``fit-coupon`` — a plate ``plate`` mm thick (the body's print pose; x right, y up,
  its corner at the origin) holding, from the bottom edge up:

  - **rod holes**, ``len(STEPS_MM)`` of them, left to right from the tightest: hole k
    (1-based) is cut as the arrangement cuts its rod holes (:mod:`pipeline.arrangement.solids`:
    a ``ROD_HOLE_SEGMENTS``-gon circumscribing the circle of radius rod radius +
    clearance) with clearance ``tolerance.clearance_mm + STEPS_MM[k − 1]``, and **k dots**
    are engraved below it (two columns). So hole 1 is the tightest and the hole with
    ``STEPS_MM.index(0.0) + 1`` dots is the current setting;
  - a **track slot**, ``SLOT_LENGTH_MM`` long, cut by the drive's rule
    (:func:`pipeline.drive.parts.track_slot`: rod diameter + clearance wide);
  - a **channel**, the knot's square channel (side ``channel_mm``) ``CHANNEL_LENGTH_MM``
    long, open on top and at both ends, its floor flush with the plate's top so the
    string can be laid in and pulled through (left out for a spool plan, which prints
    no channel);
  - on the right, a **key slot** (the arrangement's alignment rib ``RIB`` grown by the
    clearance, as deep as the rib plus the clearance) and a **dovetail socket** at the
    right edge (the tile joints' ``TAB``, without clearance, as the tiles are cut).

* ``fit-coupon-slider`` — the drive's slider carriage (a disc of
  ``fixture.slider_carriage_mm``, ``fixture.slider_height_mm`` tall) with a pin of the
  rod's diameter standing on it (an inscribed polygon: never wider than the rod), as
  long as the plate is thick: turned over, the pin runs in the slot with the drive's
  clearance and the carriage rides on the plate.
* ``fit-coupon-dovetail`` — a small tile with the dovetail tab on its left edge (it goes
  into the socket from above) and the alignment rib on its top (turned over, it drops
  into the key slot).

Each part's ``assembly_transform`` takes it from its print pose to its place on the
body (the body's print pose is the assembly frame): the slider turned over with its pin
at the slot's left end, the tile with its tab in the socket. Everything is in mm, on
the grid (:mod:`pipeline.geom.solid`). :func:`fit_instructions` says how to read it.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.artifacts import Part
from pipeline.fits import RIB, ROD_HOLE_SEGMENTS, TAB
from pipeline.geom.grid import GRID_MM, snap, snap_float

STEPS_MM = (-0.1, 0.0, 0.1, 0.2)  # rod-hole clearance over tolerance.clearance_mm, tightest first
PLATE_MIN_MM = 3.0  # the body's least thickness (the rod holes' and the slot's length)
CHANNEL_LENGTH_MM = 25.0
SLOT_LENGTH_MM = 20.0  # outer length, round ends included
DOT_MM, DOT_PITCH_MM, DOT_DEPTH_MM = 1.4, 2.8, 0.6  # engraved marks: 1.4 mm of wall between two
DOT_SEGMENTS, PIN_SEGMENTS = 16, 64
TILE_MM = 8.0  # the dovetail tile's width behind its tab
DELTA = 0.5  # cutters overshoot the faces they open through
ROLE = "fit-test"
COLOURS = {"fit-coupon": "#e8c547", "fit-coupon-slider": "#d9822b", "fit-coupon-dovetail": "#5a9e6f"}


def coupon_dimensions(fixture: dict, tolerance, channel_mm=None, printer=None) -> dict:
    """The coupon's named dimensions and positions, mm (module docstring).

    Parameters
    ----------
    fixture : Fixture (pipeline.params)
        ``rod_diameter_mm``, ``slider_carriage_mm``, ``slider_height_mm`` and, when
        ``channel_mm`` is None, ``channel_mm``.
    tolerance : Tolerance
        ``clearance_mm`` (the fits) and ``min_wall_mm`` (every wall is two of them).
    channel_mm : float, optional
        The channel the knot prints (the arrangement's); 0 for none (a spool plan).

    Returns
    -------
    dict
        ``plate`` (thickness), ``size`` (x, y of the body), ``holes`` [(clearance,
        radius, (x, y))], ``dots`` [(x, y)], ``slot`` ((x, y) ends of its centreline,
        half width), ``pin_r``, ``carriage_r``, ``carriage_h``, ``channel`` (x0, y0, x1,
        y1 of its walls' block, side, floor z) or None, ``key_slot`` (x0, y0, x1, y1,
        depth), ``rib`` (w, l, h), ``socket_y``, ``tile`` (w, h).

    Raises
    ------
    ValueError
        When the tightest hole would have no size (a clearance below −rod radius).
    """
    rod_r = float(fixture.rod_diameter_mm) / 2
    clr, wall = float(tolerance.clearance_mm), float(tolerance.min_wall_mm)
    c = float(fixture.channel_mm if channel_mm is None else channel_mm)
    gap = 2 * wall  # between features and from the edges
    rw, rl, rh = RIB
    root, tip, depth = TAB
    plate = max(PLATE_MIN_MM, rh + clr + wall + 0.5, DOT_DEPTH_MM + 2 * wall)
    from pipeline import fits

    radii = [fits.hole_radius(2 * rod_r, 2 * (clr + s), printer) for s in STEPS_MM]  # the arrangement's rule
    if min(radii) <= wall / 2:
        raise ValueError(f"the tightest fit-test hole would be {2 * min(radii):.2f} mm across")
    from pipeline.geom.solid import circle_reach

    reach = circle_reach(max(radii), ROD_HOLE_SEGMENTS)
    marks = DOT_MM + DOT_PITCH_MM  # a 2 × 2 block of dots
    pitch = max(2 * reach, marks) + gap
    hole_y = gap + marks + gap + reach
    holes = [(clr + s, r, (gap + reach + k * pitch, hole_y)) for k, (s, r) in enumerate(zip(STEPS_MM, radii))]
    dots = [(x + (i % 2 - 0.5) * DOT_PITCH_MM, gap + marks - DOT_MM / 2 - (i // 2) * DOT_PITCH_MM)
            for k, (_, _, (x, _)) in enumerate(holes) for i in range(k + 1)]
    half = rod_r + clr / 2
    carriage_r = float(fixture.slider_carriage_mm) / 2
    slot_y = hole_y + reach + gap + half
    slot = ((gap + half, slot_y), (gap + SLOT_LENGTH_MM - half, slot_y), half)
    top = slot_y + max(half, carriage_r) + gap  # the carriage clears the channel's wall
    channel = (0.0, top, CHANNEL_LENGTH_MM, top + c + 2 * gap, c, plate) if c > 0 else None
    size_y = channel[3] if channel else slot_y + half + gap
    # the plate is an L: a band along the bottom edge (holes, key slot, socket) and a
    # column on the left (slot, channel) — no plate where nothing is tested
    band_y = max(hole_y + reach + gap, gap + rl + 2 * clr + gap, tip + 2 * gap)
    column_x = max(gap + SLOT_LENGTH_MM + gap, CHANNEL_LENGTH_MM if channel else 0.0)
    kx0 = max(holes[-1][2][0] + reach, column_x - gap) + gap
    key_slot = (kx0, gap, kx0 + rw + 2 * clr, gap + rl + 2 * clr, rh + clr)
    size_x = key_slot[2] + gap + depth
    # positions on the grid, so that mating faces (the tab and its socket) meet exactly;
    # the radii and clearances stay as stated (the cutters circumscribe them)
    on = {"plate": plate, "size": (size_x, size_y), "band_y": band_y, "column_x": column_x,
          "holes": [(c_, r, tuple(snap(xy))) for c_, r, xy in holes], "dots": dots, "slot": slot,
          "channel": channel, "key_slot": key_slot, "socket_y": band_y / 2, "tile": (TILE_MM, rl + 2 * wall)}
    out = {k: _on_grid(v) if k not in ("holes", "slot") else v for k, v in on.items()}
    out["slot"] = (tuple(snap(slot[0])), tuple(snap(slot[1])), half)
    out.update({"pin_r": rod_r, "carriage_r": carriage_r, "carriage_h": float(fixture.slider_height_mm),
                "rib": (rw, rl, rh), "clearance": clr, "rod_r": rod_r, "wall": wall,
                "compensation": fits.compensation(printer)})
    return out


def _on_grid(value):
    """A number, or nested tuples and lists of numbers, snapped to the grid (None kept)."""
    if value is None:
        return None
    if isinstance(value, (tuple, list)):
        return type(value)(_on_grid(x) for x in value)
    return snap_float(value)


def coupon_parts(fixture: dict, tolerance, channel_mm=None, printer=None) -> tuple:
    """The coupon's Parts, each a closed mesh in print pose (module docstring):
    ``fit-coupon``, ``fit-coupon-slider``, ``fit-coupon-dovetail``. Arguments as
    :func:`coupon_dimensions`. Pure: the same arguments give the same arrays."""
    from pipeline.geom import solid as so

    d = coupon_dimensions(fixture, tolerance, channel_mm, printer)
    t = d["plate"]
    (ax, ay), _, _ = d["slot"]
    o, ch = _slider_axis(d), d["carriage_h"]
    # the slider turned over (180° about x): its pin, at (o, o) in print pose, into the slot's left end
    slider_pose = so.transform_matrix(rotation_deg_about_x=180.0, translate=(ax - o, ay + o, ch + t))
    tile_pose = so.transform_matrix(translate=(d["size"][0] - TAB[2], d["socket_y"] - d["tile"][1] / 2, 0.0))
    return (_part("fit-coupon", _body(d), np.eye(4)), _part("fit-coupon-slider", _slider(d), slider_pose),
            _part("fit-coupon-dovetail", _tile(d), tile_pose))


def _part(name, solid, pose) -> Part:
    from pipeline.geom import solid as so

    v, t = so.arrays(solid)
    return Part(name=name, role=ROLE, colour=COLOURS[name], vertices=v, triangles=t,
                assembly_transform=tuple(tuple(round(float(x), 9) + 0.0 for x in row) for row in pose),
                removal_order=0, moves=(), piece=name)


def _body(d):
    """The coupon's plate: the channel's block on it, then every hole, slot and mark cut."""
    from shapely.geometry import Polygon, box

    from pipeline.geom import solid as so

    t, (X, Y) = d["plate"], d["size"]
    solids = [so.box(0.0, 0.0, 0.0, X, d["band_y"], t), so.box(0.0, 0.0, 0.0, d["column_x"], Y, t)]
    cutters = [so.prism([so.circle(xy, r, ROD_HOLE_SEGMENTS)], -DELTA, t + DELTA) for _, r, xy in d["holes"]]
    cutters += [so.prism([so.circle(xy, DOT_MM / 2, DOT_SEGMENTS)], t - DOT_DEPTH_MM, t + DELTA) for xy in d["dots"]]
    from pipeline.drive.parts import track_slot

    a, b, _ = d["slot"]
    cutters.append(so.prism([track_slot(a, b, d["rod_r"], d["clearance"])], -DELTA, t + DELTA))
    if d["channel"]:
        x0, y0, x1, y1, c, floor = d["channel"]
        solids.append(so.box(x0, y0, 0.0, x1, y1, floor + c))
        mid = (y0 + y1) / 2
        cutters.append(so.box(x0 - DELTA, mid - c / 2, floor, x1 + DELTA, mid + c / 2, floor + c + DELTA))
    kx0, ky0, kx1, ky1, depth = d["key_slot"]
    cutters.append(so.box(kx0, ky0, t - depth, kx1, ky1, t + DELTA))
    root, tip, tab_depth = TAB
    ys = d["socket_y"]  # the socket: the tab's outline with its root on the right edge, and past it
    socket = Polygon([(X, ys - root / 2), (X - tab_depth, ys - tip / 2), (X - tab_depth, ys + tip / 2),
                      (X, ys + root / 2)]).union(box(X - 0.01, ys - root / 2, X + DELTA, ys + root / 2))
    cutters.append(so.prism([socket], -DELTA, t + DELTA))
    return so.union(solids) - so.union(cutters)


def _slider(d):
    """The carriage disc on the bed and the pin (the rod's diameter, inscribed) on it."""
    from pipeline.geom import solid as so

    cr, ch, t = d["carriage_r"], d["carriage_h"], d["plate"]
    o = (_slider_axis(d),) * 2
    disc = so.prism([so.circle(o, cr, PIN_SEGMENTS)], 0.0, ch)
    pin = so.prism([inscribed_circle(o, d["pin_r"], PIN_SEGMENTS)], ch - DELTA, ch + t)
    return so.union([disc, pin])


def _tile(d):
    """The dovetail tile: the tab's tip at x = 0, its root on the tile at x = TAB depth,
    the alignment rib standing on the tile's top along y."""
    from shapely.geometry import Polygon

    from pipeline.geom import solid as so

    t, (w, h) = d["plate"], d["tile"]
    root, tip, depth = TAB
    rw, rl, rh = d["rib"]
    # the socket's outline exactly (root at the tile's edge), its flanks run on into the tile
    taper = (tip - root) / (2 * depth) * (depth + DELTA)
    tab = Polygon([(depth + DELTA, h / 2 - tip / 2 + taper), (0.0, h / 2 - tip / 2), (0.0, h / 2 + tip / 2),
                   (depth + DELTA, h / 2 + tip / 2 - taper)])
    xm = depth + w / 2
    return so.union([so.box(depth, 0.0, 0.0, depth + w, h, t), so.prism([tab], 0.0, t),
                     so.box(xm - rw / 2, h / 2 - rl / 2, t - DELTA, xm + rw / 2, h / 2 + rl / 2, t + rh)])


def _slider_axis(d) -> float:
    """x = y of the slider's axis in print pose: its disc's polygon starts at the origin."""
    from pipeline.geom.solid import circle_reach

    return snap_float(circle_reach(d["carriage_r"], PIN_SEGMENTS))


def inscribed_circle(centre, radius: float, segments: int) -> np.ndarray:
    """(segments, 2) CCW polygon inscribed in the circle (mm), on the grid: its corners
    lie on the circle less a grid cell, so a pin cut from it is never wider than the
    circle (the opposite of :func:`pipeline.geom.solid.circle`, meant for holes)."""
    k = np.arange(segments) * (2 * math.pi / segments)
    r = radius - GRID_MM
    return snap(np.column_stack([centre[0] + r * np.cos(k), centre[1] + r * np.sin(k)]))


def fit_instructions(fixture: dict, tolerance, channel_mm=None, string_mm=None, printer=None) -> list:
    """How to read the coupon, one sentence per line, for the assembly sheet and the
    build README (arguments as :func:`coupon_dimensions`; ``string_mm``: the string's
    diameter, named in the channel's line when given)."""
    d = coupon_dimensions(fixture, tolerance, channel_mm, printer)
    rod = 2 * d["rod_r"]
    clr = d["clearance"]
    current = STEPS_MM.index(0.0) + 1 if 0.0 in STEPS_MM else None
    holes = ", ".join(f"hole {k} {2 * r:.2f} mm (clearance {c:.2f})" for k, (c, r, _) in enumerate(d["holes"], 1))
    lines = [
        "Print the fit coupon (parts/fit-coupon.stl, fit-coupon-slider.stl, fit-coupon-dovetail.stl) first, "
        "with the settings of the big parts: a small print that tells which fits to set before the long ones.",
        f"Rod holes, left to right, tightest first: hole k has k dots engraved below it: {holes}"
        + (f"; hole {current} is the current tolerance.clearance_mm = {clr:g} mm." if current else "."),
        f"Every hole for a bought part is cut {d['compensation']:g} mm wider than its fit asks "
        "(printer.hole_compensation_mm), for the undersize of small printed holes: measure a hole with a drill "
        "shank or caliper; if it comes out smaller than stated by δ, raise printer.hole_compensation_mm by δ "
        "(larger: lower it) and rebuild.",
        f"Push a {rod:g} mm rod through each hole. Set tolerance.clearance_mm to the clearance of the tightest "
        "hole it slides through without force; if it slides through hole 1 freely, go lower; if it passes none, "
        f"go higher than {d['holes'][-1][0]:.2f} mm.",
        f"Slot: turn the slider over and put its pin in the slot ({rod + clr:.2f} mm wide, {rod:g} mm pin: the "
        "drive's tracks). It must run end to end under a finger without binding; if it binds, raise "
        "tolerance.clearance_mm by 0.1 mm.",
        f"Key: turn the dovetail piece over; its rib ({d['rib'][0]:g} × {d['rib'][1]:g} mm) must drop into the key "
        "slot and lift out again: so do the pieces' alignment ribs; if it sticks, raise tolerance.clearance_mm.",
        "Dovetail: push the tab down into the notch at the right edge. It is cut without clearance, as the tiles "
        "of a large piece are, which are glued: a firm push or light sanding is right.",
    ]
    if d["channel"]:
        string = f"the {string_mm:g} mm string" if string_mm else "the string"
        lines.append(f"Channel: lay {string} in the {d['channel'][4]:g} mm channel and pull it through; it must "
                     "run without catching, as it must through the fixture.")
    return lines
