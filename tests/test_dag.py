"""The cache rules themselves (DESIGN §4): what is recomputed when, and that
interrupted or concurrent builds stay coherent.

The rules do not depend on the knot, so the builds here are of ``tests/knots/tiny.yaml``:
the overhand with the spool plan, which builds every stage in seconds (the printed pieces'
booleans and checks are the goldens' and test_arrangement's business)."""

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

KNOT = "tiny"
OTHER = "tiny-thick"                  # a second small knot, for builds of several knots
NEEDS = ["overhand", KNOT, OTHER]     # the tiny knots extend the overhand
STAGES = [s.name for s in dag.upstream("files")]
EXTRA = "previews/extra.svg"          # a file dropped by hand into the published folder


@pytest.fixture
def workspace(tmp_path):
    """A Workspace over the tiny knots (and the overhand they extend), building into tmp."""
    return Workspace(tmp_path, copy_knots(tmp_path / "knots", NEEDS), tmp_path / "build")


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


def test_stored_code_versions_equal_parsed_ones(tmp_path, monkeypatch):
    """The per-source store gives the very hash a parse gives, for every stage of the real package."""
    store = tmp_path / "code"
    fresh = dag.CodeVersions()
    parsed = {s.name: fresh.version(s.module) for s in dag.STAGES}
    assert {s.name: dag.CodeVersions(store=store).version(s.module) for s in dag.STAGES} == parsed  # writes
    modules = set().union(*(fresh.closure(s.module) for s in dag.STAGES))
    assert len(list(store.glob("*.json"))) == len(modules)  # one entry per module source
    monkeypatch.setattr(dag.CodeVersions, "_parse", lambda self, module, source: pytest.fail(f"{module} parsed again"))
    assert {s.name: dag.CodeVersions(store=store).version(s.module) for s in dag.STAGES} == parsed  # read back


def test_code_store_follows_edits_templates_new_modules_and_damage(tmp_path):
    pkg = _fake_package(tmp_path, 'DATA_FILES = ("templates/t.j2",)\n\nfrom pipeline.geom import extra\n\n'
                                  'def f(x):\n    return x\n')
    (tmp_path / "templates").mkdir()
    (tmp_path / "templates" / "t.j2").write_text("one")
    store = tmp_path / "store"

    def both():
        stored = dag.CodeVersions(pkg, store=store)
        fresh = dag.CodeVersions(pkg)
        assert stored.closure("pipeline.stage") == fresh.closure("pipeline.stage")
        assert stored.version("pipeline.stage") == fresh.version("pipeline.stage")
        return fresh.version("pipeline.stage"), fresh.closure("pipeline.stage")

    first, closure = both()
    assert "pipeline.geom.extra" not in closure
    (tmp_path / "templates" / "t.j2").write_text("two")  # the module's source is unchanged
    second, _ = both()
    (pkg / "geom" / "extra.py").write_text("X = 1\n")  # a module that the import now names
    third, closure = both()
    assert "pipeline.geom.extra" in closure and len({first, second, third}) == 3
    for path in store.glob("*.json"):
        path.write_text('{"format": 1, "own": "short"}')
    assert both()[0] == third
    (pkg / "stage.py").write_text((pkg / "stage.py").read_text() + "\nY = 2\n")
    assert both()[0] != third


def test_code_store_that_cannot_be_written_is_not_an_error(tmp_path):
    (tmp_path / "store").write_text("a file where the folder should be")
    versions = dag.CodeVersions(store=tmp_path / "store")
    assert versions.version("pipeline.diagram") == dag.CodeVersions().version("pipeline.diagram")


def test_library_versions_agree_with_importlib_metadata():
    listings = {}
    for lib in dag.KEY_LIBRARIES + ("pytest", "hypothesis", "knotfix", "no-such-library-x", "pyyaml"):
        fast = dag._dist_info_version(lib, listings)
        assert fast is None or fast == dag._metadata_version(lib), lib
    assert dag.library_versions() == {"python": dag.library_versions()["python"],
                                      **{lib: dag._metadata_version(lib) for lib in dag.KEY_LIBRARIES}}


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
    from pipeline import publishing
    from pipeline.runner import Workspace, build_knot
    def publish_then_die(ws, name, files, key):
        # die half-way through writing the staging folder
        staging = ws.build_dir / ".staging" / f"{name}.{os.getpid()}.dead"
        staging.mkdir(parents=True, exist_ok=True)
        (staging / "manifest.json").write_bytes(b"half")
        os.kill(os.getpid(), signal.SIGKILL)
    publishing.publish = publish_then_die
    build_knot(sys.argv[1], Workspace(sys.argv[2], sys.argv[2] + "/knots", sys.argv[2] + "/build"), progress=None)
""")


def test_killed_build_then_clean_rebuild(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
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
    copy_knots(tmp_path / "knots", NEEDS)
    args = [sys.executable, "-m", "pipeline", "--knots-dir", str(tmp_path / "knots"),
            "--build-dir", str(tmp_path / "build"), "build", "--force", KNOT]
    procs = [subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    codes = [p.wait(timeout=300) for p in procs]
    assert codes == [0, 0], [p.stderr.read() for p in procs]
    assert _published_matches_manifest(tmp_path / "build" / KNOT)


def test_process_pool_builds_several_knots(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
    done = run_cli("--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build",
                   "build", "--jobs", "2", KNOT, OTHER)
    assert done.returncode == 0, done.stderr
    for name in (KNOT, OTHER):
        assert _published_matches_manifest(tmp_path / "build" / name)


HEAVY = ("numpy", "scipy", "shapely", "trimesh", "manifold3d", "networkx", "jinja2")


def test_cached_build_imports_no_heavy_library(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
    ws_args = ["--knots-dir", str(tmp_path / "knots"), "--build-dir", str(tmp_path / "build")]
    assert run_cli(*ws_args, "build", KNOT).returncode == 0
    probe = ("import sys; from pipeline.cli import main; rc = main(%r); "
             "print(rc, sorted(m for m in %r if m in sys.modules))") % (ws_args + ["build", KNOT], HEAVY)
    out = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True)
    assert out.stdout.strip() == "0 []", out.stdout + out.stderr
    assert "cached" in out.stderr


def test_progress_lines_name_each_stage(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
    args = ["--knots-dir", tmp_path / "knots", "--build-dir", tmp_path / "build", "build", KNOT]
    first, second = run_cli(*args), run_cli(*args)
    for stage in STAGES:
        assert any(stage in line and " s" in line for line in first.stderr.splitlines())
        assert any(stage in line and "cached" in line for line in second.stderr.splitlines())


def test_outputs_identical_across_folders_and_processes(tmp_path):
    outs = []
    for i in range(2):
        root = tmp_path / f"clone{i}"
        copy_knots(root / "knots", NEEDS)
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


# ------------------------------------------------------- environment faults (issue #12)
#
# One tiny build is shared (module scope); each test copies it. Faults a root user
# cannot get with chmod (a read-only or full disk) come through the KNOTFIX_FAULTS hook
# of pipeline/fsutil.py, in a subprocess or (monkeypatch.setenv) in-process.


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A folder holding knots/ (the tiny knots) and build/ with the tiny knot built and published."""
    root = tmp_path_factory.mktemp("built")
    copy_knots(root / "knots", NEEDS)
    done = run_cli("--knots-dir", root / "knots", "--build-dir", root / "build", "build", KNOT)
    assert done.returncode == 0, done.stderr
    return root


@pytest.fixture
def copy_of_built(built, tmp_path):
    """A private copy of the built workspace."""
    import shutil

    shutil.copytree(built / "knots", tmp_path / "knots")
    shutil.copytree(built / "build", tmp_path / "build", symlinks=True)
    return tmp_path


def _cli(root, *args, env=None, build_dir=None):
    import os

    full = {**os.environ, **(env or {})}
    return run_cli("--knots-dir", root / "knots", "--build-dir", build_dir or root / "build", *args, env=full)


def assert_environment_error(done, path_text, os_error):
    err = done.stderr
    assert done.returncode == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    first = next(line for line in err.splitlines() if line.startswith("error: "))
    assert path_text in first and os_error in first, err
    assert "\n  fix: " in err, err


def test_build_dir_that_is_a_file(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
    (tmp_path / "file").write_text("not a folder")
    for build_dir in (tmp_path / "file", tmp_path / "file" / "sub"):
        done = _cli(tmp_path, "build", KNOT, build_dir=build_dir)
        assert_environment_error(done, str(tmp_path / "file"), "(E")
        assert "is a file, not a folder" in done.stderr
    assert (tmp_path / "file").read_text() == "not a folder"


def test_locks_is_a_file(tmp_path):
    copy_knots(tmp_path / "knots", NEEDS)
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / ".locks").write_text("")
    done = _cli(tmp_path, "build", KNOT)
    assert_environment_error(done, str(tmp_path / "build" / ".locks"), "File exists (EEXIST)")
    assert "is a file, not a folder" in done.stderr


@pytest.mark.parametrize("point", ["mkdir", "lock", "write"])
def test_read_only_build_dir(tmp_path, point):
    copy_knots(tmp_path / "knots", NEEDS)
    done = _cli(tmp_path, "build", KNOT, env={"KNOTFIX_FAULTS": f"{point}=EROFS"})
    assert_environment_error(done, str(tmp_path / "build"), "Read-only file system (EROFS)")
    assert "read-only" in done.stderr.split("fix: ")[1]
    assert not (tmp_path / "build" / KNOT).exists()


def test_full_disk_while_staging_cleans_up_at_once(copy_of_built):
    out = copy_of_built / "build" / KNOT
    (out / EXTRA).write_bytes(b"dropped in by hand")  # so the cached build publishes again
    before = snapshot(out)
    done = _cli(copy_of_built, "build", KNOT, env={"KNOTFIX_FAULTS": "stage@3=ENOSPC"})
    assert_environment_error(done, str(copy_of_built / "build" / ".staging" / KNOT), "No space left on device (ENOSPC)")
    assert "disk is full" in done.stderr
    assert snapshot(out) == before, "a failed publish changed the published folder"
    assert list((copy_of_built / "build" / ".staging").iterdir()) == [], "the partial staging folder is still there"


def test_full_disk_in_the_cache(copy_of_built):
    done = _cli(copy_of_built, "build", "--force", KNOT, env={"KNOTFIX_FAULTS": "write=ENOSPC"})
    assert_environment_error(done, str(copy_of_built / "build" / ".cache"), "No space left on device (ENOSPC)")
    assert not [p for p in (copy_of_built / "build" / ".cache").rglob("*.tmp")], "temp files left behind"


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# ---------------------------------------------------------------- the publish window


def _stopped(pid: int) -> bool:
    with open(f"/proc/{pid}/stat") as fh:
        return fh.read().rsplit(")", 1)[1].split()[0] == "T"


def _build_stopped_at(root, faults):
    """Start a build that stops itself (SIGSTOP) at a fault point; return the process, stopped."""
    import os
    import time

    env = {**os.environ, "KNOTFIX_FAULTS": faults}
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "--knots-dir", str(root / "knots"), "--build-dir",
                             str(root / "build"), "build", KNOT], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not _stopped(proc.pid):
        assert proc.poll() is None, f"the build ended ({proc.returncode}) before stopping at {faults}"
        assert time.monotonic() < deadline, "the build never reached the fault point"
        time.sleep(0.05)
    return proc


def _kill(proc):
    import signal

    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.mark.parametrize("point, holds", [("swap", "old"), ("swapped", "new")])
def test_killed_at_the_swap_leaves_a_complete_folder(copy_of_built, point, holds):
    """renameat2(RENAME_EXCHANGE): stopped just before or just after the swap, and killed
    there, build/<knot>/ is the old complete folder or the new complete one."""
    out = copy_of_built / "build" / KNOT
    (out / EXTRA).write_bytes(b"x")  # old = with the extra file, new = without
    proc = _build_stopped_at(copy_of_built, f"{point}=stop")
    try:
        assert (out / EXTRA).exists() == (holds == "old")
        assert _published_matches_manifest(out) == (holds == "new")
        assert (out / "manifest.json").exists()
    finally:
        _kill(proc)
    assert (out / "manifest.json").exists() and (out / EXTRA).exists() == (holds == "old")
    ok = _cli(copy_of_built, "build", KNOT)
    assert ok.returncode == 0, ok.stderr
    assert _published_matches_manifest(out)
    assert not list((copy_of_built / "build" / ".staging").iterdir())


def test_fallback_without_exchange_publishes(copy_of_built):
    """Where renameat2 says EINVAL (a file system without RENAME_EXCHANGE) the two-rename
    fallback publishes the same folder."""
    out = copy_of_built / "build" / KNOT
    (out / EXTRA).write_bytes(b"x")
    done = _cli(copy_of_built, "build", KNOT, env={"KNOTFIX_FAULTS": "renameat2=EINVAL"})
    assert done.returncode == 0, done.stderr
    assert _published_matches_manifest(out)


def test_fallback_killed_between_its_renames_is_recovered(copy_of_built):
    """Killed in the fallback's window (old folder aside, new not yet in), the old folder
    is put back by the next knotfix build, which then publishes the new one."""
    out = copy_of_built / "build" / KNOT
    (out / EXTRA).write_bytes(b"x")
    proc = _build_stopped_at(copy_of_built, "renameat2=EINVAL,aside=stop")
    _kill(proc)
    assert not out.exists()  # the window the fallback cannot close: the old folder is parked
    (parked,) = (copy_of_built / "build" / ".staging").glob(f"{KNOT}.old.*")
    assert (parked / EXTRA).exists()
    done = _cli(copy_of_built, "build", KNOT)
    assert done.returncode == 0, done.stderr
    assert "put the previous one back" in done.stderr
    assert _published_matches_manifest(out)


def test_exchange_swaps_two_folders(tmp_path):
    from pipeline import fsutil

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x").write_text("a")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "x").write_text("b")
    fsutil.exchange(tmp_path / "a", tmp_path / "b")
    assert (tmp_path / "a" / "x").read_text() == "b" and (tmp_path / "b" / "x").read_text() == "a"


# ---------------------------------------------------- malformed cache and publish records


def _ws(root):
    return Workspace(root, root / "knots", root / "build")


@pytest.mark.parametrize("record", ["null", "[1]", '"text"', "{}", '{"key": 5}', "{\"key\": \"%s\", \"size\": \"1\"}"])
def test_malformed_meta_is_recomputed(copy_of_built, capsys, record):
    ws = _ws(copy_of_built)
    (payload,) = _entry_files(ws, "diagram")
    meta = payload.with_suffix(".meta")
    meta.write_text(record.replace("%s", payload.stem))
    runs = build(ws)
    assert runs["diagram"] is False and all(runs[s] for s in STAGES if s != "diagram")
    assert "note: cache entry" in capsys.readouterr().err
    assert build(ws) == states(default=True)


def test_stage_folder_replaced_by_a_file_is_repaired(copy_of_built, capsys):
    import shutil

    ws = _ws(copy_of_built)
    shutil.rmtree(ws.build_dir / ".cache" / "diagram")
    (ws.build_dir / ".cache" / "diagram").write_text("oops")
    assert build(ws)["diagram"] is False
    assert "was a file, not a folder; replaced it" in capsys.readouterr().err
    assert (ws.build_dir / ".cache" / "diagram").is_dir() and build(ws) == states(default=True)


@pytest.mark.parametrize("record", ["null", "[1]", '{"key": "k", "files": []}', '{"key": "k", "files": {"a": 1}}',
                                    "{not json"])
def test_malformed_publish_record_republishes(copy_of_built, capsys, record):
    ws = _ws(copy_of_built)
    path = ws.build_dir / ".cache" / "published" / f"{KNOT}.json"
    path.write_text(record)
    result = build_knot(KNOT, ws, progress=None)
    assert result.published
    assert "publish record" in capsys.readouterr().err
    assert _published_matches_manifest(ws.out_dir(KNOT))
    assert build_knot(KNOT, ws, progress=None).published is False


@pytest.mark.parametrize("extra", ["previews/extra.stl", "previews/notes.txt", "empty-folder/"])
def test_extra_file_in_the_published_folder_is_removed(copy_of_built, extra):
    ws = _ws(copy_of_built)
    out = ws.out_dir(KNOT)
    if extra.endswith("/"):
        (out / extra).mkdir()
    else:
        (out / extra).write_bytes(b"not from the manifest")
    result = build_knot(KNOT, ws, progress=None)
    assert result.published and all(r.cached for r in result.runs)
    assert not (out / extra).exists() and _published_matches_manifest(out)


# -------------------------------------------------------------- keys: content only


def test_keys_do_not_depend_on_the_working_folder(copy_of_built, monkeypatch):
    """Relative or absolute --knots-dir, from any working folder: the same keys."""
    keys = []
    for cwd, knots in ((copy_of_built, "knots"), (REPO, copy_of_built / "knots"),
                       (copy_of_built / "build", "../knots")):
        monkeypatch.chdir(cwd)
        spec = load_knot(KNOT, knots)
        keys.append(run_stages(spec, _ws(copy_of_built), "diagram").cache_keys)
    assert keys[0] == keys[1] == keys[2]


def test_build_from_another_folder_is_cached(copy_of_built):
    done = run_cli("--knots-dir", "knots", "--build-dir", "build", "build", KNOT, cwd=copy_of_built)
    assert done.returncode == 0, done.stderr
    stage_lines = [ln for ln in done.stderr.splitlines() if ln.startswith(f"[{KNOT}] ") and "done" not in ln]
    assert stage_lines and all(ln.endswith("cached") for ln in stage_lines), done.stderr
