"""The cell test's search over the orders of passes that share rods
(pipeline.geom.taut.certify): exhaustive while small, bounded beyond (issue #11: at 8
shared rods a failing certification tried all 256 orders)."""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.taut import certify
from pipeline.geom.taut.path import taut_path

R = 5.0


def _two_strands_round(n: int):
    """n discs on an arc of radius 100 mm and two strands round its outside, one farther
    out than the other: every disc carries both passes over a shared angle."""
    ang = np.linspace(math.pi * 0.25, math.pi * 0.75, n)
    centres = np.stack([100 * np.cos(ang), 100 * np.sin(ang)], axis=1)
    out = [np.stack([r * np.cos(np.linspace(0.1 * math.pi, 0.9 * math.pi, 60)),
                     r * np.sin(np.linspace(0.1 * math.pi, 0.9 * math.pi, 60))], axis=1) for r in (112.0, 125.0)]
    paths = [taut_path(s, centres, np.full(n, R)) for s in out]
    assert all(len(p.contacts) == n for p in paths)
    return paths, out


def _count_checks(monkeypatch, paths, strands, plain_too=False):
    calls = []

    def never(curves, reference, **kw):
        calls.append(1)
        return type("Check", (), {"ok": False})()

    monkeypatch.setattr(certify, "check_signed_code", never)
    assert certify.certified_curves(paths, (), 0, 1.0, strands, plain_too) is None
    return len(calls)


def test_a_few_shared_rods_are_searched_in_every_order(monkeypatch):
    paths, strands = _two_strands_round(5)  # 2**5 = 32 orders, within EXHAUSTIVE_ORDERS
    assert _count_checks(monkeypatch, paths, strands) == 2 ** 5


def test_many_shared_rods_try_the_loose_order_and_each_flip_only(monkeypatch):
    paths, strands = _two_strands_round(8)  # 256 orders: beyond the exhaustive bound
    assert _count_checks(monkeypatch, paths, strands) == 1 + 8
    assert _count_checks(monkeypatch, paths, None) == 2 ** 8  # no curves to order by: as before


def test_the_first_order_tried_is_the_loose_strings():
    paths, strands = _two_strands_round(8)
    shared = {d: v for d, v in certify.passes_by_disc(paths).items() if len(v) > 1}
    first = next(certify._hinted_orders(paths, strands, shared))
    assert all([k for k, _ in stack] == [0, 1] for stack in first)  # the strand nearer the rods inside
    flipped = next(certify._hinted_orders(paths, strands[::-1], shared))
    assert all([k for k, _ in stack] == [1, 0] for stack in flipped)


def test_plain_too_searches_the_loose_order_first_and_the_plain_orders_after(monkeypatch):
    """What follow_motion asks for (``plain_too``): beyond the exhaustive bound, the loose order
    and its flips, then the plain search's first 256 orders, so every step the plain
    search certified still passes; up to the bound it is the one exhaustive search."""
    many, many_strands = _two_strands_round(8)      # 2⁸ orders, beyond the exhaustive 64
    few, few_strands = _two_strands_round(5)        # 2⁵ = 32 orders: one exhaustive search
    assert _count_checks(monkeypatch, many, many_strands, plain_too=True) == (1 + 8) + 2 ** 8
    assert _count_checks(monkeypatch, few, few_strands, plain_too=True) == 2 ** 5


def test_a_remembered_order_is_tried_first_and_only_where_it_fits(monkeypatch):
    """OrderMemo (the motion's steps): the order that certified is remembered and tried
    first next time, so a configuration whose certifying order is deep in the search
    takes one check the second time; a memo of other rods is ignored."""
    from test_crossing_update import _code_of, _crossed_strands, _sampled

    from pipeline.geom import planar

    paths = _crossed_strands(8, 11)
    strands = [p.sample(1.0) for p in paths]
    shared = {d: v for d, v in sorted(certify.passes_by_disc(paths).items()) if len(v) > 1}
    ref = _sampled(paths, list(certify._hinted_orders(paths, strands, shared))[3])[1]
    reference, cells = _code_of(ref), len(planar.bounded_faces(ref))
    calls, real = [], certify.check_signed_code

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(certify, "check_signed_code", counted)
    memo = certify.OrderMemo()
    first = certify.certified_curves(paths, reference, cells, 0.0, strands, memo=memo)
    searched = len(calls)
    assert first is not None and searched == 4 and set(memo.order) == set(shared)
    calls.clear()
    again = certify.certified_curves(paths, reference, cells, 0.0, strands, memo=memo)
    assert len(calls) == 1 and all(np.array_equal(a, b) for a, b in zip(again[0], first[0]))
    calls.clear()
    other = certify.OrderMemo()
    other.order = {d + 100: v for d, v in memo.order.items()}   # rods these paths do not share
    assert certify.certified_curves(paths, reference, cells, 0.0, strands, memo=other) is not None
    assert len(calls) == searched


def test_flips_limit_the_single_rod_orders(monkeypatch):
    shared = {3: [(0, 1), (1, 4)], 5: [(0, 3), (1, 2)], 8: [(0, 5), (1, 0), (2, 1)]}
    first = (((1, 4), (0, 1)), ((0, 3), (1, 2)), ((0, 5), (1, 0), (2, 1)))
    monkeypatch.setattr(certify, "_hint", lambda paths, strands, sh: first)
    memo = certify.OrderMemo()
    every = list(certify._hinted_orders(None, None, shared, memo=memo))
    assert memo.hint == dict(zip(shared, first))
    assert every[0] == first and len(every) == 1 + 1 + 1 + 5 and len(set(every)) == len(every)
    assert list(certify._hinted_orders(None, None, shared, flips=set())) == [first]
    only_8 = list(certify._hinted_orders(None, None, shared, flips={8}))
    assert len(only_8) == 6 and all(o[:2] == first[:2] for o in only_8)
    assert [o for o in every if o[:2] == first[:2]] == only_8
