"""The cache rules themselves (DESIGN §4): what is recomputed when, and that
interrupted or concurrent builds stay coherent."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import REPO, copy_knots, run_cli
from pipeline import dag
from pipeline.loader import load_knot
from pipeline.runner import Workspace, build_knot, run_stages

KNOT = "overhand"
STAGES = [s.name for s in dag.upstream("files")]


def states(**cached):
    """Expected {stage: cached?}; stages not named are as ``default``."""
    default = cached.pop("default")
    return {name: cached.get(name, default) for name in STAGES}


def build(ws, name=KNOT, **kw):
    return {r.stage: r.cached for r in build_knot(name, ws, progress=None, **kw).runs}


def edit_yaml(ws, name, text_from, text_to):
    path = ws.knots_dir / f"{name}.yaml"
    text = path.read_text()
    assert text_from in text
    path.write_text(text.replace(text_from, text_to, 1))


def test_unchanged_input_recomputes_nothing(workspace):
    assert build(workspace) == states(default=False)
    assert build(workspace) == states(default=True)


def test_param_change_reruns_only_dependents(workspace):
    build(workspace)
    path = workspace.knots_dir / f"{KNOT}.yaml"
    path.write_text(path.read_text() + "\nmaterial: {string_diameter_mm: 4.0}\n")
    # diagram does not take `material`; rods, curve and files do.
    assert build(workspace) == states(default=False, diagram=True)


def test_same_upstream_result_skips_downstream(workspace):
    build(workspace)
    path = workspace.knots_dir / f"{KNOT}.yaml"
    path.write_text(path.read_text() + "\ntolerance: {point_gap_mm: 0.06}\n")
    # The stages that take the tolerance object re-run; their results are the same, so
    # every other stage is cut off.
    takes = {s.name: False for s in dag.upstream("files") if "tolerance" in s.inputs}
    assert {"diagram", "rods"} <= set(takes)
    assert build(workspace) == states(default=True, **takes)


def test_comment_changes_nothing(workspace):
    build(workspace)
    path = workspace.knots_dir / f"{KNOT}.yaml"
    path.write_text("# a comment at the top moves every line\n" + path.read_text())
    assert build(workspace) == states(default=True)


def test_force_recomputes_everything(workspace):
    build(workspace)
    assert build(workspace, force=True) == states(default=False)


def _fake_package(root: Path, helper_body: str) -> Path:
    pkg = root / "pipeline"
    (pkg / "geom").mkdir(parents=True, exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "geom" / "__init__.py").write_text("")
    (pkg / "stage.py").write_text("from pipeline.geom import helper\n\ndef stage(x):\n    return helper.f(x)\n")
    (pkg / "geom" / "helper.py").write_text(helper_body)
    return pkg


def test_helper_code_change_changes_the_stage_key(tmp_path):
    pkg = _fake_package(tmp_path, 'def f(x):\n    """Doc."""\n    return x + 1\n')
    before = dag.CodeVersions(pkg).version("pipeline.stage")
    assert "pipeline.geom.helper" in dag.CodeVersions(pkg).closure("pipeline.stage")
    (pkg / "geom" / "helper.py").write_text('def f(x):\n    """Other words only."""\n    return x + 1\n')
    assert dag.CodeVersions(pkg).version("pipeline.stage") == before, "docstrings are not code"
    (pkg / "geom" / "helper.py").write_text('def f(x):\n    """Doc."""\n    return x + 2\n')
    assert dag.CodeVersions(pkg).version("pipeline.stage") != before


def test_real_closure_reaches_geometry_helpers():
    closure = dag.CodeVersions().closure("pipeline.diagram")
    assert {"pipeline.geom.planar", "pipeline.geom.polyline", "pipeline.artifacts"} <= set(closure)


def test_template_is_part_of_the_code_version(tmp_path):
    pkg = _fake_package(tmp_path, 'DATA_FILES = ("templates/t.j2",)\n\ndef f(x):\n    return x\n')
    (tmp_path / "templates").mkdir()
    (tmp_path / "templates" / "t.j2").write_text("one")
    before = dag.CodeVersions(pkg).version("pipeline.stage")
    (tmp_path / "templates" / "t.j2").write_text("two")
    assert dag.CodeVersions(pkg).version("pipeline.stage") != before


def test_code_change_reruns_the_stage(workspace, monkeypatch):
    build(workspace)
    real = dag.CodeVersions.version

    def edited(self, module):
        return real(self, module) + ("-edited" if module == "pipeline.diagram" else "")

    monkeypatch.setattr(dag.CodeVersions, "version", edited)
    # The diagram stage re-runs; its result is unchanged, so everything downstream is cut off.
    assert build(workspace) == states(default=True, diagram=False)


def _entry_files(ws, stage):
    return sorted((ws.build_dir / ".cache" / stage).rglob("*.pkl"))


@pytest.mark.parametrize("damage", ["truncate", "flip", "drop-meta", "garbage-meta"])
def test_corrupt_entry_is_detected_and_rebuilt(workspace, damage):
    build(workspace)
    (payload,) = _entry_files(workspace, "diagram")
    meta = payload.with_suffix(".meta")
    if damage == "truncate":
        payload.write_bytes(payload.read_bytes()[:100])
    elif damage == "flip":
        data = bytearray(payload.read_bytes())
        data[len(data) // 2] ^= 0xFF
        payload.write_bytes(bytes(data))
    elif damage == "drop-meta":
        meta.unlink()
    else:
        meta.write_text("{not json")
    if damage == "flip":
        # Same size, so the look-up trusts it until the value is needed: force the load.
        spec = load_knot(KNOT, workspace.knots_dir)
        value = run_stages(spec, workspace, "diagram", keep=("diagram",)).values["diagram"]
        assert value.crossing_count == 3
        assert dag.sha256(payload.read_bytes()) == json.loads(meta.read_text())["sha256"]
    else:
        assert build(workspace)["diagram"] is False
    assert build(workspace) == states(default=True)


def test_interrupted_write_leaves_no_entry(workspace, monkeypatch):
    """A crash between the payload and its meta leaves a miss, never a bad hit."""
    real = dag.atomic_write

    def crash_on_meta(path, data):
        if path.suffix == ".meta":
            raise KeyboardInterrupt("killed")
        real(path, data)

    monkeypatch.setattr(dag, "atomic_write", crash_on_meta)
    with pytest.raises(KeyboardInterrupt):
        build(workspace)
    monkeypatch.setattr(dag, "atomic_write", real)
    assert not (workspace.build_dir / KNOT).exists()
    assert build(workspace) == states(default=False)
    assert (workspace.build_dir / KNOT / "manifest.json").exists()


KILL_SCRIPT = textwrap.dedent("""
    import os, signal, sys
    from pipeline import runner
    from pipeline.runner import Workspace, build_knot
    real = runner.publish
    def publish_then_die(ws, name, files, key):
        # die half-way through writing the staging folder
        staging = ws.build_dir / ".staging" / f"{name}.{os.getpid()}.dead"
        staging.mkdir(parents=True, exist_ok=True)
        (staging / "manifest.json").write_bytes(b"half")
        os.kill(os.getpid(), signal.SIGKILL)
    runner.publish = publish_then_die
    build_knot(sys.argv[1], Workspace(sys.argv[2], sys.argv[2] + "/knots", sys.argv[2] + "/build"), progress=None)
""")


def test_killed_build_then_clean_rebuild(tmp_path):
    copy_knots(tmp_path / "knots", [KNOT])
    done = subprocess.run([sys.executable, "-c", KILL_SCRIPT, KNOT, str(tmp_path)], cwd=REPO)
    assert done.returncode == -9
    assert not (tmp_path / "build" / KNOT).exists()
    ok = run_cli("build", KNOT, "--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build")
    assert ok.returncode == 0, ok.stderr
    assert _published_matches_manifest(tmp_path / "build" / KNOT)
    assert not list((tmp_path / "build" / ".staging").iterdir())


def _published_matches_manifest(out: Path) -> bool:
    manifest = json.loads((out / "manifest.json").read_text())
    on_disk = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.name != "manifest.json")
    if on_disk != sorted(manifest["files"]):
        return False
    return all(dag.sha256((out / rel).read_bytes()) == info["sha256"] for rel, info in manifest["files"].items())


def test_concurrent_builds_of_one_knot(tmp_path):
    copy_knots(tmp_path / "knots", [KNOT])
    args = [sys.executable, "-m", "pipeline", "--knots-dir", str(tmp_path / "knots"),
            "--build-dir", str(tmp_path / "build"), "build", "--force", KNOT]
    procs = [subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    codes = [p.wait(timeout=300) for p in procs]
    assert codes == [0, 0], [p.stderr.read() for p in procs]
    assert _published_matches_manifest(tmp_path / "build" / KNOT)


def test_process_pool_builds_several_knots(tmp_path):
    copy_knots(tmp_path / "knots", ["overhand", "double-coin"])
    done = run_cli("--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build",
                   "build", "--jobs", "2", "overhand", "double-coin")
    assert done.returncode == 0, done.stderr
    for name in ("overhand", "double-coin"):
        assert _published_matches_manifest(tmp_path / "build" / name)


HEAVY = ("numpy", "scipy", "shapely", "trimesh", "manifold3d", "networkx", "jinja2")


def test_cached_build_imports_no_heavy_library(tmp_path):
    copy_knots(tmp_path / "knots", [KNOT])
    ws_args = ["--knots-dir", str(tmp_path / "knots"), "--build-dir", str(tmp_path / "build")]
    assert run_cli(*ws_args, "build", KNOT).returncode == 0
    probe = ("import sys; from pipeline.cli import main; rc = main(%r); "
             "print(rc, sorted(m for m in %r if m in sys.modules))") % (ws_args + ["build", KNOT], HEAVY)
    out = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True)
    assert out.stdout.strip() == "0 []", out.stdout + out.stderr
    assert "cached" in out.stderr


def test_progress_lines_name_each_stage(tmp_path):
    copy_knots(tmp_path / "knots", [KNOT])
    args = ["--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build", "build", KNOT]
    first, second = run_cli(*args), run_cli(*args)
    for stage in STAGES:
        assert any(stage in line and " s" in line for line in first.stderr.splitlines())
        assert any(stage in line and "cached" in line for line in second.stderr.splitlines())


def test_outputs_identical_across_folders_and_processes(tmp_path):
    outs = []
    for i in range(2):
        root = tmp_path / f"clone{i}"
        copy_knots(root / "knots", [KNOT])
        assert run_cli("--knots-dir", root / "knots", "--build-dir", root / "build", "build", KNOT).returncode == 0
        out = root / "build" / KNOT
        outs.append({str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()})
    assert outs[0] == outs[1]


def test_stage_table_is_topological():
    seen = set(dag.ROOTS)
    for stage in dag.STAGES:
        assert set(stage.inputs) <= seen, stage.name
        seen.add(stage.name)


def test_workspace_default_paths():
    ws = Workspace("/x")
    assert ws.knots_dir == Path("/x/knots") and ws.build_dir == Path("/x/build")
