"""``make bench``: speed targets, measured (not asserted in the test suite).

Runs every ``bench/bench_*.py`` (each prints its own lines), then the end-to-end timings
of the cloverleaf (issue #11), printed and written to ``build/bench.md``:

* cold build: ``BENCH_COLD_RUNS`` (3) builds, each in a fresh process with an empty stage
  cache in a temp folder (the parsed code versions of ``build/.cache/code`` are copied in,
  as after any earlier build; a first-ever build parses them too, ~0.5 s more) and the
  package's bytecode is compiled first (``compileall``, as ``make venv`` does and as any
  build after the first finds it, unless ``PYTHONDONTWRITEBYTECODE`` is set; compiling
  ``pipeline/`` costs a build ~0.5 s more where the bytecode is missing). CPU seconds
  per stage (the process's CPU time between the runner's progress reports, threads
  included) and in total (the whole process: interpreter, imports, stages, publishing);
  median and every run. Target: total ≤ 10 s.
* cached build: a second ``make build/cloverleaf`` must show every stage cached; wall
  seconds, median of 5. Target: ≤ 0.3 s.

* the machine's speed, at the start and the end: a fixed one-core Python loop and fixed
  manifold3d booleans on both cores (this VM's speed drifts with its host, and the two
  drift apart).
* every knot of ``knots/``: one cold build each (``BENCH_KNOT_RUNS``, default 1), CPU
  seconds per stage and in total, and the wall time of a fully cached ``make build/<knot>``
  (one warm-up build first, which fills the repository's cache). ``BENCH_KNOTS=none``
  skips this table (about 10 minutes); ``BENCH_KNOTS=a,b`` limits it. The Ruyi's row is
  held to issue #15's target, cold ≤ 60 s.

``BENCH_ONLY=end-to-end`` skips the ``bench_*.py`` scripts.
"""

from __future__ import annotations

import json
import os
import resource
import runpy
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TARGET_S = 0.3          # cached build, wall
COLD_TARGET_S = 10.0    # cold build, CPU
REPORT = REPO / "build" / "bench.md"

# Run in a fresh process: build one knot through the runner and print, as JSON, the CPU time
# (time.process_time: this process, all threads) each stage took, between progress reports.
COLD_DRIVER = """
import json, sys, time
from pipeline.runner import Workspace, build_knot
name, knots, build = sys.argv[1:4]
cpu, last = {}, [time.process_time()]
def progress(knot, run):
    now = time.process_time()
    cpu[run.stage] = cpu.get(run.stage, 0.0) + now - last[0]
    last[0] = now
    if run.cached:
        raise SystemExit(f"{run.stage} was cached in a cold build")
build_knot(name, Workspace(".", knots, build), progress=progress)
print(json.dumps(cpu))
"""


def cold_build(knot: str = "cloverleaf", runs: int = 3):
    """[(per-stage CPU dict, total CPU s, wall s)] for ``runs`` cold builds of ``knot``."""
    out = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory(prefix="knotfix-bench-") as tmp:
            code = REPO / "build" / ".cache" / "code"
            if code.is_dir():
                shutil.copytree(code, Path(tmp) / ".cache" / "code")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            run = subprocess.run([sys.executable, "-c", COLD_DRIVER, knot, str(REPO / "knots"), tmp],
                                 cwd=REPO, capture_output=True, text=True)
            wall = time.perf_counter() - start
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if run.returncode != 0:
            raise RuntimeError(f"cold build of {knot} failed:\n{run.stderr[-3000:]}")
        total = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        out.append((json.loads(run.stdout.strip().splitlines()[-1]), total, wall))
    return out


def cold_report(knot: str, runs) -> tuple:
    """(markdown lines, ok) for the cold builds."""
    stages = list(runs[0][0])
    head = "| stage | median CPU s | " + " | ".join(f"run {i + 1}" for i in range(len(runs))) + " |"
    lines = [f"### `{knot}` cold build (CPU seconds, {len(runs)} runs)", "", head,
             "|---|---:|" + "---:|" * len(runs)]
    for stage in stages:
        vals = [r[0].get(stage, 0.0) for r in runs]
        lines.append(f"| {stage} | {statistics.median(vals):.2f} | " + " | ".join(f"{v:.2f}" for v in vals) + " |")
    rest = [t - sum(r.values()) for r, t, _ in runs]
    lines.append(f"| (interpreter, imports, load, publish) | {statistics.median(rest):.2f} | "
                 + " | ".join(f"{v:.2f}" for v in rest) + " |")
    totals = [t for _, t, _ in runs]
    walls = [w for _, _, w in runs]
    median = statistics.median(totals)
    ok = median <= COLD_TARGET_S
    lines.append(f"| **total CPU** | **{median:.2f}** | " + " | ".join(f"{v:.2f}" for v in totals) + " |")
    lines.append(f"| wall | {statistics.median(walls):.2f} | " + " | ".join(f"{v:.2f}" for v in walls) + " |")
    lines += ["", f"Target: total CPU ≤ {COLD_TARGET_S:g} s: **{'PASS' if ok else 'FAIL'}**", ""]
    return lines, ok


def cached_runs(knot: str, repeats: int):
    """Wall seconds of ``repeats`` fully cached ``make build/<knot>`` runs (after one
    warm-up build) and whether every stage reported cached; None when make fails."""
    first = subprocess.run(["make", "-s", f"build/{knot}"], cwd=REPO, capture_output=True, text=True)
    if first.returncode != 0:
        print(f"cached build: make build/{knot} failed:\n{first.stderr}")
        return None
    times, all_cached = [], True
    for _ in range(repeats):
        start = time.perf_counter()
        run = subprocess.run(["make", "-s", f"build/{knot}"], cwd=REPO, capture_output=True, text=True)
        times.append(time.perf_counter() - start)
        stage_lines = [line for line in run.stderr.splitlines() if line.startswith(f"[{knot}] ") and "done" not in line]
        all_cached &= all(line.endswith("cached") for line in stage_lines)
    return times, all_cached


def cached_make_build(knot: str = "cloverleaf", repeats: int = 5) -> tuple:
    """(markdown lines, ok) for a fully cached ``make build/<knot>``."""
    got = cached_runs(knot, repeats)
    if got is None:
        return [f"cached build: make build/{knot} failed"], False
    times, all_cached = got
    median = statistics.median(times)
    ok = all_cached and median <= TARGET_S
    lines = [f"### `{knot}` fully cached (`make build/{knot}`, wall seconds, {repeats} runs)", "",
             f"median {median:.3f} s (min {min(times):.3f}, max {max(times):.3f}); every stage cached: "
             f"{all_cached}", "", f"Target: ≤ {TARGET_S} s wall: **{'PASS' if ok else 'FAIL'}**", ""]
    return lines, ok


STAGE_COLUMNS = ("diagram", "rods", "curve", "layout", "arrangement", "drive", "export", "verify", "sheet",
                 "files")


def every_knot_report(knots, runs: int) -> list:
    """Markdown lines: per knot, the median cold build's CPU per stage and in total, and
    the cached build's wall time."""
    verdict = []
    lines = [f"### Every knot: cold build (CPU seconds, median of {runs}) and cached build (wall)", "",
             "| knot | " + " | ".join(STAGE_COLUMNS) + " | **total CPU** | cached wall |",
             "|---|" + "---:|" * (len(STAGE_COLUMNS) + 2)]
    for knot in knots:
        print(f"  {knot}: cold", flush=True)
        cold = cold_build(knot, runs)
        print(f"  {knot}: cached", flush=True)
        got = cached_runs(knot, 1)
        if got is None:
            raise RuntimeError(f"make build/{knot} failed")
        wall = f"{got[0][0]:.3f}" + ("" if got[1] else " (not all cached)")
        cells = [statistics.median(r[0].get(st, 0.0) for r in cold) for st in STAGE_COLUMNS]
        total = statistics.median(t for _, t, _ in cold)
        lines.append(f"| {knot} | " + " | ".join(f"{c:.2f}" for c in cells) + f" | **{total:.2f}** | {wall} |")
        if knot == "ruyi":
            verdict.append(f"Target (issue #15): the Ruyi cold ≤ {RUYI_TARGET_S:g} s CPU: "
                           f"**{'PASS' if total <= RUYI_TARGET_S else 'FAIL'}** ({total:.1f} s)")
    return lines + [""] + (verdict + [""] if verdict else [])


RUYI_TARGET_S = 60.0

REFERENCE_LOOP = "s = 0\nfor i in range(10_000_000):\n    s += i * i\n"


BOOLEAN_REFERENCE = """
import time, manifold3d as m
a, b = m.Manifold.sphere(20.0, 256), m.Manifold.sphere(20.0, 256).translate((10.0, 3.0, 1.0))
c = m.Manifold.cube((30.0, 30.0, 30.0), True).rotate((10.0, 20.0, 30.0))
t, w = time.process_time(), time.perf_counter()
((a ^ b) - c).volume() + ((a + c) - b).volume()
print(time.process_time() - t, time.perf_counter() - w)
"""


def boolean_speed() -> tuple:
    """(CPU s, wall s) of fixed manifold3d booleans (two 256-segment spheres and a cube,
    about 0.7 s of CPU over both cores), best of 3 by CPU: manifold runs on both cores,
    and its speed drifts apart from the one-core loop of :func:`machine_speed` (on one
    day the loop slowed by 1.7× while these booleans did not)."""
    runs = [tuple(float(x) for x in subprocess.run([sys.executable, "-c", BOOLEAN_REFERENCE], capture_output=True,
                                                   text=True, check=True).stdout.split()) for _ in range(3)]
    return min(runs)


def machine_speed() -> float:
    """CPU seconds of a fixed pure-Python loop (10⁷ multiply-adds) in a fresh interpreter,
    best of 3 (the bench takes it at its start and at its end). This machine is a VM whose
    speed drifts with its host's load: the same loop took from 2.5 s to 4.6 s on one day,
    minutes apart, and the Python part of every CPU time of the bench moves with it."""
    code = ("import time\nt = time.process_time()\n" + REFERENCE_LOOP + "print(time.process_time() - t)\n")
    return min(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                    check=True).stdout) for _ in range(3))


def main() -> int:
    ok = True
    if os.environ.get("BENCH_ONLY") != "end-to-end":
        for script in sorted((REPO / "bench").glob("bench_*.py")):
            print(f"== {script.name}")
            try:
                result = runpy.run_path(str(script), run_name="__main__")
                ok &= result.get("OK", True) is not False
            except SystemExit as exc:
                ok &= not exc.code
    print("== end-to-end")
    speed_before, booleans_before = machine_speed(), boolean_speed()
    import compileall

    compileall.compile_dir(str(REPO / "pipeline"), quiet=1)  # the bytecode an installed package has
    cached, cached_ok = cached_make_build()   # first, so that build/.cache/code is filled
    cold, cold_ok = cold_report("cloverleaf", cold_build("cloverleaf", int(os.environ.get("BENCH_COLD_RUNS", "3"))))
    chosen = os.environ.get("BENCH_KNOTS", "all")
    knots = ([] if chosen == "none" else sorted(p.stem for p in (REPO / "knots").glob("*.yaml") if p.stem != "defaults")
             if chosen == "all" else chosen.split(","))
    table = every_knot_report(knots, int(os.environ.get("BENCH_KNOT_RUNS", "1"))) if knots else []
    load = os.getloadavg()
    speed_after, booleans_after = machine_speed(), boolean_speed()
    lines = ["# knotfix bench", "", f"{time.strftime('%Y-%m-%d %H:%M:%S')}, {os.cpu_count()} CPUs, load average "
             f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end (CPU seconds are those of the build's process)",
             "", f"Machine speed: a reference Python loop (10⁷ multiply-adds) took {speed_before:.2f} s of CPU at "
             f"the start and {speed_after:.2f} s at the end, best of 3 (2.5–4.6 s on this VM on 2026-12-18; the "
             "Python part of every CPU time below scales with it). Fixed manifold booleans on both cores took "
             f"{booleans_before[0]:.2f} s CPU / {booleans_before[1]:.2f} s wall at the start and {booleans_after[0]:.2f} / "
             f"{booleans_after[1]:.2f} s at the end (0.67–0.81 / 0.37–0.46 s on 2026-12-18: the booleans' part).", "",
             *cold, *cached,
             *table]
    text = "\n".join(lines) + "\n"
    print(text)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(text)
    print(f"written: {REPORT.relative_to(REPO)}")
    return 0 if ok and cached_ok and cold_ok else 1


if __name__ == "__main__":
    sys.exit(main())
