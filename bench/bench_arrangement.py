"""Arrangement and verify timings (``make bench``): the largest library fixtures, the
stage table run in memory (:func:`pipeline.dag.compute`), each stage's CPU time. The
verify stage is all of it: the arrangement's checks (timed on their own too, as
"arrangement checks"), then the drive's, the coupon's and the plates'. (Were a
candidate turned down, the times would be its successor's.)

Targets: the shoelace's six-piece fixture (12 tiles) is built in under 15 s and
verified in under 30 s; the overhand's four pieces in under 1 s and 5 s. Issue #11's
own target is also printed: the shoelace's arrangement plus its arrangement checks
≤ 10 s of CPU (its verify had only those when the issue was written).
"""

from __future__ import annotations

import time
from pathlib import Path

import pipeline.verify.stage as verify_stage
from pipeline import dag
from pipeline.loader import load_knot

KNOTS = Path(__file__).resolve().parent.parent / "knots"
TARGETS = {"overhand": (1.0, 5.0), "shoelace": (15.0, 30.0)}


ISSUE_TARGET_S = 10.0  # the shoelace: arrangement + the arrangement's checks, CPU


def main() -> bool:
    ok = True
    inner = []  # CPU seconds of each call of verify with plates=False: the arrangement's checks
    plain = verify_stage.verify

    def timed(*args, **kw):
        start = time.process_time()
        try:
            return plain(*args, **kw)
        finally:
            if not kw.get("plates", True) and kw.get("drive") is None:
                inner.append(time.process_time() - start)

    verify_stage.verify = timed
    try:
        for name, (t_arr, t_ver) in TARGETS.items():
            spec = load_knot(name, KNOTS)
            cpu, last = {}, [time.process_time()]

            def progress(_, run, cpu=cpu, last=last):
                now = time.process_time()
                cpu[run.stage] = now - last[0]
                last[0] = now

            inner.clear()
            values = dag.compute(spec, "verify", keep=("arrangement",), progress=progress)
            arr, report = values["arrangement"], values["verify"]
            a, v, checks = cpu["arrangement"], cpu["verify"], sum(inner)
            good = a < t_arr and v < t_ver
            ok &= good
            print(f"{name}: {arr.variant}, {len(arr.parts)} parts: arrangement {a:.2f} s CPU (target < {t_arr:g}), "
                  f"verify {v:.2f} s, {len(report.checks)} checks (target < {t_ver:g}), of which the "
                  f"arrangement checks {checks:.2f} s: {'PASS' if good else 'FAIL'}")
            if name == "shoelace":
                both = a + checks
                print(f"shoelace: arrangement + arrangement checks {both:.2f} s CPU (issue #11: <= "
                      f"{ISSUE_TARGET_S:g} s): {'PASS' if both <= ISSUE_TARGET_S else 'FAIL'}")
    finally:
        verify_stage.verify = plain
    return ok


OK = main() if __name__ == "__main__" else None
