"""manifold3d's thread pool (:mod:`pipeline.geom.manifold_pool`): started with one thread,
the process still free to run on every CPU, and the booleans' answers the same bytes as
with the pool of every CPU."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Run in a fresh process (the pool is sized once per process): the threads before and
# after a boolean big enough to run in parallel, the CPUs the process may use, and the
# sha256 of the canonical arrays of a few booleans on grid inputs.
PROBE = """
import hashlib, json, os
import numpy as np
from pipeline.geom import solid as so

def threads():
    with open("/proc/self/status") as f:
        return int(next(line for line in f if line.startswith("Threads:")).split()[1])

before = threads()
from pipeline.geom.manifold_pool import manifold3d_module
m = manifold3d_module()
rods = [so.hull(so.cylinder_points((7.0 * i, 3.0 * (i % 3)), 2.5, 0.0, 12.0, segments=64)) for i in range(12)]
block = so.box(-5.0, -5.0, 2.0, 85.0, 12.0, 9.0)
holes = block - so.union(rods)
ball = m.Manifold.sphere(6.0, 160).translate((40.0, 3.0, 5.0))
digest = hashlib.sha256()
for solid in (holes, holes ^ ball, so.union([holes, ball])):
    v, t = so.arrays(solid)
    digest.update(np.ascontiguousarray(v).tobytes())
    digest.update(np.ascontiguousarray(t).tobytes())
print(json.dumps({"before": before, "after": threads(), "cpus": sorted(os.sched_getaffinity(0)),
                  "sha256": digest.hexdigest()}))
"""

pytestmark = pytest.mark.skipif(not (hasattr(os, "sched_getaffinity") and Path("/proc/self/status").exists()
                                     and len(os.sched_getaffinity(0)) > 1),
                                reason="needs Linux and more than one CPU")


def _probe(parallel: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "KNOTFIX_PARALLEL_BOOLEANS"}
    if parallel:
        env["KNOTFIX_PARALLEL_BOOLEANS"] = "1"
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, cwd=REPO, env=env,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_one_thread_pool_same_bytes_every_cpu_kept():
    serial, parallel = _probe(False), _probe(True)
    # one thread: the booleans start no worker threads; the control shows they would
    assert serial["after"] == serial["before"]
    assert parallel["after"] > parallel["before"]
    # the affinity narrowed to start the pool is put back
    assert serial["cpus"] == parallel["cpus"] == sorted(os.sched_getaffinity(0))
    # the same answers to the bit
    assert serial["sha256"] == parallel["sha256"]
