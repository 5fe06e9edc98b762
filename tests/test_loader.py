"""Unit tests of pipeline.loader and pipeline.schema (in-process, no subprocess)."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import pytest

from pipeline.artifacts import StrandSpec, Visit
from pipeline.errors import KnotError
from pipeline.loader import check_code, load_knot, parse_gauss, parse_yaml
from pipeline.params import Tolerance
from pipeline.schema import KNOT_SCHEMA, path_text

REPO = Path(__file__).resolve().parent.parent
LOOP = "[[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]"


def knot_text(name: str, *extra: str, points: str = LOOP, gauss: str = "1+ 1-") -> str:
    """A valid one-crossing knot file, with ``extra`` top-level YAML lines appended."""
    lines = [f"name: {name}", "title: Test knot", "derivation: unit test", "source: {mm_per_px: 0.3}",
             "strands:", "  - id: a", f"    points: {points}", f'    gauss: "{gauss}"', *extra]
    return "\n".join(lines) + "\n"


@pytest.fixture
def lib(tmp_path) -> Path:
    """A knot library holding a copy of the repository's defaults.yaml and overhand.yaml."""
    knots = tmp_path / "knots"
    knots.mkdir()
    for name in ("defaults.yaml", "overhand.yaml"):
        shutil.copyfile(REPO / "knots" / name, knots / name)
    return knots


def write(lib: Path, name: str, text: str) -> Path:
    path = lib / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def load_error(lib: Path, name: str, text: str) -> KnotError:
    write(lib, name, text)
    with pytest.raises(KnotError) as info:
        load_knot(name, lib)
    return info.value


def tokens(visits) -> list:
    return [(v.label, v.over, v.hand) for v in visits]


def strands_of(*codes: str) -> tuple:
    """Strands for check_code (it reads only ``.gauss``)."""
    return tuple(StrandSpec(f"s{i}", ((0.0, 0.0), (1.0, 1.0)), parse_gauss(c, ("strands", i, "gauss")))
                 for i, c in enumerate(codes))


# ------------------------------------------------------------------ defaults and extends


def test_defaults_merge_keeps_other_defaults(lib):
    write(lib, "knot", knot_text("knot", "fixture: {channel_mm: 9}"))
    spec = load_knot("knot", lib)
    import yaml

    defaults = yaml.safe_load((lib / "defaults.yaml").read_text())
    assert spec.fixture == {**defaults["fixture"], "channel_mm": 9.0}
    assert spec.fixture["arrangement"] == "auto" and spec.fixture["rod_diameter_mm"] == 6.0
    assert spec.material == defaults["material"]
    assert spec.printer == {"bed_mm": (250.0, 210.0, 210.0), "nozzle_mm": 0.4, "hole_compensation_mm": 0.0}


def test_without_defaults_file(lib):
    (lib / "defaults.yaml").unlink()
    write(lib, "knot", knot_text("knot"))
    with pytest.raises(KnotError, match="string_diameter_mm is not set") as err:
        load_knot("knot", lib)
    assert "defaults.yaml" in err.value.fix
    # every parameter a stage reads must be set: knots/defaults.yaml is their one source
    params = ("material: {string_diameter_mm: 3.5, friction_mu: 0.1}\nprinter: {bed_mm: [250, 210, 210]}\n"
              "fixture: {arrangement: auto, tightening: sliders, channel_mm: 7.5, rod_diameter_mm: 6, "
              "rod_height_mm: 60, slider_carriage_mm: 9, drive: auto, drive_shaft: d-shaft-5, base_thickness_mm: 6, "
              "slider_height_mm: 8, crank_pin_diameter_mm: 4, end_tension_n: 2, slider_friction_mu: 0.3}\n"
                  "printing: {filament: PLA, layer_height_mm: 0.2, perimeters: 3, infill_percent: 20, "
                  "filament_diameter_mm: 1.75, density_g_cm3: 1.24, speed_mm_s: 28, top_layers: 5, bottom_layers: 4}")
    write(lib, "knot", knot_text("knot", params))
    spec = load_knot("knot", lib)
    assert spec.material == {"string_diameter_mm": 3.5, "friction_mu": 0.1}
    assert spec.tolerance == Tolerance()


def test_bad_defaults_file_is_named(lib):
    write(lib, "defaults", "fixture:\n  channel_mm: 99\n")
    err = load_error(lib, "knot", knot_text("knot"))
    assert err.file.endswith("defaults.yaml") and err.line == 2 and err.where == "fixture.channel_mm"


def test_extends_overrides_fixture_and_inherits_strands(lib):
    write(lib, "child", "name: child\nextends: overhand\ntitle: Child\nfixture: {tightening: none}\n")
    child, parent = load_knot("child", lib), load_knot("overhand", lib)
    assert child.name == "child" and child.title == "Child" and child.extends == "overhand"
    assert child.strands == parent.strands and child.mm_per_px == parent.mm_per_px
    assert child.derivation == parent.derivation
    assert child.fixture == {**parent.fixture, "tightening": "none"}


def test_extends_child_replaces_strands(lib):
    write(lib, "child", knot_text("child", "extends: overhand"))
    child = load_knot("child", lib)
    assert len(child.strands) == 1 and len(child.strands[0].points_px) == 5


def test_extends_chain_and_self_cycle(lib):
    write(lib, "middle", "name: middle\nextends: overhand\ntitle: Middle\n")
    write(lib, "leaf", "name: leaf\nextends: middle\nfixture: {channel_mm: 8}\n")
    leaf = load_knot("leaf", lib)
    assert leaf.title == "Middle" and leaf.fixture["channel_mm"] == 8.0
    assert leaf.strands == load_knot("overhand", lib).strands
    err = load_error(lib, "selfish", "name: selfish\nextends: selfish\n")
    assert "cycle" in err.what and err.line == 2 and err.fix


def test_name_must_match_file(lib):
    err = load_error(lib, "other", knot_text("knot"))
    assert err.line == 1 and err.where == "name" and "write 'name: other'" in err.fix


# ------------------------------------------------------------------ line numbers

NESTED_ERRORS = [
    # (extra lines, points, where the error is, the line it is on)
    pytest.param(["fixture:", "  tight: traced", "  arrangement: auto", "  tightening: bogus"], LOOP,
                 "fixture.tightening", 12, id="key-prefix-of-another-key"),
    pytest.param(["constraints:", '  - {stationary: ["1"]}', '  - {from: "1+", to: "1-", length_mm: 0.5}'], LOOP,
                 "constraints[1].length_mm", 11, id="constraint-in-a-list"),
    pytest.param(["tolerance:", "  min_crossing_angle_deg: 10", "  clearance: 0.3"], LOOP,
                 "tolerance.clearance", 11, id="unknown-tolerance-key"),
    pytest.param(["printer:", "  bed_mm: [250, 210,", "           5]"], LOOP,
                 "printer.bed_mm[2]", 11, id="flow-list-over-lines"),
    pytest.param([], "[[100, 300], [300, 100],\n             [350, 200], [300, true],\n             [100, 100]]",
                 "strands[0].points[3][1]", 8, id="point-coordinate"),
]


@pytest.mark.parametrize("extra, points, where, line", NESTED_ERRORS)
def test_nested_error_lines(lib, extra, points, where, line):
    err = load_error(lib, "knot", knot_text("knot", *extra, points=points))
    assert (err.where, err.line) == (where, line), err.render()
    assert err.file.endswith("knot.yaml")


def test_line_of_strand_ten_is_not_strand_one(lib):
    strands = "".join(f"  - id: s{i}\n    points: {LOOP}\n    gauss: \"{i + 1}+ {i + 1}-\"\n" for i in range(10))
    text = ("name: many\ntitle: t\nderivation: d\nsource: {mm_per_px: 0.3}\nstrands:\n" + strands
            + "  - just a string\n")
    err = load_error(lib, "many", text)
    assert err.where == "strands[10]" and err.line == 6 + 3 * 10, err.render()


def test_parse_yaml_marks():
    value, marks = parse_yaml("a:\n  b: [1,\n    2]\n  c:\n    - x: 1\n", "f.yaml")
    assert value == {"a": {"b": [1, 2], "c": [{"x": 1}]}}
    assert marks[("a",)] == 1 and marks[("a", "b")] == 2 and marks[("a", "b", 1)] == 3
    assert marks[("a", "c", 0, "x")] == 5


@pytest.mark.parametrize("text, line, what", [
    ("a: 1\na: 2\n", 2, "appears twice"),
    ("a: [1, 2\nb: 3\n", 2, "expected ','"),
    ("a: !!python/object/apply:os.system [\"echo hi\"]\n", 1, "tag is not allowed"),
    ("a:\n  b: !!python/name:os.system\n", 2, "tag is not allowed"),
    ("a: 2024-01-01\n", 1, "unexpected value"),
    ("? [1, 2]\n: x\n", 1, "mapping keys must be plain words"),
])
def test_parse_yaml_errors(text, line, what):
    with pytest.raises(KnotError) as info:
        parse_yaml(text, "f.yaml")
    assert info.value.line == line and what in info.value.what and info.value.file == "f.yaml"


# ------------------------------------------------------------------ Gauss codes


@pytest.mark.parametrize("text, expected", [
    ("1+ 2- 3+ 1- 2+ 3-", [(1, True, 0), (2, False, 0), (3, True, 0), (1, False, 0), (2, True, 0), (3, False, 0)]),
    ("1+r 1-r", [(1, True, 1), (1, False, 1)]),
    ("12+l,3-  ,12-l", [(12, True, -1), (3, False, 0), (12, False, -1)]),
])
def test_parse_gauss(text, expected):
    assert tokens(parse_gauss(text, ("strands", 0, "gauss"))) == expected


def test_visit_token_has_no_handedness():
    assert [v.token for v in parse_gauss("4+r 4-l", ())] == ["4+", "4-"]
    assert Visit(4, True, 1).token == "4+"


@pytest.mark.parametrize("text, what", [
    ("", "the Gauss code is empty"),
    (" , ", "the Gauss code is empty"),
    ("1+ 1*", "token 2 '1*'"),
    ("0+ 0-", "token 1 '0+'"),
    ("1+x", "token 1 '1+x'"),
    ("+1", "token 1 '+1'"),
    ("1 +", "token 1 '1'"),
])
def test_parse_gauss_errors(text, what):
    with pytest.raises(KnotError) as info:
        parse_gauss(text, ("strands", 2, "gauss"))
    assert what in info.value.what and info.value.where == "strands[2].gauss" and info.value.fix


@pytest.mark.parametrize("codes", [
    ("1+ 2- 3+ 1- 2+ 3-",),
    ("1+r 2- 1-r 2+",),
    ("1+ 2-", "1- 2+"),
])
def test_check_code_accepts(codes):
    check_code(strands_of(*codes))


@pytest.mark.parametrize("codes, where, what", [
    (("1+ 2- 1-",), "strands[0].gauss", "label 2 appears 1 time(s)"),
    (("1+ 1- 1+",), "strands[0].gauss", "label 1 appears 3 time(s)"),
    (("1+ 2-", "2+ 1+"), "strands[0].gauss", "label 1 is marked + both times"),
    (("1+ 2-", "2- 1-"), "strands[0].gauss", "label 2 is marked - both times"),
    (("1+r 1-l",), "strands[0].gauss", "crossing 1 has handedness r at one visit and l at the other"),
    (("1+ 1-", "2+ 3- 2-"), "strands[1].gauss", "label 3 appears 1 time(s)"),
])
def test_check_code_rejects(codes, where, what):
    with pytest.raises(KnotError) as info:
        check_code(strands_of(*codes))
    assert what in info.value.what and info.value.where == where and info.value.fix


# ------------------------------------------------------------------ tolerance, photo


def test_tolerance_overrides_reach_spec(lib):
    write(lib, "defaults", (REPO / "knots" / "defaults.yaml").read_text() + "tolerance: {clearance_mm: 0.4}\n")
    write(lib, "knot", knot_text("knot", "tolerance:", "  min_crossing_angle_deg: 10", "  min_wall_mm: 2"))
    tol = load_knot("knot", lib).tolerance
    assert tol == Tolerance(min_crossing_angle_deg=10.0, min_wall_mm=2.0, clearance_mm=0.4)
    assert isinstance(tol.min_crossing_angle_deg, float)


def test_tolerance_range(lib):
    err = load_error(lib, "knot", knot_text("knot", "tolerance: {min_crossing_angle_deg: 100}"))
    assert err.where == "tolerance.min_crossing_angle_deg" and "outside the sensible range" in err.what


@pytest.mark.parametrize("photo", ["photos/knot.jpg", "knot.jpg", "photos/../knot.jpg", "./photos/a b.png"])
def test_photo_inside_library(lib, photo):
    (lib / "photos").mkdir()
    (lib / photo).write_bytes(b"\xff\xd8 not really a jpeg")
    write(lib, "knot", knot_text("knot").replace("{mm_per_px: 0.3}", f"{{photo: '{photo}', mm_per_px: 0.3}}"))
    assert load_knot("knot", lib).photo == photo


@pytest.mark.parametrize("photo, what", [("", "the text is empty"), ("  ", "the text is empty"),
                                         ("photos/missing.jpg", "does not exist"), ("photos", "does not exist")])
def test_named_photo_must_exist(lib, photo, what):
    (lib / "photos").mkdir()
    err = load_error(lib, "knot",
                     knot_text("knot").replace("{mm_per_px: 0.3}", f"{{photo: '{photo}', mm_per_px: 0.3}}"))
    assert what in err.what and err.where == "source.photo" and err.line == 4 and err.fix


@pytest.mark.parametrize("photo", ["../knot.jpg", "../../etc/passwd", "/etc/passwd", "photos/../../knot.jpg"])
def test_photo_leaving_library(lib, photo):
    err = load_error(lib, "knot",
                     knot_text("knot").replace("{mm_per_px: 0.3}", f"{{photo: '{photo}', mm_per_px: 0.3}}"))
    assert "leaves the knot library" in err.what and err.where == "source.photo" and err.line == 4


def test_absolute_photo_inside_library_is_refused(lib):
    photo = str((lib / "photos" / "knot.jpg").resolve())
    err = load_error(lib, "knot",
                     knot_text("knot").replace("{mm_per_px: 0.3}", f"{{photo: '{photo}', mm_per_px: 0.3}}"))
    assert "leaves the knot library" in err.what


def test_knot_file_outside_library(lib, tmp_path):
    outside = tmp_path / "elsewhere.yaml"
    outside.write_text(knot_text("elsewhere"))
    with pytest.raises(KnotError, match="outside the knot library"):
        load_knot(str(outside), lib)


# ------------------------------------------------------------------ schema and errors


@pytest.mark.parametrize("path, text", [
    ((), "(top level)"),
    (("name",), "name"),
    (("strands", 0, "points", 4, 1), "strands[0].points[4][1]"),
    (("source", "mm_per_px"), "source.mm_per_px"),
])
def test_path_text(path, text):
    assert path_text(path) == text


@pytest.mark.parametrize("value, what", [
    (True, "expected a number in mm, got a boolean"),
    ("7", "expected a number in mm, got a string"),
    (None, "expected a number in mm, got nothing (null)"),
    (float("inf"), "inf is not a finite number"),
    (1.0, "outside the sensible range [2.0, 30.0]"),
])
def test_num_checks(value, what):
    with pytest.raises(KnotError) as info:
        KNOT_SCHEMA.keys["fixture"].check({"channel_mm": value}, ("fixture",))
    assert what in info.value.what and info.value.where == "fixture.channel_mm"


def test_unknown_key_suggests():
    with pytest.raises(KnotError) as info:
        KNOT_SCHEMA.keys["fixture"].check({"rod_diameter": 6}, ("fixture",))
    assert info.value.where == "fixture.rod_diameter"
    assert info.value.fix.startswith("did you mean 'rod_diameter_mm'? known keys here: ")
    assert "arrangement" in info.value.fix


@pytest.mark.parametrize("kwargs, text", [
    (dict(file="knots/a.yaml", line=4, where="fixture.channel_mm", fix="use 7.5"),
     "error: knots/a.yaml:4: fixture.channel_mm: too wide\n  fix: use 7.5"),
    (dict(file="knots/a.yaml", where="name"), "error: knots/a.yaml: name: too wide"),
    (dict(file="knots/a.yaml", line=3), "error: knots/a.yaml:3: too wide"),
    (dict(where="strands"), "error: strands: too wide"),
    (dict(line=3), "error: too wide"),
    ({}, "error: too wide"),
])
def test_render(kwargs, text):
    assert KnotError("too wide", **kwargs).render() == text


def test_located_fills_only_missing_and_pickles():
    err = KnotError("bad", line=7, where="x", fix="f").located("knots/a.yaml", 3)
    assert (err.file, err.line) == ("knots/a.yaml", 7)
    again = pickle.loads(pickle.dumps(err))
    assert (again.what, again.file, again.line, again.where, again.fix) == ("bad", "knots/a.yaml", 7, "x", "f")
    assert again.render() == err.render()


# ------------------------------------------------------------------ errors in an extended knot

PARENT = knot_text("parent", "fixture:", "  arrangement: auto", "  channel_mm: 99")  # channel_mm on line 11


@pytest.mark.parametrize("child, file, line", [
    pytest.param("name: child\nextends: parent\n", "parent.yaml", 11, id="inherited"),
    pytest.param("name: child\nextends: parent\n\nfixture: {tightening: none}\n", "parent.yaml", 11,
                 id="inherited-into-merged-mapping"),
    pytest.param("name: child\nextends: parent\nfixture: {channel_mm: 0}\n", "child.yaml", 3, id="overridden"),
])
def test_errors_in_inherited_keys_name_their_file(lib, child, file, line):
    write(lib, "parent", PARENT)
    err = load_error(lib, "child", child)
    assert err.where == "fixture.channel_mm" and Path(err.file).name == file and err.line == line, err.render()


def test_replaced_list_drops_parent_lines(lib):
    """The child's strands replace the parent's: an error in them is the child's."""
    write(lib, "parent", knot_text("parent", points="[[100, 300],\n  [300, 100], [350, 200], [300, 300], [100, 100]]"))
    child = "name: child\nextends: parent\nstrands:\n  - {id: a, points: [[1, 2]], gauss: '1+ 1-'}\n"
    err = load_error(lib, "child", child)
    assert err.where == "strands[0].points" and Path(err.file).name == "child.yaml" and err.line == 4, err.render()


def test_defaults_file_and_parameter_classes_agree():
    """params.py's groups are the one source of defaults: knots/defaults.yaml sets each
    group's every field (optional ones aside) to the class default, and the schema's keys
    are the classes' fields (issue #10)."""
    import dataclasses

    import yaml

    from pipeline.params import GROUPS
    from pipeline.schema import KNOT_SCHEMA

    defaults = yaml.safe_load((REPO / "knots" / "defaults.yaml").read_text())
    for group, cls in GROUPS.items():
        assert set(KNOT_SCHEMA.keys[group].keys) == set(cls.field_names()), group
        for f in dataclasses.fields(cls):
            given = defaults[group].get(f.name)
            if f.default is None:
                assert given is None, f"{group}.{f.name} is optional: defaults.yaml leaves it out"
                continue
            want = list(f.default) if isinstance(f.default, tuple) else f.default
            assert given == want, f"{group}.{f.name}: defaults.yaml {given!r}, params.py {f.default!r}"
    spec = load_knot("overhand")
    assert isinstance(spec.fixture, GROUPS["fixture"]) and spec.fixture.channel_mm == spec.fixture["channel_mm"]
    assert spec.fixture.get("bend_radius_mm", "unset") == "unset" and "bend_radius_mm" not in spec.fixture
