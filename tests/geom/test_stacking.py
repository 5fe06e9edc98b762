"""Stacked passes (pipeline.geom.stacking) against closed forms.

A rod of disc radius R at the origin; strings of diameter d run from (−D, 0) over the
top to (D, 0) (the disc on their right: 'cw'). From a point at distance D the tangent to
a circle of radius ρ touches it α(ρ) = acos(ρ / D) from the point's direction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geom import stacking as st
from pipeline.geom.stack_order import pass_order, shared_angle
from pipeline.geom.taut.path import taut_path

R, d = 5.0, 3.0
C = np.array([[0.0, 0.0]])


def _over(D, h=0.0, far=3.0):
    return taut_path(np.array([[-D, h], [-D / 2, far * R], [D / 2, far * R], [D, h]]), C, np.array([R]))


def _stack(inner, outer):
    order = {0: [(0, inner.contacts[0].piece), (1, outer.contacts[0].piece)]}
    return st.stacked_strands([inner, outer], C, R, d, order)


def test_the_outer_of_two_passes_wraps_the_lifted_disc_where_it_lies_wholly_on_the_inner():
    """Far ends: the outer pass's contact (78.5°–101.5°) lies inside the inner's (60°–120°),
    so it wraps a disc of radius R + d: 2·√(D² − (R+d)²) + (R+d)(π − 2·acos((R+d)/D))."""
    D2 = 40.0
    s = _stack(_over(10.0), _over(D2))
    exact = 2 * math.sqrt(D2 ** 2 - (R + d) ** 2) + (R + d) * (math.pi - 2 * math.acos((R + d) / D2))
    assert s.lengths[1] == pytest.approx(exact, abs=1e-9)
    assert s.lengths[0] == pytest.approx(_over(10.0).length, abs=1e-12)  # the inner pass is untouched


def test_a_partial_overlap_climbs_to_the_lifted_arc_at_its_ends():
    """Equal ends: the outer's own tangents would touch the lifted circle outside the inner's
    contact (60°–120°), so it runs straight to the lifted arc's end (R + d on the ray of
    the inner's tangent point), rides it, and leaves from its other end:
    2·√(D² − R² + d²) + (R + d)(π − 2·acos(R / D))."""
    D = 10.0
    s = _stack(_over(D), _over(D))
    exact = 2 * math.sqrt(D * D - R * R + d * d) + (R + d) * (math.pi - 2 * math.acos(R / D))
    assert s.lengths[1] == pytest.approx(exact, abs=1e-9)
    # the sampled curve is the same path: its chords fall short by the arcs' sagitta only
    polyline = float(np.sum(np.hypot(*np.diff(s.curves[1], axis=0).T)))
    assert exact - 1e-3 < polyline <= exact + 1e-9
    assert np.min(np.hypot(*s.curves[1].T)) >= R - 1e-9


def test_an_outer_pass_that_reaches_past_the_inner_comes_down_to_the_rod_along_a_tangent():
    """Inner over the top (60°–120°), outer from far left round to below the right side:
    past the inner's end the outer runs from (R + d) at 60° straight to its tangent point
    on the rod at 60° − acos(R / (R + d)), then on the rod."""
    inner = _over(10.0)
    outer = taut_path(np.array([[-40.0, 0.0], [0.0, 3 * R], [3 * R, 0.0], [0.0, -40.0]]), C, np.array([R]))
    s = _stack(inner, outer)
    a_in = math.acos(R / 10.0)                # inner covers [a_in, π − a_in]
    a_out = math.acos((R + d) / 40.0)         # the outer leaves the far points onto R + d
    gamma = math.acos(R / (R + d))            # the straight edge's angle from the arc's end
    a_end = -math.pi / 2 + math.acos(R / 40.0)  # the outer's tangent point towards (0, −40)
    exact = (math.sqrt(40.0 ** 2 - (R + d) ** 2) + (R + d) * (math.pi - a_out - a_in)
             + math.sqrt((R + d) ** 2 - R ** 2) + R * (a_in - gamma - a_end) + math.sqrt(40.0 ** 2 - R ** 2))
    assert s.lengths[1] == pytest.approx(exact, abs=1e-9)


def test_a_wrap_of_more_than_half_a_turn_keeps_its_sweep():
    """Ends below the rod, the string up its left side, over the top and down its right
    (250°): the same climb to the lifted arc, 2·√(ρ² − R² + d²) + (R + d)·sweep."""
    pts = np.array([[8.0, -20.0], [-10.0, 0.0], [0.0, 12.0], [10.0, 0.0], [-8.0, -20.0]])
    inner, outer = (taut_path(pts, C, np.array([R])) for _ in range(2))
    sweep = abs(inner.pieces[1].sweep)
    rho = math.hypot(8.0, 20.0)
    assert sweep > math.pi and inner.length == pytest.approx(2 * math.sqrt(rho ** 2 - R ** 2) + R * sweep)
    s = _stack(inner, outer)
    assert s.lengths[1] == pytest.approx(2 * math.sqrt(rho ** 2 - R ** 2 + d ** 2) + (R + d) * sweep, abs=1e-9)


def test_no_lift_is_the_solver_s_string():
    """With d = 0 the stacked passes are the solver's, to the last digits, on a string
    among several rods."""
    centres = np.array([[0.0, 0.0], [30.0, 4.0], [60.0, -3.0]])
    radii = np.full(3, R)
    a = taut_path(np.array([[-20.0, -8.0], [0.0, 9.0], [30.0, -9.0], [60.0, 9.0], [80.0, -8.0]]), centres, radii)
    b = taut_path(np.array([[-20.0, -2.0], [0.0, 12.0], [30.0, -12.0], [60.0, 12.0], [80.0, 0.0]]), centres, radii)
    order = {disc: [(k, p.contacts[n].piece) for k, p in enumerate((a, b)) for n in range(len(p.contacts))
                    if p.contacts[n].disc == disc] for disc in range(3)}
    s0 = st.stacked_strands([a, b], centres, R, 0.0, order)
    assert s0.lengths == pytest.approx((a.length, b.length), abs=1e-9)
    s1 = st.stacked_strands([a, b], centres, R, d, order)
    assert s1.lengths[0] == pytest.approx(a.length, abs=1e-12) and s1.lengths[1] > b.length + d


def test_passes_that_share_no_angle_are_not_stacked():
    a = taut_path(np.array([[-10.0, -6.0], [-3 * R, 3 * R], [6.0, 10.0]]), C, np.array([R]))  # upper left
    b = taut_path(np.array([[10.0, 6.0], [3 * R, -3 * R], [-6.0, -10.0]]), C, np.array([R]))  # lower right
    assert len(a.contacts) == len(b.contacts) == 1
    assert shared_angle(a.pieces[1], b.pieces[1])[1] == 0.0
    assert pass_order([a, b], [np.zeros((2, 2)), np.zeros((2, 2))]) == {}


def test_the_pass_nearer_the_rod_in_the_loose_string_is_inner():
    """Two strands over the top; the one whose curve arches lower is inner, whichever
    comes first."""
    low = np.array([[-10.0, 0.0], [-5.0, 1.5 * R], [5.0, 1.5 * R], [10.0, 0.0]])
    high = np.array([[-10.0, 0.1], [-5.0, 4 * R], [5.0, 4 * R], [10.0, 0.1]])
    for strands in ([low, high], [high, low]):
        paths = [taut_path(s, C, np.array([R])) for s in strands]
        order = pass_order(paths, strands)
        inner = 0 if strands[0] is low else 1
        assert [k for k, _ in order[0]] == [inner, 1 - inner]


def test_a_third_pass_lies_on_the_two_below():
    """Three equal passes over the top: the third rides the second, lifted by 2d over the
    first's contact: 2·√(D² − R² + (2d)²) + (R + 2d)(π − 2·acos(R / D))."""
    D = 10.0
    p = [_over(D), _over(D), _over(D)]
    s = st.stacked_strands(p, C, R, d, {0: [(k, p[k].contacts[0].piece) for k in range(3)]})
    exact = 2 * math.sqrt(D * D - R * R + (2 * d) ** 2) + (R + 2 * d) * (math.pi - 2 * math.acos(R / D))
    assert s.lengths[2] == pytest.approx(exact, abs=1e-9)


def test_a_lift_that_would_push_a_pass_off_its_rod_is_refused():
    """A contact whose arrival and departure normals cross (a negative wrap) is a pass the
    lift has pushed off its rod: the model refuses rather than keep a contact that is not
    there, and the caller measures unstacked."""
    disc = st.Shape([(0.0, 0.0, R, 0.0, st.TWO_PI)])
    assert st.wrap(disc, 0.9, 1.0, +1, 0.1)[0] == pytest.approx(0.1 * R, abs=1e-12)
    with pytest.raises(st.StackingError):
        st.wrap(disc, 1.0, 0.9, +1, 0.0)
