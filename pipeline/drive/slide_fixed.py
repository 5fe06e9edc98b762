"""Where the sliding cam's fixed parts stand (:mod:`pipeline.geom.mechanism.slide`): the guide
columns inside the plate, on paths through it clear of every slot, and the motor
mount's columns and the legs outside the plate's sweep, clear of the arms and tracks."""

from __future__ import annotations

import numpy as np

from pipeline.drive.mounts import grid_points, screw_reach
from pipeline.geom.mechanism.slide import (GUIDE_FLANGE_R_MM, GUIDE_GRID_MM, GUIDE_R_MM, GUIDES, PINION_MODULE_MM, STAND_PREFIX,
                                  frame_of,
                                  guide_paths, plate_polygon, plate_rects, slot_regions, sweep_polygon)
from pipeline.geom.grid import at_least, least_on_grid


def fixed_parts(mech, stack, stationary):
    """Guide columns (in the plate's guide slots), the motor mount's three columns around
    the pinion and four legs, all as (name, (x, y), radius mm); the mount columns and the
    legs stand outside the plate's sweep. None when there is no room."""
    from pipeline.geom.mechanism import check as ck

    th = ck.thetas(mech, 10.0)
    table = ck.motion_table(mech, th)
    fine = ck.thetas(mech)
    rects = plate_rects(mech, stack, fine, ck.motion_table(mech, fine))
    guides = _guides(mech, stack, rects, th, table, fine)
    if guides is None:
        return None
    rest = _mount_and_legs(mech, stack, stationary, rects, th, table)
    if rest is None:
        return None
    return tuple(guides + rest + _stands(mech, stack, guides, rest))


def _stands(mech, stack, guides, rest):
    """A stand under every guide column clear of the motor's mount (its plate and the
    motor's body) by a leg's radius, the clearance and 2 mm."""
    from shapely.geometry import Point

    from pipeline.drive import parts as pp

    cols = [p for name, p, _ in rest if name.startswith("mount column")]
    mount = pp.mount_region([tuple(mech.shafts[0])], cols)
    leg_r = pp.LEG_D_MM / 2
    return [(f"{STAND_PREFIX} {name.split()[-1]}", p, leg_r) for name, p, _ in guides
            if mount.distance(Point(p)) >= leg_r + stack.clearance + 2.0]


def _tracks(mech):
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    return unary_union([LineString([tuple(s.tight), tuple(np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u))])
                        for s in mech.sliders])


def _guides(mech, stack, rects, th, table, fine):
    """``GUIDES`` guide columns: grid points inside the plate whose whole path through it
    stays inside and off the slots, clear of the arms and the tracks; the two ends
    across the travel first, then the farthest from those."""
    import shapely
    from shapely.ops import unary_union

    from pipeline.geom.mechanism import check as ck

    e1, _ = frame_of(mech.slide)
    plate = plate_polygon(rects, mech.slide)
    slots = unary_union([r for _, r in slot_regions(mech, stack, fine, ck.motion_table(mech, fine))])
    grid = grid_points(plate, GUIDE_GRID_MM)
    gap, _ = ck.fixed_clearance(mech, stack, th, table, grid)
    ok = (gap >= GUIDE_FLANGE_R_MM + stack.clearance) & (shapely.distance(_tracks(mech), shapely.points(grid))
                                                           >= screw_reach(stack))
    inner = plate.buffer(-(GUIDE_R_MM + stack.clearance / 2 + stack.wall + PINION_MODULE_MM * 1.25))
    keep = slots.buffer(GUIDE_R_MM + stack.clearance / 2 + stack.wall)
    shapely.prepare(inner)
    shapely.prepare(keep)
    starts = grid[ok]
    ends = guide_paths(mech, (0.0, 0.0))[1][None, :] + starts  # every path is the same move
    paths = shapely.linestrings(np.stack([starts, ends], axis=1))
    inside = shapely.contains(inner, paths) & ~shapely.intersects(keep, paths)
    good = grid[ok][inside]
    if len(good) < GUIDES:
        return None
    picks = [good[least_on_grid(good @ e1)], good[least_on_grid(-(good @ e1))]]
    while len(picks) < GUIDES:
        d = np.min([np.hypot(*(good - p[None, :]).T) for p in picks], axis=0)
        picks.append(good[least_on_grid(-d)])
    return [(f"guide column {k + 1}", tuple(map(float, p)), GUIDE_R_MM) for k, p in enumerate(picks)]


def _mount_and_legs(mech, stack, stationary, rects, th, table):
    """The mount's three columns around the pinion and four legs, beyond both ends of
    the sweep across the travel on either side of the rods' line: grid points outside the
    sweep, off the arms, the tracks, the mount's plate and each other."""
    import shapely
    from shapely.geometry import MultiPoint

    from pipeline.geom.mechanism import check as ck
    from pipeline.drive import parts as pp
    from pipeline.drive.mounts import COLUMN_GRID_MM, three_around

    e1, e2 = frame_of(mech.slide)
    sweep = sweep_polygon(mech, rects)
    shaft = np.asarray(mech.shafts[0])
    hull = MultiPoint([tuple(p) for g in getattr(sweep, "geoms", [sweep]) for p in g.exterior.coords]
                      + [tuple(p) for p in stationary.values()]).convex_hull.buffer(60.0)
    grid = grid_points(hull, COLUMN_GRID_MM)
    gap, _ = ck.fixed_clearance(mech, stack, th, table, grid)
    points = shapely.points(grid)
    off_sweep = shapely.distance(sweep, points)
    clear = shapely.distance(_tracks(mech), points) >= screw_reach(stack)
    col_r, leg_r = pp.COLUMN_D_MM / 2, pp.LEG_D_MM / 2
    for_col = clear & (gap >= col_r + stack.clearance + 2.0) & (off_sweep >= col_r + stack.clearance + 2.0)
    d = np.hypot(*(grid - shaft[None, :]).T)
    pick = three_around(grid[for_col & (d >= pp.NEMA17_BODY_MM / 2 + col_r) & (d <= 120.0)], shaft)
    if pick is None:
        return None
    out = [(f"mount column 1.{k + 1}", p, col_r) for k, p in enumerate(pick)]
    mount = pp.mount_region([tuple(shaft)], pick)
    room = clear & (gap >= leg_r + stack.clearance + 2.0) & (off_sweep >= leg_r + stack.clearance + 2.0) & \
        (shapely.distance(mount, points) >= leg_r + stack.clearance + 2.0)
    spots = grid[room]
    rods = np.array([np.asarray(s.tight) for s in mech.sliders] + [np.asarray(p) for p in stationary.values()])
    mid = float(np.mean(rods @ e2))
    for n, (a, b) in enumerate((a, mid + side * 40.0) for a in (rects[0][0] - 20.0, rects[-1][1] + 20.0)
                               for side in (-1.0, 1.0)):
        if not len(spots):
            return None
        p = spots[least_on_grid(np.hypot(*(spots - (a * e1 + b * e2)[None, :]).T))]
        out.append((f"leg {n + 1}", tuple(map(float, p)), leg_r))
        spots = spots[at_least(np.hypot(*(spots - p[None, :]).T), 2 * leg_r + 2.0)]  # grid to grid
    return out
