"""Bends judged by turning angle, and the smoothing that honours them: closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geom.bends import CHORD_SLACK, bend_excess, bend_limited, sample_turn, vertex_turns


def arc(radius, sweep, chord):
    n = max(2, int(math.ceil(radius * sweep / chord)) + 1)
    t = np.linspace(0.0, sweep, n)
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def corner(angle, leg=20.0, step=0.5):
    """Two straight legs meeting at the origin, turning by ``angle``."""
    a = np.column_stack([np.arange(-leg, 0.0 + 1e-9, step), np.zeros(int(leg / step) + 1)])
    d = np.array([math.cos(angle), math.sin(angle)])
    b = np.arange(step, leg + 1e-9, step)[:, None] * d
    return np.vstack([a, b])


@pytest.mark.parametrize("chord", [0.25, 0.5, 1.0])
def test_a_circle_of_radius_r_honours_r_within_one_sample(chord):
    c = arc(6.0, math.pi, chord)
    excess, _, _ = bend_excess(c, 6.0)
    step = float(np.hypot(*(c[1] - c[0])))
    # the worst stretch is one vertex (ℓ = 0): its turn, one sample's; longer ones lose
    assert excess == pytest.approx(sample_turn(step, 6.0), abs=2e-9)  # gains are compared on a 1e-9 rad grid


def test_a_tighter_circle_exceeds_by_the_turn_it_lacks():
    """Radius 3 against R = 6 over a half turn: the whole stretch turns π over 3π mm,
    where R′ = 0.99 R allows 3π / 5.94; the excess is the difference."""
    c = arc(3.0, math.pi, 0.1)
    excess, _, radius = bend_excess(c, 6.0)
    length = float(np.sum(np.hypot(*np.diff(c, axis=0).T)))
    assert excess == pytest.approx(math.pi - length / (CHORD_SLACK * 6.0), abs=2 * sample_turn(0.1, 3.0))
    assert radius == pytest.approx(3.0, rel=0.02)


@pytest.mark.parametrize("angle", [math.radians(13), math.radians(45), math.radians(90)])
def test_a_kink_is_its_whole_turn_and_subdividing_does_not_hide_it(angle):
    k = corner(angle)
    excess, at, radius = bend_excess(k, 6.0)
    assert excess == pytest.approx(angle, abs=1e-9) and np.allclose(at, 0.0) and radius == 0.0
    fine = corner(angle, step=0.05)
    assert bend_excess(fine, 6.0)[0] == pytest.approx(angle, abs=1e-9)


def test_three_d_turning_is_unsigned_and_plan_turning_checks_both_senses():
    s_curve = np.vstack([arc(3.0, math.pi / 2, 0.2), (arc(3.0, math.pi / 2, 0.2) * [-1, 1] + [6.0, 0.0])[::-1][1:]])
    turns, _, _ = vertex_turns(s_curve)
    assert (turns > 0).any() and (turns < 0).any()
    lifted = np.column_stack([s_curve, np.zeros(len(s_curve))])
    assert (vertex_turns(lifted)[0] >= 0).all()


@pytest.mark.parametrize("angle", [math.radians(20), math.radians(60), math.radians(90)])
def test_smoothing_turns_a_corner_into_a_bend_of_radius_r(angle):
    k = corner(angle, leg=25.0)
    smooth = bend_limited(k, 6.0)
    assert bend_excess(smooth, 6.0)[0] <= sample_turn(0.5, 6.0)
    # a fillet of radius R cuts the corner by R (1/cos(θ/2) − 1): the curve moves no more
    shift = np.hypot(*smooth.T).min()
    assert shift <= 6.0 * (1 / math.cos(angle / 2) - 1) * 1.6 + 0.05
    assert np.allclose(smooth[[0, -1]], k[[0, -1]])  # ends stay put


def test_smoothing_passes_through_its_pins():
    k = corner(math.radians(30), leg=25.0)
    pin = np.array([-6.0, 0.0])
    smooth = bend_limited(k, 6.0, pins=[pin])
    assert np.min(np.hypot(*(smooth - pin).T)) == 0.0
