"""Fresh builds match tests/golden/ byte for byte (rewrite only with `make golden`).

On a mismatch the failure says what moved: per part the change in volume, bounding box
and triangle count (read back from the STLs), then the other files added, removed or
changed.
"""

from __future__ import annotations

import copy
import hashlib
import json

import pytest

from conftest import LIBRARY, REPO, copy_knots, shared_workspace
from pipeline.golden import FORMAT, compare_records, golden_record, write_golden

GOLDEN = REPO / "tests" / "golden"


@pytest.mark.parametrize("name", LIBRARY)
def test_outputs_match_golden(name, tmp_path):
    workspace = shared_workspace(tmp_path, None)  # the session's stage cache: see conftest
    path = GOLDEN / f"{name}.json"
    assert path.exists(), f"no golden record for {name}: run `make golden` and commit it"
    expected = json.loads(path.read_text())
    problems = compare_records(expected, golden_record(workspace, name))
    assert not problems, (f"{name}: the build differs from tests/golden/{name}.json:\n  " + "\n  ".join(problems)
                          + "\nif intended, run `make golden` and say in the commit message what changed")
    # the print-shop gate on the same build: lib3mf strict and PrusaSlicer on every STL and 3MF
    from printgate import gate_problems

    out = workspace.out_dir(name)
    plates = json.loads((out / "manifest.json").read_text()).get("plates", [])
    bad = gate_problems(out, {p["file"]: len(p["parts"]) for p in plates})
    assert not bad, f"{name}: " + "; ".join(bad)


@pytest.fixture(scope="module")
def overhand_golden(tmp_path_factory):
    """The overhand built once, with its golden record written to a temp folder (not tests/golden/)."""
    from pipeline.runner import Workspace

    root = tmp_path_factory.mktemp("golden-overhand")
    ws = Workspace(root, copy_knots(root / "knots", ["overhand"]), root / "build")
    assert write_golden(ws, root / "golden") == ["overhand: written"]
    return ws, json.loads((root / "golden" / "overhand.json").read_text())


def test_record_hashes_every_file_and_reads_parts_back(overhand_golden):
    ws, record = overhand_golden
    out = ws.out_dir("overhand")
    on_disk = {p.relative_to(out).as_posix(): p for p in out.rglob("*") if p.is_file()}
    assert record["format"] == FORMAT and set(record["files"]) == set(on_disk) and "manifest.json" in on_disk
    for rel, path in on_disk.items():
        assert record["files"][rel] == hashlib.sha256(path.read_bytes()).hexdigest(), rel
    manifest = json.loads(on_disk["manifest.json"].read_bytes())
    assert set(record["parts"]) == {p["file"] for p in manifest["parts"]}
    for part in manifest["parts"]:  # from the STL bytes, agreeing with what the manifest says
        got = record["parts"][part["file"]]
        assert got["triangles"] == (on_disk[part["file"]].stat().st_size - 84) // 50
        assert got["volume_mm3"] == pytest.approx(part["volume_mm3"], abs=1e-3)
        assert sum(got["bbox_mm"], []) == pytest.approx(sum(part["bbox_mm"], []), abs=1e-4)


def test_a_fresh_build_matches_its_record(overhand_golden):
    ws, record = overhand_golden
    assert compare_records(record, golden_record(ws, "overhand")) == []


def test_a_mismatch_says_what_moved(overhand_golden):
    ws, record = overhand_golden
    old = copy.deepcopy(record)
    top = old["parts"]["parts/top.stl"]
    top["volume_mm3"] -= 12.5
    top["bbox_mm"][1][2] += 0.25
    top["triangles"] += 4
    old["files"]["parts/top.stl"] = "0" * 64
    old["files"]["parts/bottom.stl"] = "1" * 64  # bytes only
    old["files"]["previews/rods.svg"] = "2" * 64
    old["files"]["previews/gone.svg"] = "3" * 64
    del old["files"]["string-path.json"]
    problems = compare_records(old, golden_record(ws, "overhand"))
    assert problems[0].startswith("parts/bottom.stl: bytes changed; volume, bbox and triangle count the same")
    assert problems[1].startswith("parts/top.stl: volume ") and "(+12.500)" in problems[1]
    assert "bbox Δmin +0.0000 +0.0000 +0.0000 Δmax +0.0000 +0.0000 -0.2500 mm" in problems[1]
    assert "(-4)" in problems[1]
    assert problems[2:] == ["added: string-path.json", "removed: previews/gone.svg", "changed: previews/rods.svg"]


def test_an_old_format_record_asks_for_make_golden(overhand_golden):
    ws, record = overhand_golden
    old = {"name": "overhand", "summary": record["summary"],
           "files": {k: v for k, v in record["files"].items() if k != "manifest.json"}}
    old["files"]["previews/rods.svg"] = "2" * 64
    problems = compare_records(old, golden_record(ws, "overhand"))
    assert "run `make golden`" in problems[0] and problems[1:] == ["changed: previews/rods.svg"]
