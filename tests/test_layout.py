"""Stage ``layout``: certificates on every knot, and the distance constraints."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
import shapely

from conftest import LIBRARY, stage_values
from pipeline.artifacts import LengthConstraint
from pipeline.layout.constraints import meet_constraints
from pipeline.geom.taut.strings import taut_strings
from pipeline.errors import KnotError
from pipeline.geom.polyline import polyline_distance
from pipeline.geom.stack_order import PlanStrands, pass_order
from pipeline.geom.stacking import stacked_strands
from pipeline.geom.taut.certify import certified_curves
from pipeline.geom.topology import check_signed_code

LAID_OUT = LIBRARY


def _stages(root, name):
    """(spec, diagram, rods) through the stage table and the shared cache."""
    spec, v = stage_values(root, name, "rods", ("diagram",))
    return spec, v["diagram"], v["rods"]


def _certify(spec, d, r):
    expected = len(d.crossings) - len(d.strands) + 1

    def certify(strands, centres):
        paths = taut_strings(strands, centres, r.disc_radius_mm)
        return paths, certified_curves(paths, d.signed_code(), expected, spec.material["string_diameter_mm"] ** 2)

    return certify


@pytest.fixture(scope="module", params=LAID_OUT)
def laid_out(request, tmp_path_factory):
    spec, v = stage_values(tmp_path_factory.mktemp("layout"), request.param, "layout", ("diagram", "rods"))
    return spec, v["diagram"], v["rods"], v["layout"]


def test_discs_disjoint_in_both_configurations(laid_out):
    _, _, r, lay = laid_out
    for config in ("loose", "tight"):
        for a, b in itertools.combinations(lay.rods, 2):
            assert math.dist(getattr(a, config), getattr(b, config)) >= 2 * r.disc_radius_mm - 1e-9


def test_both_configurations_keep_the_knot(laid_out):
    spec, d, r, lay = laid_out
    certify = _certify(spec, d, r)
    assert certify(lay.loose_strands, [rod.loose for rod in lay.rods])[1] is not None
    assert certify(lay.tight_strands, [rod.tight for rod in lay.rods])[1] is not None


def test_rods_clear_the_arranged_string(laid_out):
    spec, _, r, lay = laid_out
    gap = (r.rod_radius_mm + lay.channel_mm / 2 + spec.tolerance.min_wall_mm if lay.variant == "six-piece"
           else r.disc_radius_mm)
    for rod in lay.rods:
        assert min(polyline_distance(s, rod.loose) for s in lay.loose_strands) >= gap - 1e-6


def test_tracks_join_loose_to_tight_and_never_cross(laid_out):
    spec, _, _, lay = laid_out
    by_id = {rod.id: rod for rod in lay.rods}
    for rod_id, a, b in lay.tracks:
        assert not by_id[rod_id].stationary
        assert np.allclose(a, by_id[rod_id].loose) and np.allclose(b, by_id[rod_id].tight)
    lines = [shapely.LineString([a, b]) for _, a, b in lay.tracks if a != b]
    for p, q in itertools.combinations(lines, 2):
        assert not p.crosses(q)
    carriage = spec.fixture["slider_carriage_mm"] + spec.tolerance.clearance_mm
    moving = [rod for rod in lay.rods if not rod.stationary]
    for a, b in itertools.combinations(moving, 2):
        assert math.dist(a.tight, b.tight) >= carriage - 1e-9


def test_slot_conflicts_are_exactly_the_close_tracks(laid_out):
    spec, _, _, lay = laid_out
    need = spec.fixture["rod_diameter_mm"] + spec.tolerance.clearance_mm + spec.tolerance.min_wall_mm
    listed = {(a, b) for a, b, _ in lay.slot_conflicts}
    lines = {i: shapely.LineString([a, b]) for i, a, b in lay.tracks if a != b}
    together = {(a, b) for g in lay.shared_sliders for a, b in itertools.combinations(sorted(g), 2)}
    for a, b in itertools.combinations(sorted(lines), 2):
        close = lines[a].distance(lines[b]) < need
        assert ((a, b) in listed) == (close and (a, b) not in together)


def test_rods_on_one_slider_move_together(laid_out):
    _, _, _, lay = laid_out
    by_id = {rod.id: rod for rod in lay.rods}
    for group in lay.shared_sliders:
        shifts = [np.subtract(by_id[i].tight, by_id[i].loose) for i in group]
        assert all(np.allclose(shift, shifts[0], atol=1e-9) for shift in shifts)


def _passive(spec):
    return spec.fixture.get("tightening") == "none"


def test_rope_length_never_increases(laid_out):
    spec, _, _, lay = laid_out
    lengths = [length for _, length in lay.schedule]
    assert all(b <= a + 1e-6 for a, b in zip(lengths, lengths[1:]))
    assert lengths[0] == pytest.approx(lay.loose_length_mm)
    assert lengths[-1] == pytest.approx(lay.tight_length_mm)
    assert lay.pull_length_mm == pytest.approx(lay.loose_length_mm - lay.tight_length_mm)
    if _passive(spec):  # pulling the ends: nothing moves the rods, so no steps to certify
        assert lay.steps == 0 and len(lay.schedule) == 2 and lay.pull_length_mm >= 0
    else:
        assert lay.steps >= 24


def test_every_rod_finishes_in_its_group(laid_out):
    spec, _, _, lay = laid_out
    if _passive(spec):
        assert lay.groups == () and lay.tracks == () and all(r.group == -1 for r in lay.rods)
        return
    for rod in lay.rods:
        if rod.stationary:
            assert rod.group == -1 and rod.loose == rod.tight
        else:
            assert 0 < rod.finish_t <= 1.0


def test_vertical_sections_have_disjoint_intervals(laid_out):
    _, _, _, lay = laid_out
    intervals = sorted(tuple(s["interval"]) for s in lay.vertical_sections)
    for (a0, a1), (b0, b1) in zip(intervals, intervals[1:]):
        assert a1 <= b0 + 1e-9


def test_candidates_say_why(laid_out):
    _, _, _, lay = laid_out
    assert lay.candidates and all(c[4] for c in lay.candidates)
    taken = [c for c in lay.candidates if c[0] == lay.variant and c[1] == lay.channel_mm]
    assert taken and bool(taken[0][3]) == lay.fits_bed


def test_constraints_hold_in_the_final_layout(laid_out):
    _, _, _, lay = laid_out
    for _, _, target, achieved, error, _ in lay.constraints:
        assert abs(achieved - target) <= 0.005 * target


def _stretches(spec, d, r, lay):
    """An independent measure of the final layout's constraints: its tight paths with
    their passes stacked in the loose channel's order, checked for the knot's code."""
    ids = sorted(rod.id for rod in lay.rods)
    by_id = {rod.id: rod for rod in lay.rods}
    loose_order = pass_order(list(lay.loose_paths), [np.asarray(s) for s in lay.loose_strands])
    order = pass_order(list(lay.tight_paths), [np.asarray(s) for s in lay.tight_strands])
    stacked = stacked_strands(list(lay.tight_paths), [by_id[i].tight for i in ids], r.disc_radius_mm,
                              spec.material["string_diameter_mm"], order)
    check = check_signed_code(list(stacked.curves), d.signed_code())
    assert check.ok, check.reason
    out = []
    for con in (c for c in spec.constraints if isinstance(c, LengthConstraint)):
        k = next(k for k, st in enumerate(d.strands) if con.from_visit in st.visits and con.to_visit in st.visits)
        s0, s1 = sorted(check.visit_s[k][d.strands[k].visits.index(v)] for v in (con.from_visit, con.to_visit))
        out.append((con.length_mm, s1 - s0))
    return out, order, loose_order


@pytest.mark.parametrize("name", [k for k in ("sounding-line", "cloverleaf") if k in LIBRARY])
def test_distance_constraints_hold_within_half_a_percent_with_the_passes_stacked(name, tmp_path):
    """Where two passes share a rod the outer lies on the inner (issue #11); measured that
    way, in the order the loose channel has them (the one the tight curves give too),
    every constraint holds within 0.5 %."""
    spec, v = stage_values(tmp_path, name, "layout", ("diagram", "rods"))
    d, r, lay = v["diagram"], v["rods"], v["layout"]
    lengths, order, loose_order = _stretches(spec, d, r, lay)
    assert len(lengths) == len(lay.constraints) > 0
    for target, got in lengths:
        assert abs(got - target) <= 0.005 * target, (target, got)

    def passes(paths, stack):  # (strand, its n-th pass of the rod), inner first
        return [(k, next(c.pass_index for c in paths[k].contacts if c.piece == piece)) for k, piece in stack]

    for disc, stack in order.items():  # the loose channel lies on the rod in the same order
        assert passes(lay.tight_paths, stack) == passes(lay.loose_paths, loose_order[disc])
    if order:
        assert "inside" in lay.stacking


def test_where_the_stacking_model_does_not_apply_the_length_is_the_unstacked_one(tmp_path, monkeypatch):
    """A StackingError (a lift that would push a pass off its rod) or stacked curves that
    lose the knot fall back to the unstacked certificate's length, and the note says why."""
    from pipeline.geom import stacking
    from pipeline.layout import constraints as C
    from pipeline.layout.tight import certifier

    spec, v = stage_values(tmp_path, "sounding-line", "layout", ("diagram", "rods"))
    d, r, lay = v["diagram"], v["rods"], v["layout"]
    tight = {rod.id: np.asarray(rod.tight) for rod in lay.rods}
    strands = [np.asarray(s) for s in lay.tight_strands]
    con = next(c for c in spec.constraints if isinstance(c, LengthConstraint))
    string_d = spec.material.string_diameter_mm
    k = next(k for k, st in enumerate(d.strands) if con.from_visit in st.visits)
    found = certified_curves(list(lay.tight_paths), d.signed_code(), len(d.crossings) - len(d.strands) + 1,
                             string_d ** 2)
    s0, s1 = sorted(found[1].visit_s[k][d.strands[k].visits.index(x)] for x in (con.from_visit, con.to_visit))
    stacked = C._stacked_measure(d, certifier(d, r, string_d), r.disc_radius_mm, string_d)
    assert stacked(con, tight, strands) == pytest.approx(con.length_mm, rel=0.005)
    assert "inside" in stacked.stacking(tight, strands)

    def refuse(*args, **kwargs):
        raise stacking.StackingError("a stacked pass leaves its rod")

    monkeypatch.setattr(C, "stacked_strands", refuse)
    fallback = C._stacked_measure(d, certifier(d, r, string_d), r.disc_radius_mm, string_d)
    assert fallback(con, tight, strands) == pytest.approx(s1 - s0, abs=1e-9)
    assert fallback.stacking(tight, strands) == "passes unstacked: a stacked pass leaves its rod"
    monkeypatch.undo()
    monkeypatch.setattr(C, "check_signed_code", lambda curves, ref: type("No", (), {"ok": False, "reason": "x"})())
    lost = C._stacked_measure(d, certifier(d, r, string_d), r.disc_radius_mm, string_d)
    assert lost(con, tight, strands) == pytest.approx(s1 - s0, abs=1e-9)
    assert lost.stacking(tight, strands).startswith("passes unstacked: stacked, the string would lose the knot")


def test_the_stacking_order_matters_on_the_cloverleaf(tmp_path):
    """The cloverleaf's bows pass their rods twice: with the outer pass on the inner its
    bows are measured several mm longer than with both on the rod, so the unstacked
    layout would miss 0.5 %."""
    spec, v = stage_values(tmp_path, "cloverleaf", "layout", ("diagram", "rods"))
    lay = v["layout"]
    assert lay.stacking.count("inside") >= 2
    unstacked = certified_curves(list(lay.tight_paths), v["diagram"].signed_code(),
                                 len(v["diagram"].crossings) - len(v["diagram"].strands) + 1, 1.0)
    d = v["diagram"]
    off = []
    for con in (c for c in spec.constraints if isinstance(c, LengthConstraint)):
        k = next(k for k, st in enumerate(d.strands) if con.from_visit in st.visits and con.to_visit in st.visits)
        s0, s1 = sorted(unstacked[1].visit_s[k][d.strands[k].visits.index(x)] for x in (con.from_visit, con.to_visit))
        off.append(abs(s1 - s0 - con.length_mm) / con.length_mm)
    assert max(off) > 0.005


def test_plan_strands_remember_their_views_and_give_the_same_order(tmp_path):
    """The loose order from strands that keep their polar views (the rods stage's) is the
    one from plain arrays, the first time and from the kept views; a moved rod gets a view
    of its own."""
    _, v = stage_values(tmp_path, "cloverleaf", "layout", ("diagram", "rods"))
    lay = v["layout"]
    paths, plain = list(lay.loose_paths), [np.asarray(s) for s in lay.loose_strands]
    want = pass_order(paths, plain)
    assert want  # the cloverleaf's bows share rods
    kept = PlanStrands(plain)
    assert pass_order(paths, kept) == want and kept.polar_memo
    views = len(kept.polar_memo)
    assert pass_order(paths, kept) == want and len(kept.polar_memo) == views
    moved = [dataclasses.replace(p, pieces=tuple(
        dataclasses.replace(pc, centre=(pc.centre[0] + 1e-3, pc.centre[1])) if hasattr(pc, "sweep") else pc
        for pc in p.pieces)) for p in paths]
    pass_order(moved, kept)
    assert len(kept.polar_memo) > views


def test_an_unreachable_constraint_is_a_user_error(tmp_path):
    spec, d, r = _stages(tmp_path, "sounding-line")
    # The two units cannot be 1 mm apart along the string: their crossings are further apart than that.
    cons = tuple(dataclasses.replace(c, length_mm=1.0) if isinstance(c, LengthConstraint) else c
                 for c in spec.constraints)
    knot = dataclasses.replace(spec.drawing(), constraints=cons)
    tight = {rod.id: np.asarray(rod.centre) for rod in r.rods}
    with pytest.raises(KnotError, match="cannot be met") as err:
        meet_constraints(knot, d, r, tight, set(), [np.asarray(s) for s in r.strands], _certify(spec, d, r),
                         spec.material["string_diameter_mm"])
    assert err.value.where.startswith("constraints[")


def test_reduce_rope_length_moves_rods_and_keeps_the_knot(tmp_path):
    """``fixture.tight: reduce`` (ReduceRopeLength): moving rods slide towards the centre
    and the knot is kept."""
    spec, v = stage_values(tmp_path, "overhand", "layout", ("diagram", "rods"))
    d, r, traced = v["diagram"], v["rods"], v["layout"]
    reduced = stage_values(tmp_path, "overhand", "layout", fixture={"tight": "reduce"})[1]["layout"]
    assert reduced.tight_mode == "reduce"
    moved = [math.dist(a.tight, b.tight) for a, b in zip(traced.rods, reduced.rods)]
    assert max(moved) > 0.1
    certify = _certify(spec, d, r)
    assert certify(reduced.tight_strands, [rod.tight for rod in reduced.rods])[1] is not None


def test_a_shared_slider_whose_motion_ends_off_the_design_is_dropped(monkeypatch):
    """Rods on one slider move by their mean displacement, off their own tight positions.
    When the certified motion then ends in another configuration than the taut solve at
    those positions (the Ruyi's did: wrapped round three more rods, 0.6 m of rope too
    long), the layout drops the shared slider and moves every rod on its own track."""
    from types import SimpleNamespace

    from pipeline.layout import finish as F

    def path(length):
        return SimpleNamespace(length=length)

    shared_tight = {0: np.array([1.0, 0.0]), 1: np.array([2.0, 0.0])}
    own_tight = {0: np.array([0.0, 0.0]), 1: np.array([3.0, 0.0])}
    runs = []

    def run_motion(s, loose, tight_now, loose_strands):
        runs.append(tight_now)
        shared = tight_now is shared_tight
        return SimpleNamespace(tight_paths=(path(5133.0 if shared else 4551.0),)), "one group"

    def certify(strands, centres):  # the taut solve at the given positions
        return ((path(4062.8),) if np.allclose(centres[0], [1.0, 0.0]) else (path(4551.0),)), True

    monkeypatch.setattr(F, "_shared_sliders", lambda *a: (shared_tight, [], ((0, 1),)))
    monkeypatch.setattr(F, "_run_motion", run_motion)
    monkeypatch.setattr(F, "_shift_keeps_design", lambda *a: True)  # the pre-check let it through
    s = SimpleNamespace(passive=False, fixture=None, tolerance=None, rods=SimpleNamespace(disc_radius_mm=4.0),
                        certify=certify)
    strands = [np.array([[0.0, 0.0], [1.0, 1.0]])]
    motion, _, tight, _, sliders = F._motion(s, {}, own_tight, [], strands, strands)
    assert runs == [shared_tight, own_tight]  # tried shared, then each rod on its own
    assert tight is own_tight and sliders == () and motion.tight_paths[0].length == 4551.0
    # When the carried shift already ends off the design (tests/test_shared_sliders.py), the
    # shared motion is not followed at all.
    runs.clear()
    monkeypatch.setattr(F, "_shift_keeps_design", lambda *a: False)
    motion, _, tight, _, sliders = F._motion(s, {}, own_tight, [], strands, strands)
    assert runs == [own_tight] and tight is own_tight and sliders == ()
