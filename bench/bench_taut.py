"""Benchmark :func:`pipeline.geom.taut.taut_path` on seeded random instances.

Discs on a jittered grid (pitch 10 mm, effective radius 2.0-3.0 mm, jitter
+-1.5 mm), the loose string a seeded random walk (steps ~4 mm) that avoids the
discs and weaves through the field.  Prints milliseconds per solve (best of
several repeats) for 20, 50 and 200 discs, and how many discs the taut string
touches.

Run:  cd /work/main && /tmp/venvtest/bin/python -m bench.bench_taut
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np


def make_instance(n_discs: int, n_steps: int, seed: int = 0):
    """Seeded instance: ``(points (n, 2) mm, centres (m, 2) mm, radii (m,) mm)``."""
    rng = np.random.default_rng(seed)
    cols = int(math.ceil(math.sqrt(n_discs)))
    rows = int(math.ceil(n_discs / cols))
    pitch = 10.0
    gx, gy = np.meshgrid(np.arange(cols) * pitch, np.arange(rows) * pitch)
    centres = np.c_[gx.ravel(), gy.ravel()][:n_discs] + rng.uniform(-1.5, 1.5, (n_discs, 2))
    radii = rng.uniform(2.0, 3.0, n_discs)
    lo, hi = centres.min(0) - pitch / 2, centres.max(0) + pitch / 2

    def clear(a, b):
        d = b - a
        s = np.clip(((centres - a) @ d) / (d @ d), 0.0, 1.0)
        return bool(np.all(np.hypot(*(centres - (a + s[:, None] * d)).T) > radii + 0.05))

    # start in a gap between grid cells
    p = np.array([lo[0] + 0.2, lo[1] + 0.2])
    pts = [p]
    heading = rng.uniform(0, 2 * math.pi)
    while len(pts) < n_steps:
        heading += rng.normal(0.0, 0.7)
        q = pts[-1] + 4.0 * np.array([math.cos(heading), math.sin(heading)])
        if np.any(q < lo) or np.any(q > hi):
            heading += math.pi / 2
            continue
        if clear(pts[-1], q):
            pts.append(q)
        else:
            heading += rng.normal(0.0, 1.5)
    return np.asarray(pts), centres, radii


def bench(n_discs: int, n_steps: int, seed: int = 0, repeats: int = 5):
    from pipeline.geom.taut.path import taut_path

    pts, centres, radii = make_instance(n_discs, n_steps, seed)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        path = taut_path(pts, centres, radii)
        best = min(best, time.perf_counter() - t0)
    return best * 1e3, path, pts


TARGET_MS_200 = 200.0  # issue #3: one solve among 200 discs under 0.2 s
TARGET_RODS_S = 2.0  # issue #3: the cloverleaf's whole rods stage under 2 s


def rods_stage_seconds(name: str = "cloverleaf") -> float:
    """Wall time of the rods stage, the stage table run in memory (:func:`pipeline.dag.compute`)."""
    from pipeline import dag
    from pipeline.loader import load_knot

    spec = load_knot(name, Path(__file__).resolve().parent.parent / "knots")
    seconds = {}
    dag.compute(spec, "rods", progress=lambda _, run: seconds.__setitem__(run.stage, run.seconds))
    return seconds["rods"]


def main() -> bool:
    ok = True
    for n_discs, n_steps in ((20, 60), (50, 150), (200, 500)):
        ms, path, pts = bench(n_discs, n_steps)
        touched = len({c.disc for c in path.contacts})
        print(f"{n_discs:4d} discs, {len(pts):4d}-vertex walk: {ms:8.2f} ms/solve  "
              f"({len(path.contacts)} contacts on {touched} discs, length {path.length:.1f} mm)")
        if n_discs == 200:
            ok &= ms < TARGET_MS_200
            print(f"     target < {TARGET_MS_200:.0f} ms: {'PASS' if ms < TARGET_MS_200 else 'FAIL'}")
    seconds = rods_stage_seconds()
    ok &= seconds < TARGET_RODS_S
    print(f"cloverleaf rods stage: {seconds:.2f} s (target < {TARGET_RODS_S:.0f} s: "
          f"{'PASS' if seconds < TARGET_RODS_S else 'FAIL'})")
    return ok


if __name__ == "__main__":
    if __package__ in (None, ""):  # run as a script: make the repo importable
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    OK = main()
