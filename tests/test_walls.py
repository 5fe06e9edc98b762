"""Closed-form cases for the rules that keep the arrangement's walls whole: a cut leaving a
hole at a glancing angle gets a relief, channels leave the block near square, holes are
spaced from their polygon's corners, bends are not crossed where they rise steeply, the
written centreline has no micrometre steps, and the plan check skips vertical sections."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, box

from pipeline.arrangement.air import _spur
from pipeline.arrangement.block import Block
from pipeline.arrangement.exits import EXIT_MIN_DEG, exits, meets_face_at
from pipeline.arrangement.grooves import bend_cores
from pipeline.arrangement.solids import hole_reliefs, relief_reach
from pipeline.arrangement.stairs import STAIR_TOOTH_MM, cut_polygon, stair_between
from pipeline.export import MIN_STEP_MM, _thinned
from pipeline.geom import fins
from pipeline.geom import meshcheck as mc
from pipeline.geom import solid as so
from pipeline.geom.grid import GRID_MM
from pipeline.verify.string_in_place import _horizontal_stretches

WALL = 1.2


def _block(c: float, R: float) -> Block:
    """A block with the channel c, bend radius R and wall the exits and bend cores read (the rest 0)."""
    return Block(**{**{f.name: 0.0 for f in dataclasses.fields(Block)}, "c": c, "wall": WALL, "R": R})


def _wall_of_piece(d: float, r: float, with_relief: bool) -> float:
    """The thinnest wall of the piece holding a hole's centre, where the cut steps at d
    from that centre: the flat y = 0 through the centre, then the step x = d up to y = 10."""
    cut = [(-20.0, d, 0.0), (d, 20.0, 10.0)]
    front = cut_polygon(cut, 30.0)  # y < f(x)
    block = so.box(-15, -15, 0, 15, 25, 4)
    hole = so.prism([so.circle((0.0, 0.0), r)], -1, 5)
    piece = (block - so.prism([front], -1, 5)) - hole
    if with_relief:
        reliefs = hole_reliefs(cut, [((0.0, 0.0), r)], WALL)
        assert reliefs, "a step at d close to r must get a relief"
        piece = piece - so.prism(reliefs, -1, 5)
    v, t = so.canonical_mesh(piece)
    return mc.min_wall_thickness(v, t, WALL, search_factor=2.5).thickness_mm


def test_a_step_near_a_holes_edge_leaves_a_feather_edge_that_the_relief_removes():
    d, r = 2.15, 2.25  # the step meets the hole at acos(d / r) ≈ 17°
    assert _wall_of_piece(d, r, with_relief=False) < 0.5 * WALL
    assert _wall_of_piece(d, r, with_relief=True) >= WALL - 2 * GRID_MM


def test_no_relief_where_the_cut_meets_the_hole_steeply():
    # through the centre (90°) and at d = r / 2 (60°): the wedge is wide already
    assert not hole_reliefs([(-20.0, 0.0, 0.0), (0.0, 20.0, 10.0)], [((0.0, 0.0), 2.25)], WALL)
    assert not hole_reliefs([(-20.0, 1.0, 0.0), (1.0, 20.0, 10.0)], [((0.0, 0.0), 2.25)], WALL)


@pytest.mark.parametrize("d, r", [(1.2, 2.0), (1.9, 2.0), (3.0, 3.4)])
def test_the_relief_corner_closed_form(d, r):
    # the material at the relief's corner E meets the cut at ≥ 60°: the tangent from E
    # to the circle leaves the cut line at atan(d/u) + asin(r/|OE|) ≤ 120°
    h = math.sqrt(r * r - d * d)
    u = relief_reach(d, r, h, 10.0, 60.0)
    assert 180 - math.degrees(math.atan2(d, u) + math.asin(r / math.hypot(d, u))) >= 60 - 1e-9
    # and not much further than needed (one 0.05 mm step)
    u0 = u - 0.05
    if u0 > h:
        assert 180 - math.degrees(math.atan2(d, u0) + math.asin(min(1, r / math.hypot(d, u0)))) < 60


def test_a_polygon_hole_reaches_past_its_circle_by_the_stated_amount():
    for r in (1.0, 3.3, 10.0):
        ring = so.circle((5.0, -2.0), r)
        reach = np.hypot(ring[:, 0] - 5.0, ring[:, 1] + 2.0)
        assert reach.max() <= so.circle_reach(r) + 1e-12
        assert so.circle_reach(r) - reach.max() < 3 * GRID_MM
        # every edge's midpoint is outside the true circle: the hole is never too small
        mids = (ring + np.roll(ring, -1, axis=0)) / 2
        assert np.hypot(mids[:, 0] - 5.0, mids[:, 1] + 2.0).min() >= r - 1e-9


@pytest.mark.parametrize("deg", [10.0, 30.0, 45.0, 60.0, 90.0])
def test_the_angle_a_channel_meets_its_face(deg):
    X, Y = 100.0, 50.0
    a = np.radians(deg)
    end = np.array([X, 20.0])
    path = [end - 10 * np.array([math.sin(a), math.cos(a)]), end]  # onto x = X at deg to the face
    assert meets_face_at(path, X, Y) == pytest.approx(deg, abs=1e-9)
    end = np.array([30.0, 0.0])
    path = [end + 10 * np.array([math.cos(a), math.sin(a)]), end]  # onto y = 0
    assert meets_face_at(path, X, Y) == pytest.approx(deg, abs=1e-9)


def test_an_exit_at_a_glancing_angle_is_turned_square():
    # a lone strand ending at a shallow angle towards y = 0: the tangent would meet the
    # face at 10°, so an arc turns it until it meets it at 45° or more
    X, Y = 200.0, 100.0
    t = np.linspace(0, 1, 200)
    strand = np.column_stack([20 + 100 * t, 40 - 100 * t * math.tan(math.radians(10))])
    route = type("R", (), {"runs": [], "sections": []})()
    dim = _block(4.5, 6.0)
    (head, tail), = exits(route, [strand], np.zeros(2), X, Y, dim, [], 3.3)
    for path, start in ((tail, strand[-1]), (head[::-1], strand[0])):
        full = np.vstack([[start], path])
        assert meets_face_at(full, X, Y) >= EXIT_MIN_DEG - 1e-9


def test_cuts_do_not_cross_a_bend_where_it_rises_steeply():
    c, R = 4.5, 6.0
    plan = np.column_stack([np.linspace(0, 40, 81), np.full(81, 10.0)])
    sec = type("S", (), {"strand": 0, "q": np.array([20.0, 10.0])})()
    route = type("R", (), {"sections": [sec], "plan": [plan]})()
    cores = bend_cores(route, _block(c, R))
    across_hole = [(20.0, 0.0), (20.0, 20.0)]
    across_flat_part = [(20.0 - R - 1.0 - c / 2 - WALL, 0.0), (20.0 - R - 1.0 - c / 2 - WALL, 20.0)]
    assert fins.cut_fault(across_hole, [], cores, WALL) == pytest.approx(c + 2 * WALL, abs=0.05)
    assert fins.cut_fault(across_flat_part, [], cores, WALL) == 0.0
    assert cores.contains(Point(20.0 + R / 2, 10.0))
    assert not cores.contains(Point(20.0 + R / 2 + c / 2 + WALL + 0.1, 10.0))


def test_an_air_spur_keeps_a_wall_from_a_tile_joint():
    keep = 1.5 + WALL
    q = np.array([101.0, 40.0])  # 1 mm past a joint at x = 100
    line = _spur(q, 10.0, [], [(100.0, 105.0)], keep)
    xs = {round(x, 6) for x, _ in line.coords}
    run_x = list(line.coords)[-1][0]
    assert not (100.0 - keep < run_x < 105.0 + keep), xs
    assert isinstance(line, LineString)


def test_the_written_path_merges_micrometre_steps():
    p = np.array([[0, 0, 0], [1, 0, 0], [1.001, 0.0005, 0], [2, 0, 0], [2.005, 0, 0]], dtype=float)
    out = _thinned(p)
    assert np.array_equal(out[0], p[0]) and np.array_equal(out[-1], p[-1])
    assert np.all(np.linalg.norm(np.diff(out, axis=0), axis=1) >= MIN_STEP_MM)
    assert len(out) == 3


def test_the_plan_check_splits_at_vertical_sections():
    run_a = np.column_stack([np.linspace(0, 10, 21), np.zeros(21), np.zeros(21)])
    rise = np.column_stack([np.full(5, 10.0), np.zeros(5), np.linspace(0.5, 4, 5)])
    run_b = np.column_stack([10 + np.linspace(0.0, 10, 21) * 0.6, np.linspace(0.0, 10, 21) * 0.8, np.full(21, 4.0)])
    p = np.vstack([run_a, rise, run_b])
    spans = _horizontal_stretches(p)
    assert len(spans) == 2
    (a0, a1), (b0, b1) = spans
    assert a0 == 0 and b1 == len(p)
    assert np.all(p[a0:a1 - 1, 2] == 0) and np.all(p[b0 + 1:b1, 2] == 4)
    assert _horizontal_stretches(run_a) == [(0, len(run_a))]


def _fault_of(steps, a, b, regions, cores):
    """The stair's total fault, from its segments (the same test as the search)."""
    path, y = [a], a[1]
    for x, ny in steps:
        path += [(x, y), (x, ny)]
        y = ny
    path.append(b)
    return sum(fins.cut_fault([p, q], regions, cores, WALL) for p, q in zip(path, path[1:]) if p != q)


def test_the_stair_steps_beside_a_groove_not_along_it():
    groove = LineString([(20.0, 0.0), (20.0, 100.0)]).buffer(2.25)
    a, b = (12.0, 20.0), (38.0, 70.0)
    steps = stair_between(a, b, 20.0, [groove], None, WALL, (9.0, 91.0))
    assert len(steps) == 1
    x = steps[0][0]
    # along the groove's middle is fine (its walls stand c/2 off); beside it, a wall off
    assert not (17.75 - WALL < x < 17.75) and not (22.25 < x < 22.25 + WALL)
    assert _fault_of(steps, a, b, [groove], None) == 0.0


def test_the_stair_takes_two_steps_when_every_single_step_crosses_a_steep_bend():
    a, b = (10.0, 20.0), (40.0, 70.0)
    cores = box(15.25, 40.25, 45.0, 49.75).union(box(5.0, 55.25, 34.75, 59.75))  # off the 0.5 raster
    for x in np.arange(10.0, 40.01, 0.5):  # any single step crosses one of the two
        assert fins.cut_fault([(x, 20.0), (x, 70.0)], [], cores, WALL) > 0
    steps = stair_between(a, b, 25.0, [], cores, WALL, (9.0, 91.0))
    assert len(steps) == 2
    (x1, ym), (x2, y_end) = steps
    assert x1 <= 15.0 and x2 >= 35.0 and 50.0 <= ym <= 55.0 and y_end == 70.0
    assert x2 - x1 >= STAIR_TOOTH_MM
    assert _fault_of(steps, a, b, [], cores) == 0.0


def test_a_flat_between_rods_at_one_height_stays_flat():
    a, b = (10.0, 30.0), (40.0, 30.0)
    assert stair_between(a, b, 25.0, [], None, WALL, (9.0, 91.0)) == []


def test_a_staircase_does_not_turn_within_a_wall_of_a_groove():
    """A step turning at a corner a wall or less from a groove leaves a thin neck, whatever
    the groove's angle (the shoelace traced 1.8x larger had a 0.91 mm wall there): given a
    groove 0.12 mm from where the nearest-to-default step would turn, the step moves until
    both its corners keep a wall from it."""
    from shapely.geometry import Point

    from pipeline.arrangement.stairs import stair_between

    groove, wall = Point(21.5, 11.5).buffer(2.0, 64), 1.2
    steps = stair_between((0.0, 0.0), (20.0, 10.0), 20.0, [groove], None, wall, (0.0, 10.0))
    assert len(steps) == 1
    x, level = steps[0]
    assert level == 10.0 and x < 20.0
    for corner in ((x, 0.0), (x, 10.0)):
        assert groove.distance(Point(corner)) >= wall - 1e-9
    assert x >= 18.0  # still as near the default as the corner rule allows (0.5 mm raster)
