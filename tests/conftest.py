"""Shared fixtures: a private workspace (knots/ copy + build/) per test.

Builds that only read a knot's outputs (``build_in``, the golden records, the previews)
share one stage cache per test session (:func:`shared_cache`): it starts empty, so every
stage still runs once per session, and the cache is content-addressed, so a stage's
result is the same whichever test computed it. Tests of the cache rules themselves use
the ``workspace`` fixture, whose cache is private, and the same-bytes tests build in
fresh processes with cold private caches.

Tests run in groups (``--dist loadgroup``): a test file is one group, so module fixtures
are made once, except the golden test, one group per knot, so the library's builds
spread over the workers, and the cache-rule tests (``SPREAD_MODULES``), one group per
test, whose one shared tiny build each worker makes once. The same-bytes group goes first (the longest), then the golden
builds, which warm the shared cache for the rest.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
KNOTS = REPO / "knots"
TEST_KNOTS = REPO / "tests" / "knots"  # small test-only knots (not in the library, no goldens)
LIBRARY = sorted(p.stem for p in KNOTS.glob("*.yaml") if p.name != "defaults.yaml")


def copy_knots(target: Path, names=None) -> Path:
    """Copy defaults.yaml and the named knots (all of the library when None) into ``target``;
    a name not in knots/ comes from tests/knots/."""
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy(KNOTS / "defaults.yaml", target / "defaults.yaml")
    for name in names or LIBRARY:
        source = KNOTS / f"{name}.yaml"
        shutil.copy(source if source.exists() else TEST_KNOTS / f"{name}.yaml", target / f"{name}.yaml")
    return target


def shared_cache(root: Path):
    """The session's shared stage cache (a :class:`pipeline.dag.Cache`): beside every
    xdist worker's temp folder, so all workers see one; ``root`` is any test temp path."""
    from pipeline import dag

    path = Path(root).resolve()
    # up to pytest's session folder .../pytest-of-USER/pytest-N (above xdist's popen-gwK)
    session = next((p for p in [path, *path.parents] if re.fullmatch(r"pytest-\d+", p.name)), path)
    return dag.Cache(session / "shared-stage-cache")


def shared_workspace(root: Path, names):
    """A Workspace under ``root`` with its own knots/ copy and build/, and the session's
    shared stage cache."""
    from pipeline.runner import Workspace

    ws = Workspace(root, copy_knots(root / "knots", names), root / "build")
    ws.cache = shared_cache(root)
    return ws


def build_in(root: Path, name: str, *others):
    """Build knot ``name`` (with ``others`` copied beside it, e.g. for ``extends:``) in a
    private workspace under ``root``, through the shared stage cache; return its output
    folder."""
    from pipeline.runner import build_knot

    ws = shared_workspace(root, [*others, name])
    build_knot(name, ws, progress=None)
    return ws.out_dir(name)


def built_manifest(root: Path, name: str):
    """(output folder, manifest) of knot ``name`` built by :func:`build_in` under ``root``."""
    import json

    out = build_in(root, name)
    return out, json.loads((out / "manifest.json").read_text())


def assert_drive_motion(drive: dict) -> None:
    """A manifest's drive entry as DESIGN §5 "The drive works" asks: ends within 0.2 mm,
    pressure within 50°, the clearance kept; every slider's kinematic column starting at
    its track's length, ending at its tight end and never moving back; the rope never
    lengthening along the schedule, and the pull length its first less its last."""
    check = drive["check"]
    assert check["end_error_mm"] <= 0.2 and check["pressure_deg"] <= 50 and check["clearance_mm"] >= 0.3
    rows = drive["kinematics"]["rows"]
    for k, s in enumerate(drive["sliders"], 1):
        col = [r[k] for r in rows]
        assert abs(col[0] - s["track_mm"]) <= 1e-3 and abs(col[-1]) <= 0.2, s["slider"]
        assert all(b <= a + 1e-6 for a, b in zip(col, col[1:])), s["slider"]
    lengths = [x for _, x in drive["pull_schedule"]]
    assert all(b <= a + 1e-6 for a, b in zip(lengths, lengths[1:]))
    assert abs(drive["pull_length_mm"] - (lengths[0] - lengths[-1])) <= 1e-3


def stage_values(root: Path, name: str, target: str, keep=(), fixture=None):
    """(spec, {artifact: value}) of knot ``name`` through ``target``, run by the stage
    table through the session's shared cache (a workspace under ``root``); ``keep``: the
    artifacts to return (``target`` is always among them); ``fixture``: parameters that
    replace the knot's (its cache keys are then its own)."""
    import dataclasses

    from pipeline.loader import load_knot
    from pipeline.runner import run_stages

    ws = shared_workspace(root, None if name in LIBRARY else [*LIBRARY, name])  # extends: needs its parent
    spec = load_knot(name, ws.knots_dir)
    if fixture:
        spec = dataclasses.replace(spec, fixture=dataclasses.replace(spec.fixture, **fixture))
    return spec, run_stages(spec, ws, target, keep=tuple(keep) + (target,)).values


# Files whose tests each build their own tiny knot (a module fixture here is one small build, which
# each worker then makes once): one group per test, not per file, so they do not queue on one worker.
SPREAD_MODULES = ("tests/test_dag.py",)


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the xdist_group marks
def pytest_collection_modifyitems(config, items):
    """Groups for ``--dist loadgroup`` (module docstring), the golden builds first."""
    for item in items:
        module = item.nodeid.split("::")[0]
        if item.originalname == "test_outputs_match_golden":
            group = f"golden-{item.callspec.params['name']}"
        elif module in SPREAD_MODULES:   # many small builds: spread over the workers, test by test
            group = f"{module}::{item.originalname}"
        else:
            group = module
        item.add_marker(pytest.mark.xdist_group(group))
    # the longest group first (the same-bytes builds, two processes of their own), then the
    # golden builds; the order is otherwise kept (a stable sort)
    items.sort(key=lambda item: (not item.nodeid.startswith("tests/test_same_bytes.py"),
                                 item.originalname != "test_outputs_match_golden"))


@pytest.fixture
def workspace(tmp_path):
    """A Workspace over a copy of the knot library, building into tmp."""
    from pipeline.runner import Workspace

    copy_knots(tmp_path / "knots")
    return Workspace(tmp_path, tmp_path / "knots", tmp_path / "build")


def run_cli(*args, cwd=REPO, env=None):
    """Run ``python -m pipeline ARGS`` in a fresh process; return CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)
