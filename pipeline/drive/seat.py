"""The six-piece arrangement fixture's seat on the drive: removable spacers under the
block's corners (thesis §4.3.1: the fixture is taken apart around the rods).

The six-piece block stands over the rods at their loose positions. Its bottom halves
leave by dropping ``drop`` mm and then moving sideways past the rods, so the block
needs free space under it: ``free_below_mm`` above the plate, and, where carriages or
collars stand on the plate under it, their height and a clearance more. Four printed
spacers of that height carry the block; they come out first, and the bottom halves
then drop onto nothing: their lowest point stays ``clearance + 1 mm`` above the tallest
thing on the plate (:func:`drop_clearance`). The rods must then stand straight up to
the seat + the block + the top halves' lift.
"""

from __future__ import annotations

import math

import numpy as np

SPACER_MM = 16.0  # a spacer's square footprint


def block_corners(arrangement) -> np.ndarray:
    """The block's footprint corners in the layout's plan frame (mm): assembly (x, y) =
    R(−axis)·layout − offset, inverted."""
    a = math.radians(arrangement.frame.axis_deg)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    X, Y, _ = arrangement.block_mm
    off = np.asarray(arrangement.frame.offset, dtype=np.float64)
    local = np.array([[0.0, 0.0], [X, 0.0], [X, Y], [0.0, Y]])
    return (rot @ (local + off).T).T, rot


def seat_height(arrangement, on_plate_mm: float, clearance: float) -> float:
    """The block's bottom above the plate: its drop room above what stands on the plate."""
    return float(arrangement.free_below_mm) + (on_plate_mm + clearance if on_plate_mm > 0 else clearance)


def drop_clearance(arrangement, seat_mm: float, on_plate_mm: float) -> float:
    """How far above the tallest thing on the plate the bottom halves end after the drop."""
    drop = float(arrangement.free_below_mm) - 1.0  # arrangement: free_below = drop + 1
    return seat_mm - drop - on_plate_mm


def spacers(arrangement, keep_out, wall: float, within):
    """Four spacer squares (shapely, layout frame): for each block corner the free spot
    nearest to it inside both the block's footprint and ``within`` (the plate as the
    drive needs it, so the seat does not grow it), a wall clear of ``keep_out`` (slots,
    holes, carriages). Raises ValueError when there is no room, or when the block's centre
    would not stand over the spacers."""
    from shapely.geometry import Point, Polygon

    corners, _ = block_corners(arrangement)
    footprint = Polygon(corners)
    h = SPACER_MM / 2
    room = footprint.intersection(within).buffer(-h - 1.0)
    blocked = keep_out.buffer(wall + h * math.sqrt(2.0))  # a square's corner reach
    if room.is_empty:
        raise ValueError("the block stands over no part of the plate: no room for its spacers")
    x0, y0, x1, y1 = room.bounds
    grid = [np.array((x, y)) for x in np.arange(x0, x1, 2.0) for y in np.arange(y0, y1, 2.0)
            if room.contains(Point(x, y)) and not blocked.contains(Point(x, y))]
    if len(grid) < 4:
        raise ValueError("no room for the block's spacers clear of the slots and carriages")
    picks = []
    for c in corners:
        p = min(grid, key=lambda q: np.hypot(*(q - c)))
        picks.append(p)
    from shapely.geometry import MultiPoint

    support = MultiPoint([tuple(p) for p in picks]).convex_hull
    if not support.buffer(1e-6).contains(footprint.centroid):
        raise ValueError("the block's centre does not stand over its spacers")
    return [Polygon([(p[0] - h, p[1] - h), (p[0] + h, p[1] - h), (p[0] + h, p[1] + h), (p[0] - h, p[1] + h)])
            for p in picks]
