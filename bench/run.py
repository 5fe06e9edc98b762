"""``make bench``: speed targets, measured (not asserted in the test suite).

Runs every ``bench/bench_*.py`` (each prints its own lines) and the end-to-end
cached-build timing: a second ``make build/cloverleaf`` must show every stage
cached and take under 1.5 s wall.
"""

from __future__ import annotations

import runpy
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TARGET_S = 1.5


def cached_make_build(knot: str = "cloverleaf", repeats: int = 5) -> bool:
    first = subprocess.run(["make", "-s", f"build/{knot}"], cwd=REPO, capture_output=True, text=True)
    if first.returncode != 0:
        print(f"cached build: make build/{knot} failed:\n{first.stderr}")
        return False
    times, all_cached = [], True
    for _ in range(repeats):
        start = time.perf_counter()
        run = subprocess.run(["make", "-s", f"build/{knot}"], cwd=REPO, capture_output=True, text=True)
        times.append(time.perf_counter() - start)
        stage_lines = [line for line in run.stderr.splitlines() if line.startswith(f"[{knot}] ") and "done" not in line]
        all_cached &= all(line.endswith("cached") for line in stage_lines)
    median = statistics.median(times)
    ok = all_cached and median < TARGET_S
    print(f"cached `make build/{knot}`: median {median:.3f} s over {repeats} (min {min(times):.3f}, "
          f"max {max(times):.3f}); every stage cached: {all_cached}; target < {TARGET_S} s: "
          f"{'PASS' if ok else 'FAIL'}")
    return ok


def main() -> int:
    ok = True
    for script in sorted((REPO / "bench").glob("bench_*.py")):
        print(f"== {script.name}")
        try:
            result = runpy.run_path(str(script), run_name="__main__")
            ok &= result.get("OK", True) is not False
        except SystemExit as exc:
            ok &= not exc.code
    print("== end-to-end")
    ok &= cached_make_build()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
