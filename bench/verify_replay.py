"""Replay captured verify calls (bench/verify_capture.py) and compare: the result (every
check's name and numbers, or the Rejected and its reason) or the error must equal the
captured one exactly.

    .venv/bin/python bench/verify_replay.py [knot-prefix ...] [--profile] [--old=<commit>]

``--old=<commit>`` replays with pipeline/verify.py as it was at that commit (loaded
from git as a module of its own), for before/after timings under the same load; only
commits from before verify became the folder pipeline/verify/ (#10) have that file.
"""
from __future__ import annotations

import cProfile
import glob
import pickle
import pstats
import sys
import time

import pipeline.verify.stage as V

for a in sys.argv[1:]:
    if a.startswith("--old="):
        import importlib.util
        import subprocess
        from pathlib import Path

        src = subprocess.run(["git", "show", a[6:] + ":pipeline/verify.py"], capture_output=True, text=True,
                             check=True, cwd=Path(__file__).resolve().parent).stdout
        spec = importlib.util.spec_from_loader("pipeline.verify_old", loader=None)
        V = importlib.util.module_from_spec(spec)
        exec(compile(src, "verify_old.py", "exec"), V.__dict__)

args = [a for a in sys.argv[1:] if not a.startswith("--")]
prof = "--profile" in sys.argv
files = sorted(glob.glob("/tmp/vfy/*.pkl"))
if args:
    files = [f for f in files if any(f.split("/")[-1].startswith(a + "-") for a in args)]
bad = 0
for f in files:
    d = pickle.load(open(f, "rb"))
    p = cProfile.Profile() if prof else None
    t = time.process_time()
    w = time.perf_counter()
    if p:
        p.enable()
    try:
        res, err = V.verify(*d.get("args", ()), **d["kwargs"]), None
    except Exception as exc:  # noqa: BLE001
        res, err = None, repr(exc)
    if p:
        p.disable()
    dt, dw = time.process_time() - t, time.perf_counter() - w
    same = (res == d["result"]) and (err == d["error"])
    bad += not same
    print(f"{f.split('/')[-1]}: {dt:.2f} s cpu ({dw:.2f} s wall), captured {d['cpu']:.2f} s: "
          f"{'SAME' if same else 'DIFFERENT'}", flush=True)
    if not same:
        if err or d["error"]:
            print("  error now:", err, "\n  captured:", d["error"])
        elif not hasattr(res, "checks") or not hasattr(d["result"], "checks"):  # a Rejected on either side
            print("  now", res, "\n  was", d["result"])
        else:
            for a, b in zip(res.checks, d["result"].checks):
                if a != b:
                    print("  now", a, "\n  was", b)
            if res.checks == d["result"].checks:
                print("  now", res, "\n  was", d["result"])
    if p:
        pstats.Stats(p).sort_stats("cumulative").print_stats(35)
sys.exit(1 if bad else 0)
