"""The stacked linkage: a crank–slider per slider, each on its own shaft and at its own
level under the plate, the shafts turned together 1:1 by a timing belt.

Each slider's crank–slider is in-line (the shaft on the track's line, ``l − r`` inward
of the arm's pin at tight), turns half a turn (r = S/2) and has l = 2r (pressure angle
asin ½ = 30°). What is free is the arm's length ``b`` — it slides the shaft along the
track — and the order of the levels. Level collisions are pairwise
(:func:`pipeline.geom.mechanism.check.stacked_pair_gap`: the higher slider's shaft in the lower
level, the lower slider's arm pin in the higher one), so the search precomputes every
pair's gap for every pair of arm lengths and both orders, then places the sliders level
by level from the top, backtracking, taking at each level the first slider and arm that
keep their gap with every slider above (and their arms with every other arm).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pipeline.geom.mechanism import check as ck
from pipeline.geom.mechanism import synthesis as sy

ARMS_MM = (30.0, -30.0, 0.0, 55.0, -55.0, 80.0, -80.0, 110.0, 140.0)  # signed: along the track outward (+) or in
RATIO = 2.0
SCREEN_STEP_DEG = 2.0
MAX_NODES = 200_000  # backtracking nodes before giving up


def _crank(s, arm):
    r = s.stroke_mm / 2.0
    shaft = sy.pin_tight(s, arm) - (RATIO * r - r) * np.asarray(s.u)
    got = sy.crank_for(s, shaft, 180.0, 1, arm)
    if got is None:
        return None
    r, length, dead = got
    return replace(s, crank_mm=r, coupler_mm=length, dead_deg=math.degrees(dead), finish_deg=180.0, arm_mm=arm), \
        tuple(map(float, shaft))


def stacked_linkage(sliders, stack):
    """(a stacked linkage whose levels clear each other, or None; why not) (module
    docstring)."""
    if len(sliders) < 2:
        return None, "one slider needs no stack"
    if len({s.finish_t for s in sliders}) > 1:
        return None, "a crank–slider cannot dwell for a later group"
    th = np.arange(0.0, 180.0 + 1e-9, SCREEN_STEP_DEG)
    options = {}
    for s in sliders:
        for arm in ARMS_MM:
            got = _crank(s, arm)
            if got is not None:
                options[(s.index, arm)] = got
    probe = sy.Mechanism("linkage", (), 180.0, 1, ())
    paths, arms = {}, {}
    for key, (s, shaft) in options.items():
        m = replace(probe, shafts=(shaft,))
        one = replace(s, shaft=0)
        paths[key] = ck.level_paths(m, one, th)
        sv = sy.slider_s_at(m, one, th)
        arms[key] = np.asarray(s.tight)[None, :] + sv[:, None] * np.asarray(s.u)[None, :]
    need = stack.clearance

    def pair_ok(hi, lo):
        (a, sa), (b, sb) = options[hi], options[lo]
        gap, _ = ck.stacked_pair_gap(a, b, sa, sb, paths[hi], paths[lo], stack)
        if gap < need:
            return False
        arm_gap = float(np.min(ck._seg_seg(arms[hi], paths[hi][1], arms[lo], paths[lo][1]))) - \
            ck.arm_radius(a, stack) - ck.arm_radius(b, stack)
        return arm_gap >= need

    cache = {}

    def ok(hi, lo):
        if (hi, lo) not in cache:
            cache[(hi, lo)] = pair_ok(hi, lo)
        return cache[(hi, lo)]

    ids = [s.index for s in sliders]
    for n, i in enumerate(ids):  # a pair that clears in neither order with any arms rules the stack out
        for j in ids[n + 1:]:
            if not any(ok((i, a), (j, b)) or ok((j, b), (i, a)) for a in ARMS_MM for b in ARMS_MM
                       if (i, a) in options and (j, b) in options):
                return None, (f"sliders {i} and {j} are too close: with any arm, one's shaft or pin runs into the "
                              "other's crank disc or coupler")
    nodes = 0

    def place(done):
        nonlocal nodes
        if len(done) == len(ids):
            return done
        used = {i for i, _ in done}
        for i in ids:
            if i in used:
                continue
            for arm in ARMS_MM:
                key = (i, arm)
                nodes += 1
                if key not in options or nodes > MAX_NODES:
                    continue
                if all(ok(d, key) for d in done):
                    got = place(done + [key])
                    if got:
                        return got
        return None

    found = place([])
    if not found:
        return None, "no order of the levels clears every pair"
    made, shafts = [], []
    for level, key in enumerate(found):
        s, shaft = options[key]
        made.append(replace(s, shaft=len(shafts), layer=level))
        shafts.append(shaft)
    made.sort(key=lambda s: s.index)
    return sy.Mechanism("linkage", tuple(shafts), 180.0, 1, tuple(made)), ""
