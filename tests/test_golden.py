"""Fresh builds match tests/golden/ byte for byte (rewrite only with `make golden`)."""

from __future__ import annotations

import json

import pytest

from conftest import LIBRARY, REPO
from pipeline.golden import golden_record

GOLDEN = REPO / "tests" / "golden"


@pytest.mark.parametrize("name", LIBRARY)
def test_outputs_match_golden(name, workspace):
    path = GOLDEN / f"{name}.json"
    assert path.exists(), f"no golden record for {name}: run `make golden` and commit it"
    expected = json.loads(path.read_text())
    got = golden_record(workspace, name)
    changed = sorted(rel for rel in set(expected["files"]) | set(got["files"])
                     if expected["files"].get(rel) != got["files"].get(rel))
    assert not changed, f"{name}: output bytes changed in {changed}; if intended, run `make golden`"
    assert got["summary"] == expected["summary"]
