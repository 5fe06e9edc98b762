"""Layout deformations: per-unit scalings, ramps and the string carried by moving rods."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.geom.deform import UnitScaling, displacements, ramp_translation
from pipeline.geom.taut.path import homotopy_word
from pipeline.geom.follow import carry_curve


def line(n=101, length=100.0):
    return np.stack([np.linspace(0.0, length, n), np.zeros(n)], axis=1)


def test_one_span_is_a_plain_scaling():
    pts = line()
    span = UnitScaling(0, -1.0, 1e9, (50.0, 0.0), 2.0)
    assert np.allclose(pts + displacements(pts, [span]), span.apply(pts))


def test_two_units_scale_about_their_centres_and_the_bridge_interpolates():
    pts = line()
    left = UnitScaling(0, 0.0, 30.0, (15.0, 0.0), 2.0)
    right = UnitScaling(0, 70.0, 100.0, (85.0, 0.0), 2.0)
    moved = pts + displacements(pts, [left, right])
    assert np.allclose(moved[:31], left.apply(pts[:31]))
    assert np.allclose(moved[70:], right.apply(pts[70:]))
    # the bridge's ends move with their units, its middle linearly between them
    assert moved[30, 0] == pytest.approx(45.0) and moved[70, 0] == pytest.approx(55.0)
    assert np.all(np.diff(moved[30:71, 0]) > 0)


def test_ramp_translation_keeps_the_start_and_moves_the_end():
    pts = line()
    out = ramp_translation(pts, 40.0, 60.0, (0.0, 10.0))
    assert np.allclose(out[:41], pts[:41])
    assert np.allclose(out[60:], pts[60:] + [0.0, 10.0])
    assert out[50, 1] == pytest.approx(5.0)


def test_carry_moves_points_with_a_nearby_rod_and_keeps_fixed_ones():
    curve = np.array([[-10.0, 5.0], [0.0, 5.0], [10.0, 5.0]])
    rods = np.array([[0.0, 0.0], [100.0, 0.0]])
    moved = rods + [[0.0, 1.0], [0.0, 0.0]]
    out = carry_curve(curve, rods, moved)
    assert out[1, 1] == pytest.approx(6.0, abs=1e-3)  # next to the moving rod: moves with it
    assert np.array_equal(out[[0, -1]], curve[[0, -1]])  # the ends stay at their eyelets
    assert np.allclose(carry_curve(curve, rods, rods), curve)


def _hugging_curve(rods):
    """A taut string around six rods (5 mm discs), ends far below."""
    from pipeline.geom.taut.path import taut_path

    t = np.linspace(-np.pi / 2, 1.5 * np.pi - 0.3, 400)
    loop = np.stack([25 + 38 * np.cos(t), 10 + 22 * np.sin(t)], axis=1)
    loose = np.vstack([[[25.0, -60.0]], loop, [[5.0, -60.0]]])
    return taut_path(loose, rods, np.full(len(rods), 5.0)).sample(0.5)


# distinct x (10 mm apart): the moves below never swap two rods' x order, which would
# change the ray-based word by a braid automorphism without any real crossing
RODS = np.array([[0.0, 0.0], [10.0, 20.0], [20.0, 0.0], [30.0, 20.0], [40.0, 0.0], [50.0, 20.0]])


def _drift(seed, carry, reach=None, moving=slice(None)):
    """Rods spread out 1.2 mm a step (a quarter of the 5 mm clearance, with a seeded
    wobble) for 12 steps, 14 mm in all, the string carried along (as when the layout
    returns stationary rods to their place); only the rods ``moving``, the curve
    carried within ``reach`` of them if given. Returns whether it kept its class."""
    rng = np.random.default_rng(seed)
    out = RODS - RODS.mean(axis=0)
    out = out / np.hypot(*out.T)[:, None]
    velocity = 1.2 * (out * [0.3, 1.0] + rng.uniform(-0.2, 0.2, out.shape))  # mostly vertical: x order kept
    still = np.ones(len(RODS), dtype=bool)
    still[moving] = False
    velocity[still] = 0.0
    curve, before = _hugging_curve(RODS), RODS
    word = homotopy_word(curve, before)
    for _ in range(12):
        after = before + velocity
        carried = carry_curve(curve, before, after, reach=reach) if carry else curve.copy()
        if homotopy_word(carried, after) != word:
            return False
        curve, before = carried, after
    return True


@pytest.mark.parametrize("seed", range(10))
def test_carry_keeps_the_homotopy_class_relative_to_the_rods(seed):
    """The string moves with the rods and never crosses a rod centre."""
    assert _drift(seed, carry=True)


def test_a_string_left_behind_loses_its_class():
    """Control: without carrying, 14 mm of drift takes rods across the string."""
    assert not all(_drift(seed, carry=False) for seed in range(10))


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("moving", [slice(None), slice(0, 3), slice(3, 6)], ids=["all", "left", "right"])
def test_a_carry_within_reach_keeps_the_class_too(seed, moving):
    """The following's carry (only the points within 30 mm, six disc radii, of a rod that
    moves): the class is kept when all rods move and when half of them do, the seam
    between carried and still points lying along the string."""
    assert _drift(seed, carry=True, reach=30.0, moving=moving)


def test_a_reach_below_the_discs_loses_the_class():
    """Control: carrying only the points within half a millimetre of a moving rod leaves
    the string behind, as not carrying it does."""
    assert not all(_drift(seed, carry=True, reach=0.5) for seed in range(10))


def test_a_carry_within_reach_moves_the_near_points_as_the_full_carry_and_no_others():
    rng = np.random.default_rng(7)
    curve = np.cumsum(rng.normal(0.0, 0.5, (3000, 2)), axis=0) * [4.0, 1.0]
    rods = np.array([[x, y] for x in np.linspace(curve[:, 0].min(), curve[:, 0].max(), 8)
                     for y in (curve[:, 1].min(), curve[:, 1].max())])
    after = rods.copy()
    after[:4] += [0.8, -0.5]   # one end's rods move
    full, near = carry_curve(curve, rods, after), carry_curve(curve, rods, after, reach=25.0)
    gap = np.hypot(curve[:, None, 0] - rods[None, :4, 0], curve[:, None, 1] - rods[None, :4, 1]).min(axis=1)
    inside = gap <= 25.0
    inside[[0, -1]] = False
    assert inside.any() and (~inside).any()
    assert np.array_equal(near[~inside], curve[~inside])   # the rest stay, the ends too
    assert np.allclose(near[inside], full[inside], rtol=0.0, atol=1e-12)
    assert np.any(full[~inside] != curve[~inside])   # where the full carry moves them a little
