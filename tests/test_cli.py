"""The command line: help everywhere, check/list/show output, exit codes."""

from __future__ import annotations

import json

import pytest

from conftest import KNOTS, LIBRARY, REPO, copy_knots, run_cli


@pytest.mark.parametrize("args", [[], ["build"], ["check"], ["list"], ["show"], ["golden"]])
def test_help_everywhere(args):
    done = run_cli(*args, "--help")
    assert done.returncode == 0 and "usage: knotfix" in done.stdout


def test_check_reports_crossings_cells_units():
    done = run_cli("check", KNOTS / "overhand.yaml")
    assert done.returncode == 0, done.stderr
    assert "crossings: 3" in done.stdout and "cells: 3" in done.stdout and "knot units: 1" in done.stdout


def test_check_writes_nothing(tmp_path):
    copy_knots(tmp_path / "knots", ["overhand"])
    done = run_cli("check", "overhand", "--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build")
    assert done.returncode == 0 and not (tmp_path / "build").exists()


def test_list_shows_the_library():
    done = run_cli("list")
    assert done.returncode == 0
    for name in LIBRARY:
        assert any(line.startswith(name + " ") for line in done.stdout.splitlines()), name


def test_show_diagram_is_json(tmp_path):
    copy_knots(tmp_path / "knots", ["overhand"])
    done = run_cli("show", "overhand", "diagram", "--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert len(data["crossings"]) == 3 and len(data["cells"]) == 3
    assert {c["label"] for c in data["crossings"]} == {1, 2, 3}


@pytest.mark.parametrize("stage", ["knot", "fixture", "tolerance", "files"])
def test_show_other_artifacts(tmp_path, stage):
    copy_knots(tmp_path / "knots", ["overhand"])
    done = run_cli("show", "overhand", stage, "--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build")
    assert done.returncode == 0, done.stderr
    json.loads(done.stdout)


def test_show_unknown_stage_is_a_user_error():
    done = run_cli("show", "overhand", "nonsense")
    assert done.returncode == 2 and "no artifact named" in done.stderr and "Traceback" not in done.stderr


def test_unknown_knot_is_a_user_error(tmp_path):
    done = run_cli("build", "no-such-knot", "--build-dir", tmp_path / "build")
    assert done.returncode == 2 and "no such knot file" in done.stderr


def test_make_help_lists_targets():
    import subprocess

    done = subprocess.run(["make", "-s", "help"], cwd=REPO, capture_output=True, text=True)
    assert done.returncode == 0
    for target in ("build/", "all", "test", "bench", "golden", "clean"):
        assert target in done.stdout


@pytest.mark.parametrize("stage", ["diagram", "rods", "curve", "layout"])
def test_show_draws_the_stage(tmp_path, stage):
    copy_knots(tmp_path / "knots", ["overhand"])
    target = tmp_path / f"{stage}.svg"
    done = run_cli("show", "overhand", stage, "--svg", target, "--knots-dir", tmp_path / "knots",
                   "--build-dir", tmp_path / "build")
    assert done.returncode == 0, done.stderr
    assert target.read_bytes().startswith(b"<?xml") and b"</svg>" in target.read_bytes()
