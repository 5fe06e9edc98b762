"""The bad-input corpus (tests/bad/*.yaml): every broken knot file gets a clear error.

Each case is a small knot file whose leading comment block says what to expect::

    # expect: <substring of the error message>     (one or more; all must appear)
    # line: <N>                                     (optional: the error names this line)
    # file: <other.yaml>                            (optional: the error is in this file, not the case)
    # with: <other.yaml>                            (optional: copy this corpus file next to the case)
    # nofix                                         (optional: the error has no "fix:" line)

A case is run by copying it (and ``knots/defaults.yaml``) into a temporary ``knots/``
folder and running the CLI there with ``--knots-dir`` and ``--build-dir`` in the
temporary folder. DESIGN §3 "Bad input": exit code 2, a message naming the file,
what is wrong and how to fix it, no traceback, nothing written under build/<name>/.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
BAD = Path(__file__).resolve().parent / "bad"
DEFAULTS = REPO / "knots" / "defaults.yaml"
GOOD = REPO / "knots" / "overhand.yaml"
HEADER_RE = re.compile(r"^#\s*(expect|line|file|with|nofix)\b:?\s*(.*?)\s*$")


@dataclass
class Case:
    path: Path
    expect: list = field(default_factory=list)
    line: int | None = None
    file: str | None = None
    with_files: list = field(default_factory=list)
    fix: bool = True

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def error_file(self) -> str:
        return self.file or self.path.name


def read_case(path: Path) -> Case:
    """Parse the leading comment block of a corpus file (bytes: some cases are not UTF-8)."""
    case = Case(path)
    for raw in path.read_bytes().decode("utf-8", errors="replace").splitlines():
        if not raw.startswith("#"):
            break
        m = HEADER_RE.match(raw)
        if not m:
            continue
        key, value = m.groups()
        if key == "expect":
            case.expect.append(value)
        elif key == "line":
            case.line = int(value)
        elif key == "file":
            case.file = value
        elif key == "with":
            case.with_files.append(value)
        else:
            case.fix = False
    return case


CASES = [read_case(p) for p in sorted(BAD.glob("*.yaml"))]


# `build` runs as `python -m pipeline`, `check` through the installed `knotfix` script (when there is one).
KNOTFIX_SCRIPT = Path(sys.executable).with_name("knotfix")
ENTRY = {"check": [str(KNOTFIX_SCRIPT)] if KNOTFIX_SCRIPT.exists() else [sys.executable, "-m", "pipeline"]}


def knotfix(tmp: Path, command: str, *args) -> subprocess.CompletedProcess:
    """Run a CLI command on the library in ``tmp/knots``, building into ``tmp/build``."""
    entry = ENTRY.get(command, [sys.executable, "-m", "pipeline"])
    cmd = [*entry, "--knots-dir", str(tmp / "knots"), "--build-dir", str(tmp / "build"), command, *args]
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, errors="replace", timeout=120)


def library(tmp: Path, *files: Path) -> Path:
    """A temporary knots/ folder holding defaults.yaml and ``files``."""
    knots = tmp / "knots"
    knots.mkdir(parents=True, exist_ok=True)
    for f in (DEFAULTS, *files):
        shutil.copyfile(f, knots / f.name)
    return knots


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def error_text(stderr: str) -> str:
    """The rendered error: the ``error:`` line and its ``fix:`` line (build adds progress
    lines before it, for the stages that ran, and a summary line after)."""
    lines = stderr.splitlines()
    lines = lines[next((i for i, ln in enumerate(lines) if ln.startswith("error: ")), 0):]
    keep = lines[:1] + [ln for ln in lines[1:2] if ln.startswith("  fix: ")]
    return "\n".join(keep)


def assert_clear_error(case: Case, proc: subprocess.CompletedProcess) -> None:
    err = proc.stderr
    assert proc.returncode == 2, f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{err}"
    assert "Traceback" not in err, err
    before = err.split("error: ")[0].splitlines()
    assert all(line.startswith("[") and line.endswith((" s", "cached")) for line in before), err  # progress only
    first = error_text(err).splitlines()[0]
    assert first.startswith("error: "), err
    assert case.error_file in first, f"the error does not name {case.error_file}:\n{err}"
    for text in case.expect:
        assert text in err, f"expected {text!r} in:\n{err}"
    if case.line is not None:
        assert f"{case.error_file}:{case.line}: " in first, f"expected line {case.line}:\n{err}"
    has_fix = "\n  fix: " in err
    assert has_fix == case.fix, ("no fix: line" if case.fix else "unexpected fix: line (drop # nofix)") + f"\n{err}"


@pytest.fixture(scope="module")
def run_case(tmp_path_factory):
    """``run_case(case, command)`` → (tmp folder, finished process); each case and command runs once.

    Both commands of a case run on the same temporary library, so their messages name the same path.
    """
    folders: dict = {}
    done: dict = {}

    def run(case: Case, command: str):
        if case.name not in folders:
            folders[case.name] = tmp_path_factory.mktemp(case.name)
            library(folders[case.name], case.path, *(BAD / f for f in case.with_files))
        tmp = folders[case.name]
        if (case.name, command) not in done:
            done[case.name, command] = knotfix(tmp, command, case.name)
        return tmp, done[case.name, command]

    return run


each_case = pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)


def test_corpus_is_well_formed():
    assert len(CASES) >= 30
    readme = (BAD / "README.md").read_text(encoding="utf-8")
    for c in CASES:
        assert c.expect, f"{c.path.name} has no '# expect:' line"
        assert f"`{c.path.name}`" in readme, f"{c.path.name} is not listed in tests/bad/README.md"
        for other in c.with_files:
            assert (BAD / other).exists(), f"{c.path.name}: '# with: {other}' does not exist"


@each_case
def test_build_reports_a_clear_error(case, run_case):
    tmp, proc = run_case(case, "build")
    assert_clear_error(case, proc)
    out = tmp / "build" / case.name
    assert not out.exists(), f"{out} was written: {sorted(out.rglob('*'))}"


@each_case
def test_check_reports_the_same_error(case, run_case):
    _, check = run_case(case, "check")
    assert_clear_error(case, check)
    assert check.stdout == ""
    _, build = run_case(case, "build")
    assert error_text(check.stderr) == error_text(build.stderr)


def test_unsafe_yaml_runs_nothing(tmp_path):
    """The ``!!python/object/apply:os.system`` case must not run its command."""
    case = next(c for c in CASES if c.name == "unsafe-yaml")
    library(tmp_path, case.path)
    for command in ("build", "check"):
        proc = knotfix(tmp_path, command, case.name)
        assert proc.returncode == 2
        assert "hi" not in proc.stdout.split()


def test_failed_build_keeps_published_folder(tmp_path):
    """A failed build leaves a previously published build/<name>/ byte-identical."""
    knots = library(tmp_path, GOOD)
    name = GOOD.stem
    proc = knotfix(tmp_path, "build", name)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "build" / name
    before = snapshot(out)
    assert before, "the good build published nothing"
    broken = {"yaml": "[unclosed\n", "schema": "name: overhand\ntitel: x\n",
              "diagram": GOOD.read_text(encoding="utf-8").replace('"1+ 2- 3+ 1- 2+ 3-"', '"1+ 2- 3+ 2+ 1- 3-"')}
    for stage, text in broken.items():
        (knots / GOOD.name).write_text(text, encoding="utf-8")
        proc = knotfix(tmp_path, "build", name)
        assert proc.returncode == 2, f"{stage}: {proc.stderr}"
        assert proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr, proc.stderr
        assert snapshot(out) == before, f"a failed build ({stage} error) changed {out}"
