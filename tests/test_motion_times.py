"""The tightening motion's sample times (pipeline.layout.motion.motion_times): no rod
moves more than a step between two samples, every group's finish is a sample, one
group keeps the uniform grid, and groups that finish early cost steps only while they
move."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.layout.motion import MIN_STEPS, motion_times


def _largest_move(times, speeds, finish):
    """The largest distance (mm) any rod covers between two samples, rod i at
    min(1, t / t_i) of a track of speeds[i] · t_i mm."""
    t = np.asarray(times)
    worst = 0.0
    for i, v in speeds.items():
        pos = np.minimum(1.0, t / finish[i]) * v * finish[i]
        worst = max(worst, float(np.max(np.diff(pos))))
    return worst


def test_one_group_is_the_uniform_grid():
    speeds, finish = {1: 50.0, 2: 30.0}, {1: 1.0, 2: 1.0}
    times = motion_times(speeds, finish, 1.0)
    assert times == sorted(set(np.linspace(0.0, 1.0, 51).round(12)))
    assert len(motion_times({1: 3.0}, {1: 1.0}, 1.0)) == MIN_STEPS + 1  # never fewer than MIN_STEPS


@pytest.mark.parametrize("strokes", [(60.0, 60.0, 60.0), (20.0, 40.0, 60.0), (90.0, 10.0, 30.0)])
def test_no_rod_moves_more_than_a_step_and_every_finish_is_a_sample(strokes):
    finish = {1: 1 / 3, 2: 2 / 3, 3: 1.0}
    speeds = {i: strokes[i - 1] / finish[i] for i in finish}
    times = motion_times(speeds, finish, 1.5)
    assert times[0] == 0.0 and times[-1] == 1.0 and np.all(np.diff(times) > 0)
    assert set(finish.values()) <= set(times)
    assert _largest_move(times, speeds, finish) <= 1.5 + 1e-9


def test_early_groups_cost_steps_only_while_they_move():
    """Equal strokes finishing at 1/3, 2/3 and 1: the first group is three times as fast
    as the last. Steps sized by it all the way would be 3 × 60 / 1.5 = 120; sized stretch
    by stretch by the fastest rod still moving they are 40 · (1 + 1/2 + 1/3) = 73.3 → 74."""
    finish = {1: 1 / 3, 2: 2 / 3, 3: 1.0}
    speeds = {i: 60.0 / finish[i] for i in finish}
    times = motion_times(speeds, finish, 1.5)
    assert len(times) - 1 == sum(math.ceil(60.0 / t / 1.5 / 3 - 1e-9) for t in (1 / 3, 2 / 3, 1.0)) == 74
