"""The same bytes on every CPU (DESIGN §5 "Output is deterministic").

Another CPU is imitated on this one in three ways, each in a fresh process with a
cold, private cache, and every output file must equal ``tests/golden/`` byte for byte:

* last-bit noise: a seeded 30 % of numpy's and ``math``'s transcendental, ``sqrt``
  and ``hypot`` results move one ulp (``tests/noise.py``), two seeds among the knots;
* other BLAS kernels: ``OPENBLAS_CORETYPE`` set to an older and a newer core;
* other numpy kernels: ``NPY_DISABLE_CPU_FEATURES`` set to every feature this
  machine's numpy dispatches on, so only the baseline kernels run (two knots).

The knots: the figure-eight and the double-coin (four pieces), the shoelace (six
pieces in tiles), and the sounding line: constraints measured on stacked passes, a
stretched six-piece candidate rejected for its size, the spool plan and a sliding cam,
whose plate is built in its own turned frame.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import pytest

from conftest import REPO, copy_knots

GOLDEN = REPO / "tests" / "golden"
NOISE = REPO / "tests" / "noise.py"
NOISE_CASES = [("figure-eight", 1, "Prescott"), ("double-coin", 2, "Haswell"), ("shoelace", 1, "Haswell"),
               ("sounding-line", 2, "Prescott")]
# the shoelace (50 s CPU cold) is left to its noise case: one-ulp noise on 30 % of the results
# covers what baseline kernels change (a last bit here and there)
BASELINE_CASES = ["figure-eight", "double-coin"]
PARALLEL = 2  # builds at once (the machine has two cores)


def dispatched_features() -> str:
    """The CPU features this machine's numpy picks kernels for at run time."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return " ".join(f for f in __cpu_dispatch__ if __cpu_features__.get(f))


def _command(folder, name, seed, env):
    knots = copy_knots(folder / "knots", [name])
    full = {k: v for k, v in os.environ.items() if k not in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")}
    full.update(env)
    argv = [sys.executable, str(NOISE), "--seed", str(seed), "--knots-dir", str(knots),
            "--build-dir", str(folder / "build"), name]
    return argv, full


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """Every case built in a fresh process with a cold private cache, two at a time:
    {case: (output folder, returncode, stderr)}."""
    cases = {("noise", name, seed, core): (seed, {"OPENBLAS_CORETYPE": core}) for name, seed, core in NOISE_CASES}
    features = dispatched_features()
    if features:
        cases.update({("baseline", name): (0, {"NPY_DISABLE_CPU_FEATURES": features}) for name in BASELINE_CASES})
    todo, running, done = list(cases.items()), [], {}
    while todo or running:
        while todo and len(running) < PARALLEL:
            case, (seed, env) = todo.pop(0)
            folder = tmp_path_factory.mktemp("same-bytes")
            argv, full = _command(folder, case[1], seed, env)
            log = open(folder / "stderr.txt", "w")
            proc = subprocess.Popen(argv, cwd=REPO, env=full, stdout=subprocess.DEVNULL, stderr=log)
            running.append((case, folder, proc, log))
        case, folder, proc, log = running.pop(0)
        proc.wait(timeout=1800)
        log.close()
        done[case] = (folder / "build" / case[1], proc.returncode, (folder / "stderr.txt").read_text())
    return done


def moved_files(out, name) -> list:
    """Files whose bytes differ from the golden record, or that only one side has."""
    expected = json.loads((GOLDEN / f"{name}.json").read_text())["files"]
    got = {p.relative_to(out).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
           for p in sorted(out.rglob("*")) if p.is_file()}
    if "manifest.json" not in expected:
        got.pop("manifest.json", None)
    return sorted(rel for rel in set(expected) | set(got) if expected.get(rel) != got.get(rel))


@pytest.mark.slow
@pytest.mark.parametrize("name,seed,coretype", NOISE_CASES)
def test_last_bit_noise_leaves_the_bytes(builds, name, seed, coretype):
    out, code, err = builds[("noise", name, seed, coretype)]
    assert code == 0, err[-3000:]
    moved = moved_files(out, name)
    assert not moved, f"{name} under one-ulp noise (seed {seed}, OpenBLAS {coretype}) moved {moved}"


@pytest.mark.slow
@pytest.mark.parametrize("name", BASELINE_CASES)
def test_baseline_numpy_kernels_leave_the_bytes(builds, name):
    if ("baseline", name) not in builds:
        pytest.skip("this machine's numpy dispatches no kernel beyond its baseline")
    out, code, err = builds[("baseline", name)]
    assert code == 0, err[-3000:]
    moved = moved_files(out, name)
    assert not moved, f"{name} with NPY_DISABLE_CPU_FEATURES={dispatched_features()!r} moved {moved}"


def test_noise_really_moves_last_bits():
    """The harness is live: after install(), sin and math.sin differ from the plain ones."""
    code = ("import math, numpy as np, sys; sys.path.insert(0, 'tests'); import noise; "
            "x = np.linspace(0.1, 3, 2000); a = np.sin(x).copy(); b = [math.sin(v) for v in x[:200]]; "
            "noise.install(7); c = np.sin(x); d = [math.sin(v) for v in x[:200]]; "
            "n = int((a != c).sum()); m = sum(p != q for p, q in zip(b, d)); "
            "assert 300 < n < 900 and 20 < m < 100, (n, m); "
            "assert np.all(np.abs(a - c) <= np.spacing(np.abs(a))), 'more than one ulp'")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
