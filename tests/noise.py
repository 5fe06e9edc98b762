"""Last-bit noise for the same-bytes tests (DESIGN §5 "Output is deterministic").

numpy picks SIMD kernels for its transcendental functions at run time, glibc picks
FMA variants of ``sin``, ``exp``, … and OpenBLAS picks a kernel per CPU, so the
last bit of many float64 results depends on the machine. This module imitates a
different machine on this one: :func:`install` wraps numpy's and ``math``'s
functions so that a seeded random share of their float64 results moves one unit
in the last place (``np.nextafter`` up or down). It must run before ``pipeline``
is imported, since modules bind ``from math import …`` names at import.

Run as a script it builds knots into a private folder with the noise on::

    python tests/noise.py --seed 1 --build-dir /tmp/b figure-eight
    python tests/noise.py --seed 1 --dump /tmp/noisy.pkl figure-eight   # artifacts, for delta()

and :func:`delta` compares two artifact dumps float by float: the largest change
of any value, per stage and per field — the δ that the snapping grid must dwarf.
"""

from __future__ import annotations

import math
import sys

NUMPY_FUNCS = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "exp", "log", "log1p", "expm1",
               "hypot", "sqrt", "power", "sinh", "cosh", "tanh", "cbrt", "degrees", "radians", "deg2rad",
               "rad2deg")
MATH_FUNCS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "log10", "log1p", "expm1",
              "hypot", "sqrt", "pow", "sinh", "cosh", "tanh", "dist", "degrees", "radians")
SHARE = 0.3


def install(seed: int, share: float = SHARE) -> None:
    """Wrap numpy's and math's functions (names above) with seeded one-ulp noise."""
    import random

    import numpy as np

    rng = np.random.default_rng(seed)
    prng = random.Random(seed)

    def nudge_array(r):
        if isinstance(r, np.ndarray) and r.dtype == np.float64 and r.size:
            mask = rng.random(r.shape) < share
            if mask.any():
                up = rng.random(r.shape) < 0.5
                r = r.copy()
                r[mask & up] = np.nextafter(r[mask & up], np.inf)
                r[mask & ~up] = np.nextafter(r[mask & ~up], -np.inf)
            return r
        if isinstance(r, np.float64) or (isinstance(r, float) and not isinstance(r, bool)):
            if rng.random() < share:
                return type(r)(np.nextafter(r, np.inf if rng.random() < 0.5 else -np.inf))
        return r

    def wrap_np(f):
        def noisy(*args, **kwargs):
            out = f(*args, **kwargs)
            if isinstance(out, tuple):
                return tuple(nudge_array(o) for o in out)
            return nudge_array(out)

        noisy.__name__ = getattr(f, "__name__", "noisy")
        noisy.__wrapped__ = f
        return noisy

    def wrap_math(f):
        def noisy(*args):
            out = f(*args)
            if isinstance(out, float) and math.isfinite(out) and prng.random() < share:
                return math.nextafter(out, math.inf if prng.random() < 0.5 else -math.inf)
            return out

        noisy.__name__ = f.__name__
        return noisy

    for name in NUMPY_FUNCS:
        if hasattr(np, name):
            setattr(np, name, wrap_np(getattr(np, name)))
    for name in MATH_FUNCS:
        if hasattr(math, name):
            setattr(math, name, wrap_math(getattr(math, name)))


# ----------------------------------------------------------------- comparison


def _walk(a, b, path, out, stage):
    import numpy as np

    if hasattr(a, "__dataclass_fields__") and type(a) is type(b):
        for name in a.__dataclass_fields__:
            _walk(getattr(a, name), getattr(b, name), f"{path}.{name}", out, stage)
        return
    if isinstance(a, dict) and isinstance(b, dict):
        if sorted(map(str, a)) != sorted(map(str, b)):
            out["discrete"].append((stage, path, "keys differ"))
            return
        for k in a:
            _walk(a[k], b[k], f"{path}[{k!r}]", out, stage)
        return
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            out["discrete"].append((stage, path, f"lengths {len(a)} != {len(b)}"))
            return
        for i, (x, y) in enumerate(zip(a, b)):
            _walk(x, y, f"{path}[{i}]", out, stage)
        return
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        if x.shape != y.shape:
            out["discrete"].append((stage, path, f"shapes {x.shape} != {y.shape}"))
            return
        if x.dtype.kind == "f" or y.dtype.kind == "f":
            d = np.abs(x.astype(np.float64) - y.astype(np.float64))
            scale = np.maximum(np.abs(x.astype(np.float64)), 1.0)
            _note(out, stage, path, float(np.nanmax(d)) if d.size else 0.0,
                  float(np.nanmax(d / scale)) if d.size else 0.0, x.size)
        elif not np.array_equal(x, y):
            out["discrete"].append((stage, path, "integer array differs"))
        return
    if isinstance(a, float) or isinstance(b, float):
        try:
            d = abs(float(a) - float(b))
        except (TypeError, ValueError):
            out["discrete"].append((stage, path, f"{a!r} != {b!r}"))
            return
        _note(out, stage, path, d, d / max(abs(float(a)), 1.0), 1)
        return
    if a != b:
        out["discrete"].append((stage, path, f"{str(a)[:60]} != {str(b)[:60]}"))


def _note(out, stage, path, d, rel, n):
    out["values"] += n
    if d > out["per_stage"].get(stage, (0.0, ""))[0]:
        out["per_stage"][stage] = (d, path)
    if d > 0:
        out["changed"].append((d, rel, stage, path))


def delta(clean: dict, noisy: dict) -> dict:
    """Compare two ``{artifact: value}`` dumps: the largest absolute change per stage
    (with its field), every changed field, discrete differences, and the value count."""
    out = {"per_stage": {}, "changed": [], "discrete": [], "values": 0}
    for stage in clean:
        if stage in noisy:
            _walk(clean[stage], noisy[stage], stage, out, stage)
    out["changed"].sort(reverse=True)
    return out


def main(argv=None) -> int:
    import argparse
    import pickle

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="+")
    p.add_argument("--seed", type=int, default=0, help="0: no noise")
    p.add_argument("--build-dir", default=None)
    p.add_argument("--knots-dir", default=None)
    p.add_argument("--dump", default=None, help="pickle every stage's artifact to this file (one knot)")
    p.add_argument("--compare", nargs=2, metavar=("CLEAN", "NOISY"), help="print δ between two dumps, then exit")
    args = p.parse_args(argv)
    if args.compare:
        with open(args.compare[0], "rb") as fa, open(args.compare[1], "rb") as fb:
            report = delta(pickle.load(fa), pickle.load(fb))
        print(f"{report['values']} float values compared")
        for stage, (d, where) in report["per_stage"].items():
            print(f"  {stage:<12} δ = {d:.3e} mm  ({where})")
        print(f"  discrete differences: {len(report['discrete'])}")
        for stage, where, what in report["discrete"][:20]:
            print(f"    {where}: {what[:100]}")
        return 0
    if args.seed:
        install(args.seed)
    from pathlib import Path

    from pipeline.runner import Workspace, build_knot, run_stages

    repo = Path(__file__).resolve().parent.parent
    ws = Workspace(repo, args.knots_dir or repo / "knots", args.build_dir or repo / "build" / "noise")
    if args.dump:
        from pipeline import dag
        from pipeline.loader import load_knot

        spec = load_knot(args.names[0], ws.knots_dir)
        res = run_stages(spec, ws, "files", force=True, keep=[s.name for s in dag.STAGES])
        with open(args.dump, "wb") as fh:
            pickle.dump(res.values, fh)
        return 0
    for name in args.names:
        build_knot(name, ws, force=True, progress=None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
