"""How the costs grow with size (issue #11): chains of K overhand units (tools/chain.py,
3K crossings, the bed sized to the chain) run cold through the stage table to ``drive``
(``BENCH_CHAIN_THROUGH=layout``: to the layout, as the issue's scaling table asks), CPU
seconds per stage.

Measured, not asserted: the issue asks that costs grow gently, and the 64-crossing Ruyi
(#15) is out of reach while they grow as the rods stage did (7.7, 13.6, 31.8, 200.9 s
for K = 1, 2, 4, 8). ``BENCH_CHAIN`` sets the K's (default ``1,2,4,8``: about 2 min in all).
Each K runs in a fresh process with an empty stage cache, as the cold build bench does.
With two K's or more, a last line gives each stage's growth exponent e (CPU ∝ K^e, the
least-squares slope of log time against log K); the issue asks for e ≤ 1.5. The last
column is the build process's peak resident memory (issue #15: a chain of 60 units through
``drive`` in ≤ 180 s and < 4 GiB).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
ALL_STAGES = ("diagram", "rods", "curve", "layout", "arrangement", "drive")

DRIVER = """
import json, sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from pipeline import dag
from pipeline.loader import load_knot
from pipeline.runner import Workspace, run_stages
spec = load_knot(sys.argv[2], sys.argv[3])
ws = Workspace(sys.argv[4], sys.argv[3], Path(sys.argv[4]) / "build")
ws.cache = dag.Cache(Path(sys.argv[4]) / "cache", note=None)
times, last = {}, [time.process_time()]
def progress(name, run):
    now = time.process_time()
    times[run.stage] = now - last[0]
    last[0] = now
run_stages(spec, ws, sys.argv[5], progress=progress)
import resource
times["_peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
print(json.dumps(times))
"""


def chain_file(k: int, folder: Path) -> str:
    """Write knots/chain-K.yaml (and defaults.yaml) into ``folder``; return the name."""
    sys.path.insert(0, str(REPO / "tools"))
    import chain
    import knotgen

    (folder / "defaults.yaml").write_bytes((REPO / "knots" / "defaults.yaml").read_bytes())
    (folder / f"chain-{k}.yaml").write_text(knotgen.knot_yaml(chain.chain_knot(k), f"tools/chain.py {k}"))
    return f"chain-{k}"


def main() -> int:
    ks = [int(x) for x in os.environ.get("BENCH_CHAIN", "1,2,4,8").split(",") if x.strip()]
    through = os.environ.get("BENCH_CHAIN_THROUGH", "drive")
    stages = ALL_STAGES[:ALL_STAGES.index(through) + 1]
    print(f"== chains of K overhand units, cold, through {through} (CPU s per stage)")
    print("| K | crossings | " + " | ".join(stages) + " | total | peak MB |")
    print("|---:|---:|" + "---:|" * (len(stages) + 2))
    measured = {}
    for k in ks:
        with tempfile.TemporaryDirectory(prefix="knotfix-chain-") as tmp:
            knots = Path(tmp) / "knots"
            knots.mkdir()
            name = chain_file(k, knots)
            run = subprocess.run([sys.executable, "-c", DRIVER, str(REPO), name, str(knots), tmp, through],
                                 cwd=REPO, capture_output=True, text=True)
            if run.returncode != 0:
                why = (run.stderr.strip().splitlines() or ["?"])[-1]
                print(f"| {k} | {3 * k} | failed: {why} |")
                continue
            times = json.loads(run.stdout.strip().splitlines()[-1])
            peak = times.pop("_peak_mb")
            measured[k] = times
            cells = " | ".join(f"{times.get(s, 0.0):.2f}" for s in stages)
            print(f"| {k} | {3 * k} | {cells} | {sum(times.values()):.2f} | {peak:.0f} |", flush=True)
    if len(measured) >= 2:
        print("\n" + exponent_row(measured, stages))
    return 0


def exponent_row(measured, stages=ALL_STAGES) -> str:
    """The fitted growth exponent per stage: the least-squares slope of log CPU time
    against log K over the chains measured (a stage under 0.05 s at some K is left out:
    its time is interpreter noise there)."""
    import math

    cells = []
    for stage in stages + ("total",):
        pts = [(k, sum(t.values()) if stage == "total" else t.get(stage, 0.0)) for k, t in sorted(measured.items())]
        if len(pts) < 2 or min(v for _, v in pts) < 0.05:
            cells.append("—")
            continue
        xs, ys = [math.log(k) for k, _ in pts], [math.log(v) for _, v in pts]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        cells.append(f"{slope:.2f}")
    ks = ", ".join(str(k) for k in sorted(measured))
    return f"growth exponent (CPU ∝ K^e, K = {ks}): " + " | ".join(f"{s} {c}" for s, c in zip(stages + ("total",), cells))


if __name__ == "__main__":
    sys.exit(main())
