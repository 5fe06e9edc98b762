"""Capture every verify call of a build (inputs and result) to /tmp/vfy, for the
equality harness of bench/bench_verify.py (a development aid, not a test)."""
from __future__ import annotations

import pickle
import sys
import time
from pathlib import Path

import pipeline.verify.stage as V
from pipeline.runner import Workspace, build_knot

OUT = Path(sys.argv[2] if len(sys.argv) > 2 else "/tmp/vfy")
OUT.mkdir(exist_ok=True)
name = sys.argv[1]
orig = V.verify
calls = []


def capture(*args, **kw):
    t = time.process_time()
    try:
        res, err = orig(*args, **kw), None
    except Exception as exc:  # noqa: BLE001
        res, err = None, exc
    dt = time.process_time() - t
    i = len(calls)
    calls.append(dt)
    with open(OUT / f"{name}-{i}.pkl", "wb") as f:
        pickle.dump({"args": args, "kwargs": kw, "result": res, "error": repr(err) if err else None, "cpu": dt}, f)
    state = (f"error: {err!r}" if err else f"rejected: {res.what}" if type(res).__name__ == "Rejected" else "ok")
    print(f"[capture] {name} verify call {i}: {dt:.2f} s cpu, {state}", file=sys.stderr, flush=True)
    if err:
        raise err
    return res


V.verify = capture
import os
build_knot(name, Workspace(".", None, os.environ.get("BUILD_DIR")))
