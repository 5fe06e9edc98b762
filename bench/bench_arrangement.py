"""Arrangement and verify timings (``make bench``): the largest library fixtures.

Targets: the shoelace's six-piece fixture (12 tiles) is built in under 15 s and
verified in under 30 s; the overhand's four pieces in under 1 s and 5 s.
"""

from __future__ import annotations

import time
from pathlib import Path

from pipeline.arrangement.stage import arrangement
from pipeline.diagram import diagram
from pipeline.layout.stage import layout
from pipeline.loader import load_knot
from pipeline.rods import rods
from pipeline.export import encoded_parts
from pipeline.verify.stage import verify

KNOTS = Path(__file__).resolve().parent.parent / "knots"
TARGETS = {"overhand": (1.0, 5.0), "shoelace": (15.0, 30.0)}


def main() -> bool:
    ok = True
    for name, (t_arr, t_ver) in TARGETS.items():
        spec = load_knot(name, KNOTS)
        d = diagram(spec.drawing(), spec.tolerance)
        r = rods(d, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
        lay = layout(d, r, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
        start = time.perf_counter()
        arr = arrangement(d, lay, spec.drawing(), spec.material, spec.fixture, spec.tolerance, spec.printer)
        a = time.perf_counter() - start
        start = time.perf_counter()
        report = verify(arr, encoded_parts(arr), d, spec.material, spec.tolerance, spec.printer, plates=False)
        v = time.perf_counter() - start
        good = a < t_arr and v < t_ver
        ok &= good
        print(f"{name}: {arr.variant}, {len(arr.parts)} parts: arrangement {a:.2f} s (target < {t_arr:g}), "
              f"verify {v:.2f} s, {len(report.checks)} checks (target < {t_ver:g}): {'PASS' if good else 'FAIL'}")
    return ok


OK = main() if __name__ == "__main__" else None
