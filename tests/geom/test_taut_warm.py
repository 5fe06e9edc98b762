"""The taut solver's warm start (pipeline.geom.taut.discs.warm_start): seeded with a
nearby solution's anchors it gives the cold solve's answer to the last bit, and falls
back to the cold solve wherever its seed does not lead there."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from pipeline.geom.follow import carry_curve
from pipeline.geom.taut import discs, path as tp
from pipeline.geom.taut.path import taut_path
from pipeline.geom.taut.strings import path_anchors
from test_taut import random_instance


def same_bits(a, b) -> bool:
    return pickle.dumps(a) == pickle.dumps(b)


def moved(C, R, rng, step):
    """The discs moved by up to ``step`` mm each, kept disjoint (None if they collide)."""
    C2 = C + rng.uniform(-step, step, C.shape)
    d = np.hypot(*(C2[:, None, :] - C2[None, :, :]).transpose(2, 0, 1)) + np.eye(len(C2)) * 1e9
    return C2 if np.all(d > R[:, None] + R[None, :] + 0.05) else None


@pytest.fixture
def warm_calls(monkeypatch):
    """Counts warm starts tried and accepted."""
    seen = {"tried": 0, "accepted": 0}
    real = discs.warm_start

    def counted(*a):
        got = real(*a)
        seen["tried"] += 1
        seen["accepted"] += got is not None
        return got

    monkeypatch.setattr(tp, "warm_start", counted)
    return seen


@pytest.mark.parametrize("seed", range(12))
def test_a_motion_step_from_the_last_step_gives_the_cold_answer(seed, warm_calls):
    """As the follow does: the taut path sampled, carried with the discs, re-tautened."""
    pts, C, R = random_instance(seed)
    rng = np.random.default_rng(100 + seed)
    path = taut_path(pts, C, R)
    for _ in range(4):
        C2 = moved(C, R, rng, 0.25 * float(R.min()))
        if C2 is None:
            continue
        carried = carry_curve(path.sample(0.5), C, C2)
        tol = 0.75 * float(R.max())
        cold = taut_path(carried, C2, R, intrusion_tol=tol)
        warm = taut_path(carried, C2, R, intrusion_tol=tol, warm=path_anchors(path))
        assert same_bits(warm, cold)
        path, C = warm, C2
    assert warm_calls["accepted"] >= 1


@pytest.mark.parametrize("seed", range(8))
def test_a_wrong_seed_falls_back_to_the_cold_answer(seed, warm_calls):
    """Seeds that cannot be the answer: every side flipped, another instance's anchors,
    anchors on discs that do not exist. The result is still the cold one."""
    pts, C, R = random_instance(seed)
    cold = taut_path(pts, C, R)
    anchors = path_anchors(cold)
    flipped = tuple((d, -s, -w) for d, s, w in anchors)
    other = path_anchors(taut_path(*random_instance(seed + 50)))
    beyond = ((len(C) + 3, 1, 1.0),)
    for seed_anchors in (flipped, other, beyond, ()):
        assert same_bits(taut_path(pts, C, R, warm=seed_anchors), cold)
    assert same_bits(taut_path(pts, C, R, warm=anchors), cold)  # its own answer is accepted as it is
