"""Arrangement and verify timings (``make bench``): the largest library fixtures, the
stage table run in memory (:func:`pipeline.dag.compute`), each stage's wall time. The
verify stage is all of it: the arrangement's checks, then the drive's, the coupon's and
the plates'. (Were a candidate turned down, the times would be its successor's.)

Targets: the shoelace's six-piece fixture (12 tiles) is built in under 15 s and
verified in under 30 s; the overhand's four pieces in under 1 s and 5 s.
"""

from __future__ import annotations

from pathlib import Path

from pipeline import dag
from pipeline.loader import load_knot

KNOTS = Path(__file__).resolve().parent.parent / "knots"
TARGETS = {"overhand": (1.0, 5.0), "shoelace": (15.0, 30.0)}


def main() -> bool:
    ok = True
    for name, (t_arr, t_ver) in TARGETS.items():
        spec = load_knot(name, KNOTS)
        seconds = {}
        values = dag.compute(spec, "verify", keep=("arrangement",),
                             progress=lambda _, run: seconds.__setitem__(run.stage, run.seconds))
        arr, report = values["arrangement"], values["verify"]
        a, v = seconds["arrangement"], seconds["verify"]
        good = a < t_arr and v < t_ver
        ok &= good
        print(f"{name}: {arr.variant}, {len(arr.parts)} parts: arrangement {a:.2f} s (target < {t_arr:g}), "
              f"verify {v:.2f} s, {len(report.checks)} checks (target < {t_ver:g}): {'PASS' if good else 'FAIL'}")
    return ok


OK = main() if __name__ == "__main__" else None
