"""The code's layout shows the pipeline (issue #10): every stage row names its own file or
folder and its function takes exactly the row's inputs; no stage module imports another;
functions stay within 80 lines and modules within 400, except the allowlist in
pyproject.toml ([tool.knotfix.*], each entry with its reason and today's size, which may
shrink but not grow)."""

from __future__ import annotations

import ast
import inspect
import tomllib
from pathlib import Path

import pytest

from pipeline.dag import STAGES

REPO = Path(__file__).resolve().parent.parent
CONFIG = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["knotfix"]
MAX_FUNCTION_LINES, MAX_MODULE_LINES = 80, 400


def _modules():
    return sorted(p for p in (REPO / "pipeline").rglob("*.py"))


def _rel(path: Path) -> str:
    return path.relative_to(REPO).as_posix()


@pytest.mark.parametrize("stage", STAGES, ids=lambda s: s.name)
def test_each_stage_row_names_its_own_file_or_folder_and_takes_its_inputs(stage):
    module = stage.module.split(".")
    assert module[1] == stage.name, f"{stage.name} lives in {stage.module}"
    assert (REPO / "pipeline" / f"{stage.name}.py").is_file() or (REPO / "pipeline" / stage.name).is_dir()
    params = inspect.signature(stage.load()).parameters
    required = {n for n, p in params.items() if p.default is inspect.Parameter.empty}
    # the runner passes exactly the row's inputs: each must be a parameter, and every
    # parameter without a default must be among them
    assert set(stage.inputs) <= set(params), f"{stage.name}: the row passes {set(stage.inputs) - set(params)}"
    assert required <= set(stage.inputs), f"{stage.name}: the function needs {required - set(stage.inputs)}"


def _stage_package(module: str) -> str:
    return module.rsplit(".", 1)[0] if module.endswith(".stage") else module


def test_no_stage_module_imports_another_beyond_the_allowlist():
    stages = {_stage_package(s.module) for s in STAGES}
    found = set()
    for path in _modules():
        me = _rel(path)[:-3].replace("/", ".").removesuffix(".__init__")
        mine = next((s for s in stages if me == s or me.startswith(s + ".")), None)
        if mine is None:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module] if isinstance(node, ast.ImportFrom) and node.module else \
                [a.name for a in node.names] if isinstance(node, ast.Import) else []
            for name in names:
                other = next((s for s in stages if name == s or name.startswith(s + ".")), None)
                if other is not None and other != mine:
                    found.add(f"{mine} -> {other}")
    allowed = set(CONFIG["stage_imports"])
    assert found <= allowed, f"new stage-to-stage imports: {sorted(found - allowed)}"
    assert allowed <= found, f"allowlisted imports that are gone (drop them): {sorted(allowed - found)}"


def test_functions_and_modules_stay_short_or_are_allowlisted_and_do_not_grow():
    long_modules, long_functions = {}, {}
    for path in _modules():
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            long_modules[_rel(path)] = text.count("\n")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long_functions[f"{_rel(path)}:{node.name}"] = lines
    for found, allowed, kind in ((long_modules, CONFIG["long_modules"], "module"),
                                 (long_functions, CONFIG["long_functions"], "function")):
        for name, lines in sorted(found.items()):
            assert name in allowed, f"{kind} {name} has {lines} lines (limit: split it, or allowlist it with a reason)"
            assert lines <= allowed[name][0], f"{kind} {name} grew to {lines} lines (allowlisted at {allowed[name][0]})"
            assert allowed[name][1].strip(), f"{kind} {name}: the allowlist entry needs its reason"
        # an entry says today's size of something still too long: one that shrank or went is updated
        stale = {name: (entry[0], found.get(name)) for name, entry in allowed.items() if found.get(name) != entry[0]}
        assert not stale, f"{kind} allowlist entries not at today's size (allowlisted, found): {stale}"


def test_parameter_defaults_live_only_in_defaults_yaml():
    """A parameter's default is knots/defaults.yaml's (the loader fills every knot with it):
    no ``.get("<parameter>", <fallback>)`` in the stages, where a second default could
    drift from the first. The loader, which reads the user's raw mapping, is exempt."""
    import yaml

    groups = yaml.safe_load((REPO / "knots" / "defaults.yaml").read_text())
    keys = {k for group in groups.values() if isinstance(group, dict) for k in group}
    found = []
    for path in _modules():
        if path.name in ("loader.py", "schema.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get"
                    and len(node.args) == 2 and isinstance(node.args[0], ast.Constant)
                    and node.args[0].value in keys and isinstance(node.args[1], ast.Constant)):
                found.append(f"{_rel(path)}:{node.lineno} {node.args[0].value!r}")
    assert len(keys) > 20
    assert not found, f"second defaults in code (use the parameter as loaded): {found}"
