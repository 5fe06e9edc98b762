"""Tests for :mod:`pipeline.geom.occlusion`: closed forms, brute force and certificates.

Certificates (checked on every plan that claims feasibility): intervals pairwise disjoint with every
gap ≥ slack_mm − 1e-9 and slack_mm the smallest gap, each centre u·position inside its window, each
position on its stretched path and outside its stretched forbidden discs (checked in the unstretched
frame through an independent inverse), rods at their stretched fixed positions, block length at least
the sum of widths, and determinism.
"""

from __future__ import annotations

import functools
import itertools
import json
import math

import numpy as np
import pytest

from pipeline.geom.occlusion import Element, element_window, lower_bound_block_length, plan_occlusion
from pipeline.geom.schedule import schedule_on_axis

TOL = 1e-9


# --------------------------------------------------------------------------- helpers (independent)


def unit(deg):
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


def stretch(p, deg, k, c):
    u, c = unit(deg), np.asarray(c, float)
    d = np.asarray(p, float) - c
    return c + d + (k - 1) * np.outer(d @ u, u).reshape(d.shape)


def seg_dist(a, b, p):
    a, b, p = map(np.asarray, (a, b, p))
    d = b - a
    t = 0.0 if d @ d == 0 else min(max((p - a) @ d / (d @ d), 0.0), 1.0)
    return float(np.linalg.norm(a + t * d - p))


def path_dist(path, p):
    path = np.asarray(path, float)
    if len(path) == 1:
        return float(np.linalg.norm(path[0] - p))
    return min(seg_dist(a, b, p) for a, b in zip(path[:-1], path[1:]))


def earliest(win, need):
    for lo, hi in sorted(win):
        if hi >= need:
            return max(lo, need)
    return None


def brute_force(windows, widths):
    """Feasible iff some order admits a leftmost placement (exact for a fixed order)."""
    for order in itertools.permutations(range(len(widths))):
        end = -math.inf
        for i in order:
            p = earliest(windows[i], end + widths[i] / 2)
            if p is None:
                break
            end = p + widths[i] / 2
        else:
            return True
    return False


def check_schedule(windows, widths, cent, slack):
    cent, widths = np.asarray(cent), np.asarray(widths, float)
    for c, win in zip(cent, windows):
        assert any(lo - TOL <= c <= hi + TOL for lo, hi in win)
    o = np.argsort(cent)
    gaps = (cent[o][1:] - widths[o][1:] / 2) - (cent[o][:-1] + widths[o][:-1] / 2)
    if len(gaps):
        assert gaps.min() >= -TOL
        assert gaps.min() == pytest.approx(slack, abs=TOL)


def check_plan(plan, elements, centre):
    """The certificate of a feasible plan (see the module docstring)."""
    assert plan.feasible
    assert 0 <= plan.axis_deg < 180 and plan.stretch >= 1
    u, k = unit(plan.axis_deg), plan.stretch
    assert [p.key for p in plan.placements] == [e.key for e in elements]
    centres = []
    for e, pl in zip(elements, plan.placements):
        pos = np.array(pl.position)
        lo, hi = pl.interval
        assert hi - lo == pytest.approx(e.width_mm, abs=TOL)
        c = (lo + hi) / 2
        centres.append(c)
        assert u @ pos == pytest.approx(c, abs=1e-8)
        assert any(a - TOL <= c <= b + TOL for a, b in pl.window)
        assert np.allclose(pl.window, element_window(e, plan.axis_deg, k, centre), atol=TOL)
        # on the stretched path (the stretch is affine: the image of the polyline is a polyline)
        assert path_dist(stretch(e.path, plan.axis_deg, k, centre), pos) <= TOL
        back = stretch(pos, plan.axis_deg, 1 / k, centre)
        assert np.allclose(plan.unstretch_point(pos), back, atol=TOL)
        for cx, cy, r in e.forbidden:
            assert math.hypot(back[0] - cx, back[1] - cy) >= r - TOL
        if len(e.path) == 1:
            assert np.allclose(pos, stretch(e.path[0], plan.axis_deg, k, centre), atol=TOL)
    iv = sorted(p.interval for p in plan.placements)
    gaps = [b[0] - a[1] for a, b in zip(iv, iv[1:])]
    if gaps:
        assert plan.slack_mm >= 0
        assert min(gaps) >= plan.slack_mm - TOL
        assert min(gaps) == pytest.approx(plan.slack_mm, abs=TOL)
    assert plan.block_length_mm == pytest.approx(iv[-1][1] - iv[0][0], abs=TOL)
    assert plan.block_length_mm >= lower_bound_block_length(elements) - TOL
    assert list(plan.order) == [elements[i].key for i in np.argsort(centres, kind="stable")]


def rod(key, xy, w=6.0):
    return Element(key, w, np.array([xy], float))


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("shift", [(0, 0), (12.5, -3), (-40, 7)])
@pytest.mark.parametrize("phi", [0.0, 30.0, 90.0, 135.0])
def test_two_rods_ten_apart(shift, phi):
    a = np.array(shift, float)
    b = a + 10 * unit(phi)
    els = [rod("a", a), rod("b", b)]
    plan = plan_occlusion(els, (1.0, 2.0))
    check_plan(plan, els, (1.0, 2.0))
    assert plan.axis_deg == pytest.approx(phi, abs=1e-9)
    assert plan.stretch == 1.0
    assert plan.slack_mm == pytest.approx(4.0, abs=TOL)
    pa = unit(phi) @ a
    assert np.allclose(plan.placements[0].interval, (pa - 3, pa + 3), atol=TOL)
    assert np.allclose(plan.placements[1].interval, (pa + 7, pa + 13), atol=TOL)
    assert plan.block_length_mm == pytest.approx(16.0, abs=TOL)


@pytest.mark.parametrize("max_stretch", [1.0, 4.0, 10.0])
def test_coincident_rods_infeasible(max_stretch):
    els = [rod("a", (3, 4)), rod("b", (3, 4))]
    plan = plan_occlusion(els, (0.0, 0.0), max_stretch=max_stretch)
    assert not plan.feasible
    assert plan.stretch == max_stretch
    assert plan.slack_mm == pytest.approx(-6.0, abs=TOL)   # full overlap in the best attempt
    assert 0 <= plan.axis_deg < 180


@pytest.mark.parametrize("d, w, phi", [(4.0, 6.0, 0.0), (4.0, 6.0, 63.0), (5.0, 9.0, 170.0),
                                       (2.0, 7.0, 45.0), (8.0, 6.0, 20.0)])
def test_two_rods_need_stretch(d, w, phi):
    """k(θ) = w / (d |cos(θ − φ)|) is least on the joining line: k = max(1, w / d)."""
    c = (3.0, -2.0)
    els = [rod("a", (1, 1), w), rod("b", np.array((1, 1)) + d * unit(phi), w)]
    plan = plan_occlusion(els, c)
    check_plan(plan, els, c)
    k = max(1.0, w / d)
    assert k <= plan.stretch <= k * (1 + 1e-3)
    assert plan.axis_deg == pytest.approx(phi, abs=1e-9)
    for e, pl in zip(els, plan.placements):
        assert np.allclose(pl.position, plan.stretch_point(e.path[0]), atol=TOL)


@pytest.mark.parametrize("d, w, phi", [(4.0, 6.0, 0.0), (4.0, 6.0, 63.0), (2.0, 7.0, 45.0)])
def test_a_tight_lower_bound_gives_one_stretch_under_last_bit_noise(d, w, phi):
    """Two rods closer than their width: the lower bound k = w / d is met with no slack,
    so the schedule at exactly k is a coin toss on the last bit. Moving every coordinate
    by one ulp must leave the stretch within 1e-12 of itself (not 1e-3 apart, the
    bisection's tolerance, as when the toss decided it)."""
    rng = np.random.default_rng(5)
    a, b = np.array((1.0, 1.0)), np.array((1.0, 1.0)) + d * unit(phi)
    got = []
    for _ in range(12):
        pa, pb = (np.nextafter(p, p + rng.choice((-1.0, 1.0), size=2)) for p in (a, b))
        got.append(plan_occlusion([rod("a", pa, w), rod("b", pb, w)], (3.0, -2.0)).stretch)
    assert max(got) - min(got) <= 1e-12 * max(got)
    assert w / d <= min(got) and max(got) <= w / d * (1 + 1e-6)


def test_three_collinear_rods_stretch():
    """Rods at 0, 4, 6 on x with width 6: the 2 mm pair binds, k = 3; no other direction does better."""
    els = [rod("a", (0, 0)), rod("b", (4, 0)), rod("c", (6, 0))]
    plan = plan_occlusion(els, (0, 0))
    check_plan(plan, els, (0, 0))
    assert 3.0 <= plan.stretch <= 3.0 * (1 + 1e-3)
    assert plan.axis_deg == 0.0


@pytest.mark.parametrize("n", [2, 3, 4])
def test_parallel_sections_are_staggered(n):
    els = [Element(f"section {i}", 6.0, np.array([[0.0, 5.0 * i], [20.0, 5.0 * i]]),
                   ((10.0, 5.0 * i, 2.0),) if i % 2 else ()) for i in range(n)]
    plan = plan_occlusion(els, (10.0, 5.0))
    check_plan(plan, els, (10.0, 5.0))
    assert plan.stretch == 1.0
    # the x-axis is a candidate, so the plan's slack is at least the slack found there; without
    # discs that is (20 − (n − 1)·6) / (n − 1) (evenly spread), with them at most that
    _, on_x = schedule_on_axis([element_window(e, 0.0) for e in els], [6.0] * n)
    assert plan.slack_mm >= on_x - TOL
    free = [Element(e.key, e.width_mm, e.path) for e in els]
    _, on_x_free = schedule_on_axis([element_window(e, 0.0) for e in free], [6.0] * n)
    assert on_x_free == pytest.approx((20 - 6 * (n - 1)) / (n - 1), abs=TOL)
    assert on_x <= on_x_free + TOL


def test_element_window_closed_form():
    e = Element("s", 3.0, np.array([[0.0, 0.0], [10.0, 0.0]]), ((5.0, 0.0, 2.0),))
    assert element_window(e, 0.0) == ((0.0, 3.0), (7.0, 10.0))
    assert np.allclose(element_window(e, 0.0, 2.0, (1.0, 0.0)), ((-1.0, 5.0), (13.0, 19.0)))
    assert np.allclose(element_window(e, 90.0), ((0.0, 0.0),))
    assert element_window(Element("r", 3.0, np.array([[0.5, 0.5]]), ((0.0, 0.0, 1.0),)), 0.0) == ()
    # tangent disc removes nothing; a disc through a vertex cuts both neighbouring segments
    assert element_window(Element("t", 1.0, np.array([[0, 0], [10, 0]]), ((5, 1, 1),)), 0) == ((0, 10),)
    v = Element("v", 1.0, np.array([[0, 0], [5, 0], [5, 5]]), ((5, 0, 1),))
    assert np.allclose(element_window(v, 0.0), ((0.0, 4.0), (5.0, 5.0)))


def test_stretch_point_and_bounds():
    plan = plan_occlusion([rod("a", (0, 0)), rod("b", (0, 10))], (1.0, 1.0))
    assert plan.axis_deg == 90.0 and plan.stretch == 1.0
    p = np.array([[3.0, 5.0], [-2.0, 7.0]])
    assert np.allclose(plan.stretch_point(p), p)
    assert lower_bound_block_length([rod("a", (0, 0), 2.5), rod("b", (1, 1), 4.0)]) == 6.5
    assert np.allclose(stretch((3.0, 5.0), 0.0, 2.0, (1.0, 1.0)), (5.0, 5.0))


def test_input_validation():
    with pytest.raises(ValueError):
        plan_occlusion([rod("a", (0, 0)), rod("a", (9, 0))], (0, 0))
    with pytest.raises(ValueError):
        Element("a", 0.0, np.array([[0.0, 0.0]]))
    with pytest.raises(ValueError):
        Element("a", 1.0, np.array([[0.0, 0.0]]), ((0.0, 0.0, -1.0),))
    empty = plan_occlusion([], (0, 0))
    assert empty.feasible and empty.placements == () and empty.block_length_mm == 0.0


# --------------------------------------------------------------------------- 1-D core


@pytest.mark.parametrize("windows, widths, slack", [
    ([[(0, 0)], [(10, 10)]], [6, 6], 4.0),
    ([[(0, 20)]] * 3, [6, 6, 6], 4.0),
    ([[(0, 20)], [(5, 5)]], [4, 2], 12.0),
    ([[(0, 0)], [(3, 3)]], [6, 6], None),
])
def test_schedule_closed_form(windows, widths, slack):
    cent, s = schedule_on_axis(windows, widths)
    if slack is None:
        assert cent is None and s == -math.inf
    else:
        check_schedule(windows, widths, cent, s)
        assert s == pytest.approx(slack, abs=TOL)


@pytest.mark.parametrize("windows", [
    [[(1, 9)], [(2, 2)]],                                                       # plain EDF starts A at 0
    [[(1, 11.5)], [(2, 11)], [(5.5, 5.5)], [(7.5, 7.5)], [(9.5, 9.5)], [(11.5, 11.5)]],
])
def test_edf_needs_forbidden_regions(windows):
    """Instances where non-idling EDF fails but a placement exists; GJST's regions find it."""
    widths = [2.0] * len(windows)
    assert brute_force(windows, widths)
    cent, s = schedule_on_axis(windows, widths, exact_limit=0)
    check_schedule(windows, widths, cent, s)


def equal_width_instance(seed):
    """Tight one-interval windows (many points) where plain EDF often idles wrongly: width 2."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    lo = rng.uniform(0, 1.8 * n, n)
    return [[(a, a + rng.choice([0.0, rng.uniform(0, 8)]))] for a in lo], [2.0] * n


def unequal_instance(seed):
    """Windows of up to three pieces, widths 0.5–3.5."""
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(2, 7))
    windows = []
    for _ in range(n):
        lo = np.sort(rng.uniform(0, 2.2 * n, int(rng.integers(1, 4))))
        windows.append([(a, a + rng.choice([0.0, rng.uniform(0, 3)])) for a in lo])
    return windows, list(rng.uniform(0.5, 3.5, n))


@pytest.mark.parametrize("seed", range(60))
def test_edf_equal_widths_matches_brute_force(seed):
    """Equal widths, one-interval windows: EDF with forbidden regions is exact (MILP disabled)."""
    windows, widths = equal_width_instance(seed)
    cent, s = schedule_on_axis(windows, widths, exact_limit=0)
    assert (cent is not None) == brute_force(windows, widths)
    if cent is not None:
        check_schedule(windows, widths, cent, s)


@pytest.mark.parametrize("seed", range(40))
def test_milp_matches_brute_force(seed):
    """Unequal widths and windows of up to three pieces: greedy + MILP is exact for n <= 14."""
    windows, widths = unequal_instance(seed)
    cent, s = schedule_on_axis(windows, widths)
    assert (cent is not None) == brute_force(windows, widths)
    if cent is not None:
        check_schedule(windows, widths, cent, s)


def test_instance_sets_exercise_each_stage():
    """Guard the two tests above against trivial sets: both outcomes occur, plain EDF fails on some
    feasible equal-width instances (so the forbidden regions matter), and the greedy fails on some
    feasible unequal ones (so the MILP matters)."""
    from pipeline.geom.schedule import _edf, _merge

    feas = plain_fails = 0
    for seed in range(60):
        windows, widths = equal_width_instance(seed)
        ok = brute_force(windows, widths)
        feas += ok
        plain_fails += ok and _edf([_merge(v) for v in windows], np.array(widths)) is None
    assert 10 <= feas <= 50 and plain_fails >= 5
    feas = milp_needed = 0
    for seed in range(40):
        windows, widths = unequal_instance(seed)
        ok = brute_force(windows, widths)
        feas += ok
        milp_needed += ok and schedule_on_axis(windows, widths, exact_limit=0)[0] is None
    assert 8 <= feas <= 32 and milp_needed >= 3


# --------------------------------------------------------------------------- plans on random layouts


def random_layout(seed, n_rods=None, n_sections=None, size=None):
    rng = np.random.default_rng(seed)
    n_rods = int(rng.integers(0, 4)) if n_rods is None else n_rods
    n_sections = int(rng.integers(1, 5)) if n_sections is None else n_sections
    size = float(rng.choice([20.0, 40.0, 70.0])) if size is None else size
    els = [rod(f"rod {i}", rng.uniform(0, size, 2), float(rng.uniform(4, 9))) for i in range(n_rods)]
    for i in range(n_sections):
        m = int(rng.integers(2, 5))
        path = rng.uniform(0, size, 2) + np.cumsum(rng.normal(0, size / 6, (m, 2)), axis=0)
        discs = tuple((*(path[rng.integers(m)] + rng.normal(0, 2, 2)), float(rng.uniform(1, 4)))
                      for _ in range(int(rng.integers(0, 3))))
        els.append(Element(f"section {i}", float(rng.uniform(4, 9)), path, discs))
    return els, tuple(rng.uniform(0, size, 2))


@functools.lru_cache(maxsize=None)
def random_plan(seed):
    els, c = random_layout(seed)
    return els, c, plan_occlusion(els, c, angle_step_deg=3.0, max_candidates=400)


@pytest.mark.parametrize("seed", range(24))
def test_random_layout_certificates(seed):
    els, c, plan = random_plan(seed)
    if plan.feasible:
        check_plan(plan, els, c)
    else:
        assert plan.stretch == 4.0 and len(plan.placements) == len(els)


def test_random_layouts_exercise_stretching():
    plans = [random_plan(seed)[2] for seed in range(24)]
    assert sum(p.feasible for p in plans) >= 16
    assert sum(p.feasible and p.stretch > 1 for p in plans) >= 2
    assert sum(p.feasible and p.stretch == 1 for p in plans) >= 2


def test_rods_only_stretch_is_minimal_on_the_grid():
    """Rods only: k*(θ) = max over axis-adjacent pairs of (w_i + w_j) / (2 |Δ_ij|); the plan's k is the
    best over every grid direction (it searches more directions, so it can only be lower)."""
    els, c = random_layout(7, n_rods=5, n_sections=0, size=15.0)
    plan = plan_occlusion(els, c, max_stretch=50.0)
    check_plan(plan, els, c)
    pts = np.array([e.path[0] for e in els])
    w = np.array([e.width_mm for e in els])
    best = math.inf
    for deg in np.arange(0.0, 180.0, 1.0):
        q = pts @ unit(deg)
        o = np.argsort(q)
        gap = np.diff(q[o])
        need = (w[o][1:] + w[o][:-1]) / 2
        best = min(best, max(1.0, np.max(need / np.maximum(gap, 1e-300))))
    assert plan.stretch <= best * (1 + 1e-3) + 1e-12


def test_determinism_and_dict():
    els, c = random_layout(3, n_rods=3, n_sections=4, size=25.0)
    a = plan_occlusion(els, c)
    copies = [Element(e.key, e.width_mm, e.path.copy(), e.forbidden) for e in els]
    b = plan_occlusion(copies, c)
    assert a == b
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())


# ---------------------------------------------------------------- forbidden regions


def _old_gjst_regions(r, d, p):
    """Reference: ``_gjst_regions`` as it was before the regions became sorted components
    (a list, and passes over it), to compare float for float."""
    from pipeline.geom.forbidden import _outside

    regions = []
    tol = 1e-12 * (1.0 + np.max(np.abs(d)))
    for ri in np.unique(r)[::-1]:
        ds = np.sort(d[r >= ri])
        cmin = np.inf
        for m, dj in enumerate(ds, start=1):
            if m < len(ds) and ds[m] == dj:
                continue
            sigma = dj
            for _ in range(m):
                sigma = _outside(sigma - p, regions, forward=False)
            cmin = min(cmin, sigma)
        if cmin < ri - tol:
            return None
        if cmin < ri + p:
            regions.append((cmin - p, ri))
    return regions


@pytest.mark.parametrize("seed", range(200))
def test_regions_push_a_point_out_as_passes_over_the_intervals_do(seed):
    """_Regions (the union's components, a binary search) gives the float that repeated
    passes over the intervals give, for every prefix of the intervals, at random points
    and at every interval's ends; with overlapping, nested, touching, repeated and
    empty intervals on a coarse grid, so that ties happen."""
    from pipeline.geom.forbidden import _outside, _Regions

    rng = np.random.default_rng(seed)
    grid = rng.choice([0.5, 1.0, 0.1])
    intervals = []
    for _ in range(int(rng.integers(1, 25))):
        a = float(rng.integers(-20, 20)) * grid
        intervals.append((a, a + float(rng.integers(-1, 8)) * grid))
    if seed % 5 == 0:
        intervals += intervals[: len(intervals) // 2]
    regions = _Regions()
    for n, interval in enumerate(intervals, start=1):
        regions.append(interval)
        assert len(regions) == n
        ends = [v for ab in intervals[:n] for v in ab]
        points = ends + [e + t for e in ends for t in (-grid / 2, grid / 2)] + list(rng.uniform(-30, 30, 20))
        for x in points:
            for forward in (False, True):
                assert regions.outside(x, forward) == _outside(x, intervals[:n], forward), (intervals[:n], x)
        lo, hi = np.array(regions.lo), np.array(regions.hi)
        assert np.all(lo < hi) and np.all(hi[:-1] <= lo[1:])  # sorted, disjoint components


@pytest.mark.parametrize("seed", range(60))
def test_forbidden_regions_and_the_schedule_are_as_before(seed):
    """The GJST regions (the back-schedules run side by side, the regions kept as their
    union's components) decide every equal-width instance as the list did: the same None,
    the same regions and the same EDF placement, float for float."""
    from pipeline.geom.forbidden import _gjst_regions, _Regions
    from pipeline.geom.schedule import _edf, _merge

    windows, widths = equal_width_instance(seed)
    wins = [_merge(v) for v in windows]
    p = float(max(widths))
    lo = np.array([w[0, 0] for w in wins]) - p / 2
    hi = np.array([w[-1, 1] for w in wins]) + p / 2
    new, old = _gjst_regions(lo, hi, p), _old_gjst_regions(lo, hi, p)
    assert (new is None) == (old is None)
    if new is not None:
        assert bool(new) == bool(old)
        components = _Regions()
        for interval in old:
            components.append(interval)
        assert list(new) == list(components) and len(new) == len(old)   # float for float
        a = _edf(wins, np.full(len(wins), p), new)
        b = _edf(wins, np.full(len(wins), p), old)
        assert (a is None) == (b is None) and (a is None or a.tolist() == b.tolist())


@pytest.mark.parametrize("seed", range(40))
def test_forbidden_regions_of_larger_instances_are_as_before(seed):
    """Larger and tighter instances (10 to 60 jobs, releases and deadlines on a coarse
    grid, so that back-schedules meet regions and tie): the regions, float for float, or
    the same refusal."""
    from pipeline.geom.forbidden import _gjst_regions, _Regions

    rng = np.random.default_rng(1000 + seed)
    n, p = int(rng.integers(10, 61)), float(rng.choice([1.0, 2.5, 3.0]))
    r = rng.integers(0, 6 * n, n).astype(float) * (p / 2)      # 26 of the 40 have regions, 14 refuse
    d = r + p + rng.integers(0, 8, n).astype(float) * (p / 2)
    new, old = _gjst_regions(r, d, p), _old_gjst_regions(r, d, p)
    assert (new is None) == (old is None)
    if new is not None:
        components = _Regions()
        for interval in old:
            components.append(interval)
        assert list(new) == list(components) and len(new) == len(old)


@pytest.mark.parametrize("seed", range(40))
def test_kept_chains_cut_at_each_change_are_the_chains_from_scratch(seed):
    """schedule's kept back-schedules, one per deadline (the rows of one array): with
    regions appended between runs anywhere (also across the chains' earlier steps, which
    the GJST regions themselves rarely do), cutting them at each changed component and
    running them on gives the starts that each chain run from scratch with today's
    regions gives, float for float; chains not asked to run are cut but not stepped."""
    from pipeline.geom.forbidden import _cut_chains, _Regions, _run_chains

    rng = np.random.default_rng(2000 + seed)
    p = float(rng.choice([1.0, 2.5, 0.7]))
    regions = _Regions()
    deadlines = np.unique(rng.integers(20, 60, 4) * 0.5)
    starts = np.zeros((len(deadlines), 60))
    starts[:, 0] = deadlines
    steps = np.zeros(len(deadlines), dtype=np.int64)
    m = np.zeros(len(deadlines), dtype=np.int64)
    for _ in range(12):
        a = float(rng.integers(-20, 60)) * 0.5
        changed = regions.append((a, a + float(rng.integers(0, 12)) * 0.5))
        if changed is not None:
            _cut_chains(starts, steps, p, *changed)
        rows = np.flatnonzero(rng.random(len(deadlines)) < 0.7)
        m[rows] += rng.integers(0, 4, len(rows))
        _run_chains(starts, steps, rows, m[rows], p, regions)
        for j in rows:
            x = deadlines[j]
            for _ in range(int(m[j])):
                x = regions.outside(x - p, False)
            assert steps[j] == m[j] and starts[j, m[j]] == x


@pytest.mark.parametrize("seed", range(24))
def test_candidate_angles_in_blocks_are_those_of_all_pairs_at_once(seed, monkeypatch):
    """The critical angles found a block of rows at a time (blocks made small here, so
    that an instance spans many) equal those of every pair at once (one block, which is
    how they were found before): with elements of several points, fixed and not, on a
    lattice (equal angles from many pairs, angles at 0 and 180) and not, with the cap
    biting and not; none, one and two points too."""
    import pipeline.geom.directions as directions

    rng = np.random.default_rng(3000 + seed)
    n = int(rng.integers(0, 3)) if seed < 3 else int(rng.integers(20, 160))
    pts = (rng.integers(0, 12, (n, 2)) * 2.5 if seed % 2 else np.round(rng.uniform(0, 300, (n, 2)), 3)).astype(float)
    k = max(1, n // 4)
    owner = np.sort(rng.integers(0, k, n)) if n else np.zeros(0, dtype=int)
    fixed = rng.random(k) < 0.5
    cap = int(rng.choice([60, 400, 2000]))
    step = float(rng.choice([1.0, 7.5]))
    monkeypatch.setattr(directions, "PAIR_BLOCK", 1 << 40)
    want = directions.candidate_angles(pts, owner, fixed, step, cap, 1e-9)
    monkeypatch.setattr(directions, "PAIR_BLOCK", 97)
    got = directions.candidate_angles(pts, owner, fixed, step, cap, 1e-9)
    assert got.shape == want.shape and np.array_equal(got, want)
    assert n < 3 or 97 // n < n - 1   # several blocks
