"""The spool threading plan (pipeline.arrangement.spool) and its preview: certificates on real
layouts (double coin, shoelace, and the two-strand square knot), the re-grasp rule, the
spool-clearance check in closed form, determinism."""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely

from pipeline.artifacts import to_jsonable
from pipeline.errors import KnotError
from pipeline.geom.planar import bounded_faces
from pipeline.geom.polyline import cumulative_length, direction_at, point_at, polyline_distance
from pipeline.previews.spool import spool_svg
from pipeline.arrangement.spool import OUTSIDE, STEP_KINDS, SpoolPlan, spool_plan

# The layouts are planned for the spool variant with the default 20 mm spool (their cells,
# rod or not, let it through: IncreaseCellSizes), so the default spool passes everywhere.
SPOOLS = {"double-coin": 20.0, "shoelace": 20.0, "square-knot": 20.0}
KNOT_NAMES = sorted(SPOOLS)


def _with_spool(spec, diameter):
    return dataclasses.replace(spec.fixture, spool_diameter_mm=diameter)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """name → (spec, diagram, layout), by the stage table (conftest.stage_values), once for
    the module (~7 s together)."""
    from conftest import stage_values

    out = {}
    for name in KNOT_NAMES:
        # (no rod motion: the plan needs only the loose layout, and the long motions of a
        # spool-sized shoelace layout do not end where designed; see the layout note)
        spec, v = stage_values(tmp_path_factory.mktemp(name), name, "layout", keep=("diagram",),
                               fixture={"arrangement": "spool", "tightening": "none"})
        out[name] = (spec, v["diagram"], v["layout"])
    return out


@pytest.fixture(scope="module", params=KNOT_NAMES)
def planned(request, built):
    spec, d, lay = built[request.param]
    plan = spool_plan(d, lay, spec.material, _with_spool(spec, SPOOLS[request.param]), spec.tolerance)
    return spec, d, lay, plan


def _strand_index(plan, strand_id):
    return plan.strands.index(strand_id)


# ------------------------------------------------------------------------ steps


def test_steps_are_numbered_per_strand_from_start_to_end(planned):
    _, d, _, plan = planned
    assert [s.index for s in plan.steps] == list(range(1, len(plan.steps) + 1))
    assert plan.strands == tuple(s.id for s in d.strands)
    order = [s.strand for s in plan.steps]
    assert sorted(order, key=plan.strands.index) == order  # strands one after another, in diagram order
    for sid in plan.strands:
        mine = [s for s in plan.steps if s.strand == sid]
        assert mine[0].kind == "start" and mine[-1].kind == "end"
        assert all(s.kind in STEP_KINDS[1:4] for s in mine[1:-1])
        assert all(a.s_mm <= b.s_mm + 1e-9 for a, b in zip(mine, mine[1:]))  # in order along the string
        assert all(s.text for s in mine)


def test_crossing_steps_follow_the_gauss_code(planned):
    _, d, _, plan = planned
    for strand in d.strands:
        got = [f"{s.label}{'+' if s.kind == 'over' else '-'}" for s in plan.steps
               if s.strand == strand.id and s.kind in ("over", "under")]
        assert got == list(strand.visits)


def test_crossing_steps_lie_on_the_loose_string_at_its_crossings(planned):
    _, d, lay, plan = planned
    by_label = {}
    for s in plan.steps:
        if s.kind in ("over", "under"):
            k = _strand_index(plan, s.strand)
            pts = np.asarray(lay.loose_strands[k])
            assert np.allclose(point_at(pts, cumulative_length(pts), s.s_mm), s.position, atol=1e-6)
            by_label.setdefault(s.label, []).append(s)
    for label, (a, b) in sorted(by_label.items()):
        assert a.position == b.position
        assert (a.partner, b.partner) == (b.index, a.index)
        assert {a.kind, b.kind} == {"over", "under"}


def test_rods_are_the_loose_taut_contacts_in_order(planned):
    _, d, lay, plan = planned
    for k, (sid, path) in enumerate(zip(plan.strands, lay.loose_paths)):
        steps = [s for s in plan.steps if s.strand == sid and s.kind == "rod"]
        assert plan.rods_of(sid) == tuple(lay.rods[c.disc].id for c in path.contacts)
        for s, c in zip(steps, path.contacts):
            assert s.side == ("left" if c.side == "ccw" else "right")
            assert s.wrap_deg == pytest.approx(math.degrees(c.wrap))
            # The step lies on the loose string with the rod on the stated side of it.
            pts = np.asarray(lay.loose_strands[k])
            cum = cumulative_length(pts)
            assert polyline_distance(pts, s.position) < 1e-6
            t = direction_at(pts, cum, s.s_mm)
            rel = np.subtract(lay.rods[c.disc].loose, s.position)
            assert (t[0] * rel[1] - t[1] * rel[0] > 0) == (c.side == "ccw")


def test_regrasps_are_the_under_visits_laid_after_their_over_pass(planned):
    """The rule: an under-visit whose crossing's over-pass is already on the table."""
    _, d, _, plan = planned
    laid, expected = set(), []
    for strand in d.strands:
        for token in strand.visits:
            label = int(token[:-1])
            if token.endswith("-") and label in laid:
                expected.append(label)
            laid.add(label)
    got = [s.label for s in plan.steps if s.regrasp]
    assert got == expected
    assert plan.regrasps == len(expected)
    assert all(s.kind == "under" and s.partner < s.index and len(s.cells) == 2 for s in plan.steps if s.regrasp)
    assert all(s.cells == () for s in plan.steps if not s.regrasp)


def test_regrasps_from_either_end_add_up_to_the_self_crossings(planned):
    """Reversing a strand swaps first and second visits of its self-crossings; crossings
    between strands keep their order (strands are laid one after another)."""
    _, d, _, plan = planned
    strand_of = {}
    for k, strand in enumerate(d.strands):
        for token in strand.visits:
            strand_of.setdefault(int(token[:-1]), set()).add(k)
    own = sum(len(ks) == 1 for ks in strand_of.values())
    between = [s for s in plan.steps if s.regrasp and len(strand_of[s.label]) == 2]
    assert plan.regrasps + plan.regrasps_reversed == own + 2 * len(between)


# ------------------------------------------------------------------ clearances


def _loose_face(lay, point):
    for face in bounded_faces(lay.loose_strands):
        if face.contains(shapely.Point(point)):
            return face
    return None


def test_cells_are_numbered_like_the_diagram(planned):
    _, d, lay, plan = planned
    assert [c.cell for c in plan.cells] == [c.index for c in d.cells]
    positions = {s.label: s.position for s in plan.steps if s.kind in ("over", "under")}
    for cell in plan.cells:
        face = _loose_face(lay, cell.centre)
        assert face is not None
        on = {label for label, p in positions.items() if face.exterior.distance(shapely.Point(p)) < 1e-6}
        assert on == set(d.cells[cell.cell - 1].crossings)
        assert cell.rods == tuple(r.id for r in lay.rods if face.contains(shapely.Point(r.loose)))


def test_spool_disc_clearance_is_certified(planned):
    """At each cell's spool centre a disc of spool radius + clearance misses the string
    surface and every rod (polygonised circles overstate it by < 0.3 µm, pipeline.arrangement.spool_geometry.QUAD_SEGMENTS)."""
    spec, _, lay, plan = planned
    spool_r, string_r = plan.spool_diameter_mm / 2, plan.string_diameter_mm / 2
    for cell in plan.cells:
        reach = spool_r + cell.clearance_mm
        if reach <= 0:
            continue
        for s in lay.loose_strands:
            assert polyline_distance(s, cell.centre) >= reach + string_r - 1e-3
        for r in lay.rods:
            assert math.dist(r.loose, cell.centre) >= reach + plan.rod_radius_mm - 1e-3
    required = [c for c in plan.cells if c.required_by]
    if required:
        tightest = min(required, key=lambda c: c.clearance_mm)
        assert (plan.min_clearance_cell, plan.min_clearance_mm) == (tightest.cell, tightest.clearance_mm)
        assert plan.min_clearance_mm >= spec.tolerance.clearance_mm
    else:
        assert plan.min_clearance_cell == 0 and plan.min_clearance_mm == math.inf


def test_regrasp_cells_flank_the_under_pass(planned):
    """The spool goes down beside the under-pass just before the crossing and comes up
    beside it just after; ``required_by`` lists exactly those re-grasps."""
    _, d, lay, plan = planned
    number = {}
    for cell in plan.cells:
        number[_loose_face(lay, cell.centre).wkt] = cell.cell
    faces = bounded_faces(lay.loose_strands)

    def flanks(k, s):
        pts = np.asarray(lay.loose_strands[k])
        cum = cumulative_length(pts)
        p, t = point_at(pts, cum, s), direction_at(pts, cum, s)
        n = np.array([-t[1], t[0]]) * 1e-3
        out = set()
        for q in (p + n, p - n):
            inside = [number[f.wkt] for f in faces if f.contains(shapely.Point(q))]
            out.add(inside[0] if inside else OUTSIDE)
        return out

    uses = {}
    for s in plan.steps:
        if s.regrasp:
            k = _strand_index(plan, s.strand)
            down, up = s.cells
            assert down in flanks(k, s.s_mm - 0.5) and up in flanks(k, s.s_mm + 0.5)
            for c in s.cells:
                if c != OUTSIDE:
                    uses.setdefault(c, set()).add(s.index)
    assert {c.cell: set(c.required_by) for c in plan.cells if c.required_by} == uses


def test_the_layout_makes_room_for_its_spool_and_no_more(built):
    """The loose layout enlarges every cell for the spool it plans for (rods subtracted),
    so that spool passes; one twice as large does not, and the error says which."""
    spec, d, lay = built["double-coin"]
    plan = spool_plan(d, lay, spec.material, spec.fixture, spec.tolerance)
    assert plan.min_clearance_mm >= spec.tolerance.clearance_mm
    with pytest.raises(KnotError) as err:
        spool_plan(d, lay, spec.material, _with_spool(spec, 2 * spec.fixture["spool_diameter_mm"]), spec.tolerance)
    assert err.value.where == "fixture.spool_diameter_mm" and "spool" in err.value.fix


def test_spool_limit_in_closed_form(built):
    """Every clearance is (room radius − D/2), so the plan passes up to exactly
    D* = D + 2 (least clearance − tolerance) and raises beyond, saying D*."""
    spec, d, lay = built["double-coin"]
    tol = spec.tolerance.clearance_mm
    base = spool_plan(d, lay, spec.material, _with_spool(spec, 10.0), spec.tolerance)
    limit = 10.0 + 2 * (base.min_clearance_mm - tol)
    below = spool_plan(d, lay, spec.material, _with_spool(spec, limit - 0.02), spec.tolerance)
    assert below.min_clearance_cell == base.min_clearance_cell
    assert below.min_clearance_mm == pytest.approx(tol + 0.01, abs=1e-9)
    for a, b in zip(base.cells, below.cells):
        assert b.clearance_mm == pytest.approx(a.clearance_mm - (limit - 0.02 - 10.0) / 2, abs=1e-9)
    with pytest.raises(KnotError) as err:
        spool_plan(d, lay, spec.material, _with_spool(spec, limit + 0.02), spec.tolerance)
    assert f"at most {limit:.1f} mm" in err.value.fix
    assert f"cell {base.min_clearance_cell}" in err.value.what


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf")])
def test_spool_diameter_must_be_a_size(built, bad):
    spec, d, lay = built["shoelace"]
    with pytest.raises(KnotError) as err:
        spool_plan(d, lay, spec.material, _with_spool(spec, bad), spec.tolerance)
    assert err.value.where == "fixture.spool_diameter_mm"


# --------------------------------------------------------------- the artifact


def test_route_length_is_the_loose_string(planned):
    _, _, lay, plan = planned
    lengths = [float(cumulative_length(np.asarray(s))[-1]) for s in lay.loose_strands]
    assert plan.strand_lengths_mm == pytest.approx(lengths)
    assert plan.route_length_mm == pytest.approx(sum(lengths))
    assert plan.taut_length_mm == pytest.approx(lay.loose_length_mm)
    assert plan.taut_length_mm < plan.route_length_mm


def test_plan_is_deterministic_picklable_and_jsonable(planned):
    spec, d, lay, plan = planned
    again = spool_plan(d, lay, spec.material, _with_spool(spec, plan.spool_diameter_mm), spec.tolerance)
    assert again == plan
    assert pickle.loads(pickle.dumps(plan)) == plan
    data = json.loads(json.dumps(to_jsonable(plan), allow_nan=False))
    assert len(data["steps"]) == len(plan.steps)
    assert {f.name for f in dataclasses.fields(SpoolPlan)} == set(data)


def test_preview_is_deterministic_svg(planned):
    spec, _, lay, plan = planned
    svg = spool_svg(plan, lay, spec.title)
    assert svg == spool_svg(plan, lay, spec.title)
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg")
    texts = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
    for step in plan.steps:
        assert str(step.index) in texts
    reds = [c for c in root.iter("{http://www.w3.org/2000/svg}circle") if c.get("fill") == "#c0392b"]
    assert len(reds) == plan.regrasps + 1  # the re-grasp markers and the legend's
