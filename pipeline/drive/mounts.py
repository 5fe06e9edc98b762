"""Where the drive's fixed parts stand under the base plate, and at what heights: the
mounts' columns (three around each mount's shafts), the legs at the plate's corners,
the mounts grouped into parts, the mount's top and the table under it (mm)."""

from __future__ import annotations

import numpy as np

from pipeline.geom.mechanism import check as ck
from pipeline.drive import parts as pp
from pipeline.geom.mechanism import slide
from pipeline.geom.grid import at_least, least_on_grid

COLUMN_GRID_MM = 5.0  # column positions are searched on this grid
COLUMN_REACH_MM = 40.0  # ... up to this far outside the rods and shafts (the plate grows to hold them)
SCREEN_DEG = 10.0  # the motion is sampled at this input step for the search (the certificate checks at 1°)


def grid_points(region, step: float) -> np.ndarray:
    """(n, 2) points of a ``step`` mm grid over ``region``'s bounding box (candidate places
    for columns, legs and guides, filtered by the caller)."""
    x0, y0, x1, y1 = region.bounds
    return np.array([(x, y) for x in np.arange(x0, x1, step) for y in np.arange(y0, y1, step)])


def screw_reach(stack) -> float:
    """How far a screw hole through the base plate (a column's, a leg's, a bracket's)
    keeps its centre from a track's centreline: the track slot's half width, the M3
    hole's radius and a wall between them (mm)."""
    return stack.rod_r + stack.clearance / 2 + (pp.M3_CLEAR_MM + stack.hole_comp) / 2 + stack.wall


def fixed_parts(mech, stack, stationary, layout):
    """Columns of the mounts (three per mount, spread around its shafts) and the legs (the
    plate's corners): positions clear of every moving part under the plate by the
    clearance and 2 mm, of the shafts, and of the slots (a column's screw goes through
    the plate); None when a mount finds no three."""
    if mech.slide:
        from pipeline.drive.slide_fixed import fixed_parts

        return fixed_parts(mech, stack, stationary)
    from shapely.geometry import LineString, MultiPoint, Point
    from shapely.ops import unary_union

    positions = [np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u) for s in mech.sliders]
    positions += [np.asarray(s.tight) for s in mech.sliders] + [np.asarray(p) for p in stationary.values()]
    positions += [np.asarray(o) for o in mech.shafts]
    th = ck.thetas(mech, SCREEN_DEG)
    table = ck.motion_table(mech, th)
    hull = MultiPoint([tuple(p) for p in positions]).convex_hull.buffer(COLUMN_REACH_MM)
    grid = grid_points(hull, COLUMN_GRID_MM)
    inside = np.array([hull.contains(Point(p)) for p in grid], dtype=bool)
    grid = grid[inside]
    gap, _ = ck.fixed_clearance(mech, stack, th, table, grid)
    col_r = pp.COLUMN_D_MM / 2
    ok = gap >= col_r + stack.clearance + 2.0
    for o in mech.shafts:
        ok &= np.hypot(*(grid - np.asarray(o)[None, :]).T) >= col_r + ck.SHAFT_R_MM + stack.clearance + 2.0
    slots = unary_union([LineString([tuple(s.tight), tuple(np.asarray(s.tight) + s.stroke_mm * np.asarray(s.u))])
                         for s in mech.sliders])
    reach = screw_reach(stack)
    ok &= np.array([slots.distance(Point(p)) >= reach for p in grid], dtype=bool)
    free = grid[ok]
    fixed = []
    for n, group in enumerate(pp.mount_groups(mech.shafts, stack.clearance)):
        centre = np.mean([mech.shafts[k] for k in group], axis=0)
        spread = max(np.hypot(*(np.asarray(mech.shafts[k]) - centre)) for k in group)
        d = np.hypot(*(free - centre[None, :]).T)
        near = free[(d >= spread + pp.NEMA17_BODY_MM / 2 + col_r) & (d <= spread + 120.0)]
        pick = three_around(near, centre)
        if pick is None:
            return None
        fixed += [(f"mount column {group[0] + 1}.{m + 1}", p, col_r) for m, p in enumerate(pick)]
    # legs: the free grid points nearest the corners of the rectangle around everything
    leg_r = pp.LEG_D_MM / 2
    room = ok & (gap >= leg_r + stack.clearance + 2.0)
    for _, p, _ in fixed:
        room &= at_least(np.hypot(*(grid - np.asarray(p)[None, :]).T), leg_r + col_r + 2.0)  # grid to grid
    spots = grid[room]
    hull = MultiPoint([tuple(p) for p in positions + [np.asarray(f[1]) for f in fixed]]).convex_hull
    corners = np.asarray(hull.minimum_rotated_rectangle.exterior.coords)[:4]
    if not len(spots):
        return None
    middle = np.asarray(hull.centroid.coords[0])
    for n, c in enumerate(corners):  # the spot nearest the corner; of two as near, the one further in
        p = spots[least_on_grid(np.hypot(*(spots - c[None, :]).T), np.hypot(*(spots - middle[None, :]).T))]
        fixed.append((f"leg {n + 1}", tuple(map(float, p)), leg_r))
    return tuple(fixed)



def three_around(points, centre):
    """Three of ``points`` around ``centre``, one in each third of the circle (sectors 60°
    wide about directions 120° apart, the set turned in 10° steps), nearest first: the
    set whose farthest pick is nearest; None when no turn finds all three."""
    if not len(points):
        return None
    rel = points - centre[None, :]
    dist = np.hypot(*rel.T)
    ang = np.degrees(np.arctan2(rel[:, 1], rel[:, 0]))
    best = None
    for turn in np.arange(0.0, 120.0, 10.0):
        pick, worst = [], 0.0
        for k in range(3):
            off = (ang - (turn + 120.0 * k) + 180.0) % 360.0 - 180.0
            ok = np.abs(off) <= 30.0
            if not np.any(ok):
                break
            j = int(np.flatnonzero(ok)[least_on_grid(dist[ok])])
            pick.append(tuple(map(float, points[j])))
            worst = max(worst, float(dist[j]))
        if len(pick) == 3 and (best is None or worst < best[0] - 1e-9):
            best = (worst, pick)
    return None if best is None else best[1]


# ------------------------------------------------------------------------ assembly



def mount_parts_groups(mech, fixed, stack):
    """[(shaft indices, column points)] per mount part: the mount groups, merged while two
    groups' plates (squares and column arms, one band under the cranks) would touch."""
    groups = [(list(g), [p for name, p, _ in fixed if name.startswith(f"mount column {g[0] + 1}.")])
              for g in pp.mount_groups(mech.shafts, stack.clearance)]
    merged = True
    while merged:
        merged = False
        regions = [pp.mount_region([mech.shafts[k] for k in g], cols) for g, cols in groups]
        for a in range(len(groups)):
            for b in range(a + 1, len(groups)):
                if regions[a].distance(regions[b]) < stack.clearance:
                    groups[a] = (sorted(groups[a][0] + groups[b][0]), groups[a][1] + groups[b][1])
                    del groups[b]
                    merged = True
                    break
            if merged:
                break
    return sorted(groups)



def mount_top(mech, stack) -> float:
    """z (mm) of the motor mount's top: under the lowest moving layer (a sliding cam's:
    under the guides' flanges)."""
    if ck.is_stacked(mech):
        return stack.level_disc_top(len(mech.sliders) - 1) - stack.disc_t - stack.gap
    if mech.kind == "linkage":
        return stack.disc_top(len(mech.sliders)) - stack.disc_t - stack.gap
    if mech.slide:
        return stack.layer_top(0) - stack.link_t - slide.GUIDE_FLANGE_T_MM - stack.gap
    return stack.layer_top(0) - stack.link_t - stack.gap



def table_z(mech, stack, mount_top: float) -> float:
    """z (mm) of the table the legs stand on: under the motor, or (passive) the collars."""
    if mech.kind == "passive":
        return -stack.plate_t - stack.collar_h - 20.0
    return mount_top - stack.disc_t - pp.MOTOR_LENGTH_MM - 5.0
