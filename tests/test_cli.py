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
    # it says where it stops and what build does next (issue #10): the overhand's first
    # candidate fits, so build designs it, with the others in order behind it
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith("  check stops after the layout: build designs the four-piece fixture first"), last
    assert last.endswith("build tries four-piece 4.5 mm, then the spool plan next"), last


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


# ------------------------------------------------------------ misuse (issue #12)


def assert_user_error(done, *texts):
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr, done.stderr
    for text in texts:
        assert text in done.stderr, done.stderr


@pytest.mark.parametrize("jobs", ["0", "-3", "two"])
def test_jobs_must_be_positive(tmp_path, jobs):
    done = run_cli("build", "overhand", "--jobs", jobs, "--build-dir", tmp_path / "build")
    assert_user_error(done, "--jobs")
    assert not (tmp_path / "build").exists()


@pytest.mark.parametrize("command", [["list"], ["check", "overhand"], ["build", "overhand"],
                                     ["show", "overhand", "knot"]])
def test_knots_dir_must_exist(tmp_path, command):
    done = run_cli("--knots-dir", tmp_path / "nonexistent", "--build-dir", tmp_path / "build", *command)
    assert_user_error(done, "the knot library", "does not exist", "fix: ")
    (tmp_path / "file").write_text("")
    done = run_cli("--knots-dir", tmp_path / "file", "--build-dir", tmp_path / "build", *command)
    assert_user_error(done, "is not a folder")


@pytest.mark.parametrize("target", ["nonexistent/x.svg", "folder", "file/x.svg"])
def test_show_svg_to_a_bad_path(tmp_path, target):
    copy_knots(tmp_path / "knots", ["overhand"])
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("")
    done = run_cli("show", "overhand", "diagram", "--svg", tmp_path / target, "--knots-dir", tmp_path / "knots",
                   "--build-dir", tmp_path / "build")
    assert_user_error(done, str(tmp_path / target), "fix: ")
    assert done.stdout == "" and not (tmp_path / "build").exists()  # refused before any work


@pytest.mark.parametrize("command", ["check", "build"])
def test_fifo_knot_file_is_refused_not_read(tmp_path, command):
    import os

    copy_knots(tmp_path / "knots", [])
    os.mkfifo(tmp_path / "knots" / "piped.yaml")
    done = run_cli(command, "piped", "--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build")
    assert_user_error(done, "piped.yaml", "FIFO", "not a regular file")


def test_fifo_defaults_file_is_refused(tmp_path):
    import os

    copy_knots(tmp_path / "knots", ["overhand"])
    (tmp_path / "knots" / "defaults.yaml").unlink()
    os.mkfifo(tmp_path / "knots" / "defaults.yaml")
    done = run_cli("check", "overhand", "--knots-dir", tmp_path / "knots")
    assert_user_error(done, "defaults.yaml", "not a regular file")


def test_control_character_in_defaults(tmp_path):
    copy_knots(tmp_path / "knots", ["overhand"])
    path = tmp_path / "knots" / "defaults.yaml"
    path.write_bytes(path.read_bytes().replace(b"# Defaults", b"# De\x00faults", 1))
    done = run_cli("check", "overhand", "--knots-dir", tmp_path / "knots")
    assert_user_error(done, "defaults.yaml:1: control character U+0000")


def test_defaults_is_not_a_knot():
    assert_user_error(run_cli("check", "defaults"), "it is not a knot")
    assert_user_error(run_cli("check", KNOTS / "defaults.yaml"), "it is not a knot")


def test_list_survives_a_broken_knot(tmp_path):
    import os

    copy_knots(tmp_path / "knots", ["overhand"])
    (tmp_path / "knots" / "bell.yaml").write_bytes(b"name: bell\ntitle: \x07\n")
    os.mkfifo(tmp_path / "knots" / "pipe.yaml")
    done = run_cli("list", "--knots-dir", tmp_path / "knots")
    assert done.returncode == 0, done.stderr
    lines = {ln.split()[0]: ln for ln in done.stdout.splitlines()[1:]}
    assert "invalid: control character" in lines["bell"] and "not a regular file" in lines["pipe"]
    assert "invalid" not in lines["overhand"]


def test_read_only_build_dir_for_show(tmp_path):
    import os

    copy_knots(tmp_path / "knots", ["overhand"])
    env = {**os.environ, "KNOTFIX_FAULTS": "write=EROFS"}
    done = run_cli("show", "overhand", "diagram", "--knots-dir", tmp_path / "knots", "--build-dir",
                   tmp_path / "build", env=env)
    assert_user_error(done, "Read-only file system (EROFS)", "fix: ")
