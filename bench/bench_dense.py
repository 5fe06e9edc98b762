"""Dense traces: ``knotfix check`` on the overhand resampled to 20,235 points (an SVG
import, points 0.014 mm apart) must take at most twice the plain overhand's check.

Before simplification (issue #12) it took 40–71 s and was then refused.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from pipeline.geom.polyline import polyline_length, resample  # noqa: E402

POINTS = 20235
TARGET_RATIO = 2.0


def dense_overhand(folder: Path) -> None:
    """Write knots/overhand-dense.yaml: the overhand resampled to POINTS points, 0.01 px."""
    text = (REPO / "knots" / "overhand.yaml").read_text()
    pts = np.array(yaml.safe_load(text)["strands"][0]["points"], dtype=float)
    spacing = polyline_length(pts) / POINTS
    while len(resample(pts, spacing)) < POINTS:
        spacing *= 0.999
    dense = resample(pts, spacing)
    head, rest = text.split("    points: [", 1)
    tail = rest.split("]]\n", 1)[1]
    body = ", ".join(f"[{x:.2f}, {y:.2f}]" for x, y in dense)
    (folder / "overhand-dense.yaml").write_text(head.replace("name: overhand", "name: overhand-dense")
                                                + f"    points: [{body}]\n" + tail)


def check_seconds(knots: Path, name: str, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "pipeline", "--knots-dir", str(knots), "check", name],
                              cwd=REPO, capture_output=True, text=True)
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"check {name} failed:\n{done.stderr}")
    return statistics.median(times)


def main(repeats: int = 3) -> bool:
    with tempfile.TemporaryDirectory() as tmp:
        knots = Path(tmp)
        for name in ("defaults.yaml", "overhand.yaml"):
            (knots / name).write_bytes((REPO / "knots" / name).read_bytes())
        dense_overhand(knots)
        plain = check_seconds(knots, "overhand", repeats)
        dense = check_seconds(knots, "overhand-dense", repeats)
    ok = dense <= TARGET_RATIO * plain
    print(f"check, overhand: {plain:.2f} s; resampled to {POINTS} points: {dense:.2f} s "
          f"({dense / plain:.2f}×, target ≤ {TARGET_RATIO:g}×): {'PASS' if ok else 'FAIL'}")
    return ok


if __name__ == "__main__":
    OK = main()
