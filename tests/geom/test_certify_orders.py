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
