"""The crossings of flipped stacking orders, updated from the first order's
(pipeline.geom.crossing_update): the very hits, passes and code check of a full run."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pipeline.geom import planar
from pipeline.geom.crossing_update import updated_crossings
from pipeline.geom.taut import certify
from pipeline.geom.taut.path import taut_path
from pipeline.geom.topology import CODE_TOL_MM, check_signed_code, plane_crossings

R = 5.0
GAP = CODE_TOL_MM


def _crossed_strands(n: int, seed: int):
    """n discs on an arc and two strands round it that cross each other between the discs,
    with a random wiggle: every disc carries both passes, the strands cross near the
    stacks' ends, so flipping a rod's order moves crossings."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(math.pi * 0.25, math.pi * 0.75, n)
    centres = np.stack([100 * np.cos(ang), 100 * np.sin(ang)], axis=1)
    t = np.linspace(0.1 * math.pi, 0.9 * math.pi, 90)
    strands = []
    for k in range(2):
        r = 116.0 + 6.0 * np.sin(t * (n - 1) * 2 + k * math.pi) + rng.normal(0, 0.3, len(t))
        strands.append(np.stack([r * np.cos(t), r * np.sin(t)], axis=1))
    paths = [taut_path(s, centres, np.full(n, R)) for s in strands]
    return paths


def _sampled(paths, order):
    lift = {(k, piece): rank * certify.PERTURB_MM for stack in order for rank, (k, piece) in enumerate(stack)}
    lifts = [{n: lift.get((k, n), 0.0) for n in range(len(p.pieces))} for k, p in enumerate(paths)]
    sampled = [certify.lifted_samples(p, certify.SAMPLE_MM, lifts[k], owners=True) for k, p in enumerate(paths)]
    return lifts, [c for c, _ in sampled], [o for _, o in sampled]


def _same(a, b):
    assert [(h.kind, h.i, h.j, h.t, h.u, h.point, h.angle_deg) for h in a.hits] == \
           [(h.kind, h.i, h.j, h.t, h.u, h.point, h.angle_deg) for h in b.hits]
    assert [[(s, c, tuple(d)) for s, c, d in ps] for ps in a.passes] == \
           [[(s, c, tuple(d)) for s, c, d in ps] for ps in b.passes]


@pytest.mark.parametrize("n, seed", [(3, 0), (4, 1), (5, 2), (6, 3), (8, 4)])
def test_every_order_updated_from_the_first_gives_the_full_crossings(n, seed):
    paths = _crossed_strands(n, seed)
    shared = {d: v for d, v in sorted(certify.passes_by_disc(paths).items()) if len(v) > 1}
    assert shared, "the fixture must stack passes"
    orders = list(itertools.islice(itertools.product(*(itertools.permutations(v) for v in shared.values())), 64))
    base_lifts, base_curves, base_owners = _sampled(paths, orders[0])
    base = plane_crossings(base_curves, vertex_gap=GAP, eps=GAP)
    updated = 0
    for order in orders:
        lifts, curves, owners = _sampled(paths, order)
        changed = [{m for m in lk if lk[m] != bk[m]} for lk, bk in zip(lifts, base_lifts)]
        got = updated_crossings(base, base_owners, curves, owners, changed, vertex_gap=GAP, eps=GAP)
        full = plane_crossings(curves, vertex_gap=GAP, eps=GAP)
        if got is None:
            continue
        updated += 1
        assert np.array_equal(got.table.starts, full.table.starts) and np.array_equal(got.table.ends, full.table.ends)
        _same(got, full)
        assert check_signed_code(curves, (), resolve_vertices=True, crossings=got) == \
               check_signed_code(curves, (), resolve_vertices=True)
    assert updated == len(orders)   # none fell back to the full run
    assert len({len(plane_crossings(_sampled(paths, o)[1], vertex_gap=GAP, eps=GAP).crossings)
                for o in orders}) > 1, "the flips must move crossings, or the test shows nothing"


def test_a_misreported_change_falls_back():
    """Told that nothing changed when a rod's order did, the update must not carry the
    moved segments over as they were: it sees the samples differ and returns None."""
    paths = _crossed_strands(5, 7)
    shared = {d: v for d, v in sorted(certify.passes_by_disc(paths).items()) if len(v) > 1}
    first = tuple(tuple(v) for v in shared.values())
    disc = next(iter(shared))
    flipped = (tuple(reversed(first[0])),) + first[1:]
    base_lifts, base_curves, base_owners = _sampled(paths, first)
    base = plane_crossings(base_curves, vertex_gap=GAP, eps=GAP)
    lifts, curves, owners = _sampled(paths, flipped)
    assert any(lk != bk for lk, bk in zip(lifts, base_lifts)), disc
    got = updated_crossings(base, base_owners, curves, owners, [set(), set()], vertex_gap=GAP, eps=GAP)
    assert got is None


def test_the_cell_test_certifies_as_without_the_update(monkeypatch):
    """certified_curves with the update and with every order run in full: the same curves
    and the same check, for flips that succeed and flips that fail."""
    from pipeline.geom import crossing_update

    found = 0
    for n, seed, pick in ((8, 11, 3), (10, 15, 6), (9, 13, None)):
        paths = _crossed_strands(n, seed)
        strands = [p.sample(1.0) for p in paths]
        if pick is None:     # the code of the unlifted curves: no order need give it
            ref_curves = [certify.lifted_samples(p, certify.SAMPLE_MM, {}) for p in paths]
        else:                # the code of one flip of the loose order: the search must reach it
            shared = {d: v for d, v in sorted(certify.passes_by_disc(paths).items()) if len(v) > 1}
            ref_curves = _sampled(paths, list(certify._hinted_orders(paths, strands, shared))[pick])[1]
        reference = _code_of(ref_curves)
        cells = len(planar.bounded_faces(ref_curves))
        results = []
        for update in (True, False):
            if not update:
                monkeypatch.setattr(certify, "updated_crossings", lambda *a, **k: None)
            got = certify.certified_curves(paths, reference, cells, 0.0, strands)
            results.append(got)
        monkeypatch.undo()
        assert (results[0] is None) == (results[1] is None)
        if results[0] is not None:
            found += 1
            assert all(np.array_equal(a, b) for a, b in zip(results[0][0], results[1][0]))
            assert results[0][1] == results[1][1]
    assert found == 2 and crossing_update.REACH >= 2


def _code_of(curves):
    """The signed code of ``curves`` as they are (labels by first meeting, the first visit
    over): what the cell test is checked against."""
    pc = plane_crossings(curves, vertex_gap=GAP, eps=GAP)
    labels, seen, out, dirs = {}, set(), [], {}
    for ps in pc.passes:
        for _, c, d in ps:
            dirs.setdefault(c, []).append(d)
    for ps in pc.passes:
        row = []
        for _, c, d in ps:
            labels.setdefault(c, len(labels) + 1)
            over = c not in seen
            seen.add(c)
            do, du = dirs[c]
            row.append((labels[c], over, 1 if do[0] * du[1] - do[1] * du[0] > 0 else -1))
        out.append(tuple(row))
    return tuple(out)
