"""Carrying a sampled string with moving rods (pipeline.geom.follow.carry_curve): the
points near a moving rod go with it, the far ones stay, and weighing only the rods near
a point (many rods) moves it as weighing them all does, within a small share of a step."""

from __future__ import annotations

import numpy as np

from pipeline.geom import follow as F


def _scene(seed=3, rods=150):
    rng = np.random.default_rng(seed)
    b = rng.uniform(0.0, 1500.0, size=(rods, 2))
    d = np.zeros_like(b)
    moving = rng.choice(rods, size=rods // 3, replace=False)
    d[moving] = rng.normal(size=(len(moving), 2)) * 0.8   # under a quarter of a 5 mm disc radius
    t = np.linspace(0.0, 1.0, 6000)
    pts = np.stack([1500.0 * t, 750.0 + 600.0 * np.sin(9.0 * t)], axis=1)
    return pts, b, d, moving


def test_weighing_the_nearby_rods_moves_points_as_weighing_all():
    pts, b, d, _ = _scene()
    reach = 30.0
    near = F.carry_curve(pts, b, b + d, reach=reach)
    every = pts.copy()
    moved = np.flatnonzero(np.hypot(*(near - pts).T) > 0)
    every[moved] = F._carried(pts[moved], b, d, 4, keep_ends=False)
    assert len(b) > F.NEARBY_RODS and len(moved) > 100
    step = float(np.max(np.hypot(*d.T)))
    assert float(np.max(np.hypot(*(near - every).T))) < 0.05 * step


def test_points_by_a_moving_rod_go_with_it_and_far_ones_stay():
    pts, b, d, moving = _scene()
    rod = moving[0]
    around = b[rod] + 2.0 * np.stack([np.cos(np.linspace(0, 6.2, 40)), np.sin(np.linspace(0, 6.2, 40))], axis=1)
    curve = np.vstack([pts[:1], around, pts[-1:]])
    out = F.carry_curve(curve, b, b + d, reach=30.0)
    shift = out[1:-1] - around
    assert np.all(np.hypot(*(shift - d[rod]).T) < 0.3 * np.hypot(*d[rod]))
    assert np.array_equal(out[[0, -1]], curve[[0, -1]])   # the ends stay: they run through eyelets
