"""Run the stage table for knots: cache look-ups, progress, atomic publishing.

This is where the pipeline's I/O lives (with the loader and the CLI): stages stay
pure. One build of one knot:

1. load the knot file (PyYAML only) and split it into root artifacts;
2. walk the stage table; a stage whose key is in the cache is *not loaded* unless a
   later stage that misses needs it or it turned its candidate down (a small Rejected),
   so a fully cached build imports no heavy library;
3. publish ``build/<name>/`` atomically (:mod:`pipeline.publishing`): a failed build
   leaves the old folder as it was, and a cached build republishes only when the folder
   differs from its record.

A fully cached build does not even load the knot file: :mod:`pipeline.knotmemo`
remembers what its roots hash to, checked against the file's bytes on every build.

Several knots build in parallel through an :class:`Executor` (in-process or a
process pool); stages are pure and their inputs picklable, so a distributed
executor can slot in later.
"""

from __future__ import annotations

import fcntl
import json
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from pipeline import dag, fsutil, knotmemo, publishing
from pipeline.errors import KnotError


# Plain classes, not dataclasses: importing dataclasses (and inspect) was a tenth of a fully cached build.
class StageRun:
    """How one stage of a build went: ``stage`` name, wall ``seconds``, ``cached``."""

    __slots__ = ("stage", "seconds", "cached")

    def __init__(self, stage: str, seconds: float, cached: bool):
        self.stage, self.seconds, self.cached = stage, seconds, cached

    def __repr__(self) -> str:
        return f"StageRun(stage={self.stage!r}, seconds={self.seconds!r}, cached={self.cached!r})"

    def __eq__(self, other):
        return isinstance(other, StageRun) and (self.stage, self.seconds, self.cached) == (
            other.stage, other.seconds, other.cached)

    __hash__ = None


class BuildResult:
    """One knot's build: its ``runs`` (StageRun per stage), whether it ``published``,
    the artifacts asked for in ``values``, every stage's cache key in ``cache_keys`` and the
    root fingerprints of the run that finished in ``roots``; ``rejection``: the
    :class:`~pipeline.artifacts.Rejected` a run stopped at, if any."""

    def __init__(self, name: str, out_dir: Path, runs=None, published: bool = False, values=None, cache_keys=None,
                 roots=None):
        self.name, self.out_dir, self.published = name, out_dir, published
        self.runs = [] if runs is None else runs
        self.values = {} if values is None else values
        self.cache_keys = {} if cache_keys is None else cache_keys  # stage → cache key
        self.roots = {} if roots is None else roots  # root → fingerprint
        self.rejection = None  # the Rejected that stopped this run (run_stages runs again)

    def __repr__(self) -> str:
        return f"BuildResult(name={self.name!r}, out_dir={self.out_dir!r}, published={self.published!r})"


class Workspace:
    """Where a build reads knots and writes outputs (``knots/`` and ``build/`` by default)."""

    def __init__(self, root: Path | str = ".", knots_dir=None, build_dir=None):
        self.root = Path(root)
        self.knots_dir = Path(knots_dir) if knots_dir else self.root / "knots"
        self.build_dir = Path(build_dir) if build_dir else self.root / "build"
        self.cache = dag.Cache(self.build_dir / ".cache")

    def out_dir(self, name: str) -> Path:
        return self.build_dir / name

    def versions(self) -> tuple:
        """(code versions, library versions) the cache keys hash (:mod:`pipeline.dag`)."""
        return dag.CodeVersions(store=self.cache.root / "code"), dag.library_versions()


class MemoryCache:
    """What :func:`compute` keeps its results in: a :class:`pipeline.dag.Cache` of one
    computation, in memory. A result's fingerprint is its stage and key (unique within
    the computation), so nothing is pickled, hashed, read or written."""

    def __init__(self):
        self._entries: dict = {}

    def meta(self, stage: str, key: str) -> dict | None:
        entry = self._entries.get((stage, key))
        return None if entry is None else entry[0]

    def load(self, stage: str, key: str):
        if (stage, key) not in self._entries:
            raise KeyError(key)
        return self._entries[(stage, key)][1]

    def store(self, stage: str, key: str, value, rejected: bool = False) -> str:
        meta = {"fingerprint": f"{stage}:{key}", "rejected": rejected}
        self._entries[(stage, key)] = (meta, value)
        return meta["fingerprint"]


class MemoryWorkspace:
    """A workspace with a :class:`MemoryCache`: :func:`compute` reads and writes no file."""

    def __init__(self):
        self.cache = MemoryCache()

    def out_dir(self, name: str) -> Path:
        return Path("build") / name

    def versions(self) -> tuple:
        """No code or library versions: a computation that outlives no process keys by its inputs."""
        from types import SimpleNamespace

        return SimpleNamespace(version=lambda module: ""), {}


def compute(spec, target: str, keep=(), progress=None) -> dict:
    """Run the stage table in memory for a loaded knot up to artifact ``target``, as a
    build runs it but through no cache: ``{artifact: value}`` for ``target`` and ``keep``.
    For ``knotfix check``, the tests and the bench: none of them wires stages by hand.
    Like :func:`run_stages`, it passes the candidates turned down *up to* ``target`` (one
    verify would turn down can be returned for ``arrangement`` or ``drive``)."""
    return run_stages(spec, MemoryWorkspace(), target, progress=progress, keep=keep).values


def stderr_progress(name: str, run: StageRun) -> None:
    state = "cached" if run.cached else f"{run.seconds:7.3f} s"
    print(f"[{name}] {run.stage:<12} {state}", file=sys.stderr, flush=True)


@contextmanager
def knot_lock(ws: Workspace, name: str):
    """Exclusive per-knot lock (flock): builds of one knot run one after the other."""
    lock_dir = ws.build_dir / ".locks"
    fsutil.makedirs(lock_dir)
    fsutil.fault("lock", lock_dir / f"{name}.lock")
    with open(lock_dir / f"{name}.lock", "a+") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def roots_of(spec, rejected=()) -> dict:
    """Root artifacts of a loaded knot (see :data:`pipeline.dag.ROOTS`)."""
    from pipeline.candidates import candidates

    return {"knot": spec.drawing(), "material": spec.material, "fixture": spec.fixture,
            "printer": spec.printer, "tolerance": spec.tolerance, "printing": spec.printing,
            "candidates": candidates(spec.fixture, spec.material), "rejected": tuple(rejected)}


def run_stages(spec, ws: Workspace, target: str, *, force=False, progress=None, keep=(),
               load_target=True) -> BuildResult:
    """Compute artifact ``target`` for a loaded knot through the cache.

    The candidates (:mod:`pipeline.candidates`) are data: a stage that turns its
    candidate down returns a :class:`~pipeline.artifacts.Rejected` (cached like any
    result), the run stops there, and the stages run again with it added to the
    ``rejected`` root, so the layout plans the next candidate. Each candidate keeps its
    own cache keys (DESIGN §2); at most one run per candidate and one more, in which,
    when none is left, the layout's error lists why each was turned down.

    Parameters
    ----------
    keep : iterable of str
        Artifacts to return loaded in ``BuildResult.values`` (e.g. for ``knotfix show``).
    load_target : bool
        Whether ``target`` itself is returned loaded (a cached one is read only if so).
    """
    rejected = ()
    keep = set(keep) | ({target} if load_target else set())
    for _ in range(len(roots_of(spec)["candidates"]) + 1):
        result = _run_once(spec, ws, target, rejected, force=force, progress=progress, keep=keep)
        if result.rejection is None:
            return result
        rejected = rejected + (result.rejection.row,)
        if progress:
            r = result.rejection
            print(f"[{spec.name}] candidate {r.variant} {r.channel_mm:g} mm turned down: {r.what}; trying the next",
                  file=sys.stderr, flush=True)
    raise RuntimeError(f"{spec.name}: the layout planned a candidate after all were turned down")


def _run_once(spec, ws: Workspace, target: str, rejected, *, force=False, progress=None, keep=()) -> BuildResult:
    """One run of the stages ``target`` needs, for the candidate the layout plans; stops
    at a stage whose result is a Rejected (``BuildResult.rejection``)."""
    code, libs = ws.versions()
    roots = roots_of(spec, rejected)
    fingerprints = {name: dag.root_fingerprint(value) for name, value in roots.items()}
    values = dict(roots)
    keys: dict = {}
    result = BuildResult(spec.name, ws.out_dir(spec.name))
    stages = dag.upstream(target)
    needed = set(keep)
    result.roots = {name: fingerprints[name] for name in roots}

    def value_of(name):
        if name not in values:
            stage = dag.STAGE_BY_NAME[name]
            try:
                values[name] = ws.cache.load(stage.name, keys[name])
            except KeyError:  # vanished or corrupt since the look-up: recompute and repair
                values[name] = compute(stage)
                ws.cache.store(stage.name, keys[name], values[name], rejected=_is_rejection(values[name]))
        return values[name]

    def compute(stage):
        kwargs = {name: value_of(name) for name in stage.inputs}
        try:
            return stage.load()(**kwargs)
        except KnotError as exc:
            raise _locate(exc, spec) from None

    for stage in stages:
        keys[stage.name] = dag.stage_key(stage, fingerprints, code, libs)
        start = time.perf_counter()
        meta = None if force else ws.cache.meta(stage.name, keys[stage.name])
        if meta is not None:
            fingerprints[stage.name] = meta["fingerprint"]
            run = StageRun(stage.name, time.perf_counter() - start, True)
            turned_down = meta.get("rejected") is True
        else:
            value = compute(stage)
            values[stage.name] = value
            turned_down = _is_rejection(value)
            fingerprints[stage.name] = ws.cache.store(stage.name, keys[stage.name], value, rejected=turned_down)
            run = StageRun(stage.name, time.perf_counter() - start, False)
        result.runs.append(run)
        if progress:
            progress(spec.name, run)
        if turned_down and _is_rejection(value_of(stage.name)):  # a repaired entry may no longer be one
            result.rejection = values[stage.name]
            result.cache_keys = dict(keys)
            return result
    for name in needed:
        result.values[name] = value_of(name) if name not in dag.ROOTS else values[name]
    if target in values and target not in dag.ROOTS:  # computed here: returned without a cache read
        result.values[target] = values[target]
    result.cache_keys = dict(keys)
    return result


def _is_rejection(value) -> bool:
    """Whether a stage's result turns its candidate down (:class:`~pipeline.artifacts.Rejected`)."""
    return type(value).__name__ == "Rejected" and type(value).__module__ == "pipeline.artifacts"


def _locate(exc: KnotError, spec) -> KnotError:
    """Fill in the file and line of an error a stage raised with a key path."""
    import re

    line = exc.line
    if line is None and exc.where:
        path = [m.group(1) or int(m.group(2)) for m in re.finditer(r"([A-Za-z_]+)|\[(\d+)\]", exc.where)]
        line = spec.line_of(path)
    return exc.located(spec.file, line)


def build_knot(name: str, ws: Workspace, *, force=False, progress=stderr_progress) -> BuildResult:
    """Build ``knots/<name>.yaml`` into ``build/<name>/`` (see the module docstring)."""
    if not force:
        result = _remembered_build(name, ws, progress)
        if result is not None:
            return result
    from pipeline.loader import load_knot  # not before: a remembered build does not load the knot

    sources: list = []
    spec = load_knot(name, ws.knots_dir, sources)
    fsutil.makedirs(ws.build_dir)
    with knot_lock(ws, spec.name):
        fsutil.recover(ws.out_dir(spec.name), ws.build_dir / ".staging", spec.name, ws.cache.note)
        publishing.clean_staging(ws, spec.name)
        result = run_stages(spec, ws, "files", force=force, progress=progress, load_target=False)
        if result.roots.get("rejected") == dag.root_fingerprint(()) and spec.name == name:
            code, libs = dag.CodeVersions(store=ws.cache.root / "code"), dag.library_versions()
            knotmemo.remember(ws.cache.root, name, ws.knots_dir, sources, _memo_version(code, libs), result.roots)
        files_key = result.cache_keys["files"]
        if force or not publishing.is_published(ws, spec.name, files_key):
            files = result.values.get("files")
            if files is None:
                files = ws.cache.load("files", files_key)
            publishing.publish(ws, spec.name, files, files_key)
            result.published = True
    return result


def _memo_version(code, libs) -> str:
    """What a knot memo depends on besides its sources: the code that loads a knot and
    fingerprints its roots (the loader's and this module's, with what they import), the
    library versions and Python's."""
    return dag.sha256(json.dumps([code.version("pipeline.loader"), code.version("pipeline.runner"), libs,
                                  sys.version], sort_keys=True).encode())


def _is_plain_name(name: str) -> bool:
    return bool(name) and all(c in "abcdefghijklmnopqrstuvwxyz0123456789-" for c in name)


def _remembered_build(name: str, ws: Workspace, progress) -> BuildResult | None:
    """A build of a knot whose memo holds (:mod:`pipeline.knotmemo`) and whose every stage
    is cached, without loading the knot file: the stages' keys come from the remembered
    root fingerprints, and build/<name>/ is published again only when it differs from
    its record. None when any of that fails (the caller then builds as always)."""
    if not _is_plain_name(name) or not knotmemo.memo_path(ws.cache.root, name).is_file():
        return None
    with knot_lock(ws, name):
        fsutil.recover(ws.out_dir(name), ws.build_dir / ".staging", name, ws.cache.note)
        publishing.clean_staging(ws, name)
        code, libs = dag.CodeVersions(store=ws.cache.root / "code"), dag.library_versions()
        quiet = dag.Cache(ws.cache.root, note=None)  # a bad entry is noted once, by the build that repairs it
        roots = knotmemo.recall(ws.cache.root, name, ws.knots_dir, _memo_version(code, libs))
        if roots is None or set(roots) != set(dag.ROOTS):
            return None
        fingerprints, result = dict(roots), BuildResult(name, ws.out_dir(name), roots=dict(roots))
        for stage in dag.upstream("files"):
            start = time.perf_counter()
            result.cache_keys[stage.name] = dag.stage_key(stage, fingerprints, code, libs)
            meta = quiet.meta(stage.name, result.cache_keys[stage.name])
            if meta is None or meta.get("rejected"):  # a turned-down candidate: the candidate loop decides
                return None
            fingerprints[stage.name] = meta["fingerprint"]
            result.runs.append(StageRun(stage.name, time.perf_counter() - start, True))
        files_key = result.cache_keys["files"]
        if not publishing.is_published(ws, name, files_key):
            try:
                files = quiet.load("files", files_key)
            except KeyError:
                return None
            publishing.publish(ws, name, files, files_key)
            result.published = True
    if progress:
        for run in result.runs:
            progress(name, run)
    return result


# --------------------------------------------------------------------- executors


class InProcessExecutor:
    """Runs jobs one after another in this process."""

    def map(self, fn, items):
        return [fn(item) for item in items]


class ProcessPoolExecutor:
    """Runs jobs in ``jobs`` worker processes (stages are pure and picklable)."""

    def __init__(self, jobs: int):
        self.jobs = jobs

    def map(self, fn, items):
        import concurrent.futures as cf
        import multiprocessing as mp

        with cf.ProcessPoolExecutor(max_workers=self.jobs, mp_context=mp.get_context("spawn")) as pool:
            return list(pool.map(fn, items))


def executor_for(jobs: int):
    return ProcessPoolExecutor(jobs) if jobs > 1 else InProcessExecutor()


class BuildJob:
    """A picklable build request for an executor: returns (name, error text or None)."""

    def __init__(self, root: str, knots_dir: str, build_dir: str, force: bool = False):
        self.root, self.knots_dir, self.build_dir, self.force = root, knots_dir, build_dir, force

    def __call__(self, name: str):
        ws = Workspace(self.root, self.knots_dir, self.build_dir)
        try:
            build_knot(name, ws, force=self.force)
            return name, None
        except KnotError as exc:
            return name, exc.render()
        except OSError as exc:  # the build folder: read-only, full, a file in the way (not the knot's fault)
            return name, fsutil.environment_error(exc).render()
        except Exception as exc:  # a bug, not bad input: say so, and keep the other knots' results
            import traceback

            where = traceback.extract_tb(exc.__traceback__)[-1]
            return name, (f"internal error while building {name}: {type(exc).__name__}: {exc} "
                          f"(at {where.filename}:{where.lineno}; please report this knot file)")
