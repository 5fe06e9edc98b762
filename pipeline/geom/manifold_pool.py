"""manifold3d, imported in one place so that its thread pool is sized before its first
boolean: one thread (:func:`_one_thread_pool`). Every module that uses manifold3d gets
it from :func:`manifold3d_module` (:mod:`pipeline.geom.solid` does)."""

from __future__ import annotations

_POOL_SIZED = False


def manifold3d_module():
    """manifold3d, its thread pool sized on the first call (:func:`_one_thread_pool`)."""
    import manifold3d

    global _POOL_SIZED
    if not _POOL_SIZED:
        _POOL_SIZED = True
        _one_thread_pool(manifold3d)
    return manifold3d


def _one_thread_pool(manifold3d) -> None:
    """Start manifold3d's thread pool (oneTBB, linked in) with one thread, unless
    ``KNOTFIX_PARALLEL_BOOLEANS=1``.

    Measured on the 2-core machine (issue #11, whose targets are CPU time): the
    shoelace's verify took 23.2 s of CPU in 19.6 s with TBB's two threads and 19.7 s in
    20.0 s with one, and the cloverleaf's cold build (``make bench``, alternating runs)
    8.8 and 9.7 s of CPU against 10.3 and 11.7 s: the pool's idle spinning costs about
    15 % more CPU, for a wall time within this VM's noise (whole shoelace builds: 37.7
    and 41.6 s against 37.2 and 32.7 s). Under ``make test``'s two workers it makes no
    difference (the golden and same-bytes tests: 3:01 against 3:02). The answers do not
    depend on it: a boolean's output is the same bits either way
    (``tests/geom/test_manifold_pool.py``), and all 12 knots of the library build
    byte for byte as their goldens, which were written with two threads.

    oneTBB sizes its pool from the thread's CPU affinity when it first runs a parallel
    algorithm, so that first run happens here with the affinity narrowed to one CPU,
    and the affinity is put back at once: the process may still run on any CPU."""
    import os

    if os.environ.get("KNOTFIX_PARALLEL_BOOLEANS") == "1" or not hasattr(os, "sched_getaffinity"):
        return
    try:
        cpus = os.sched_getaffinity(0)
    except OSError:
        return
    if len(cpus) <= 1:
        return
    try:
        os.sched_setaffinity(0, {min(cpus)})
    except OSError:
        return
    try:
        # a boolean large enough for manifold3d to run it in parallel (its serial
        # threshold is 10⁴ elements), which starts the pool
        a = manifold3d.Manifold.sphere(1.0, 96)
        (a ^ a.translate((0.5, 0.0, 0.0))).volume()
    finally:
        os.sched_setaffinity(0, cpus)
