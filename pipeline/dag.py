"""The stage table, cache keys and the content-addressed cache (DESIGN §2, §4).

The table :data:`STAGES` *is* the pipeline: each row names the artifact a stage
returns, the function that computes it (imported lazily, so a fully cached build
imports none of the heavy libraries), and the artifacts it takes. Root artifacts
come from the knot file: ``knot`` (drawing, codes, constraints) and one artifact
per parameter group (``material``, ``fixture``, ``printer``, ``tolerance``). The runner
adds ``candidates``, the fixture candidates in the order they are tried
(:mod:`pipeline.candidates`), and ``rejected``, those a later stage returned a
:class:`~pipeline.artifacts.Rejected` for, so each candidate runs layout, arrangement
and verify under its own keys (DESIGN §2).

A stage's key hashes: its name; its code version — the source of its module *and
of every pipeline module that module imports, transitively*, docstrings stripped
(so editing a helper re-runs the stages that use it); its inputs' fingerprints; and
the versions of the libraries results depend on. A result's fingerprint is the
sha256 of its pickled bytes, so a stage re-run that returns the same value leaves
every downstream key unchanged (early cut-off).

Entries are written atomically (temp file + rename; payload first, then the
``.meta`` file that commits it), so an interrupted or concurrent build never
leaves a half entry that looks whole; a payload whose hash disagrees with its
meta is treated as missing and rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections import namedtuple
from pathlib import Path

# ast, pickle and tempfile are imported where they are used: a fully cached build parses
# nothing, unpickles nothing and writes nothing, and their imports were a tenth of it.
# No dataclasses either (with the inspect module it pulls in, a tenth of such a build).

PICKLE_PROTOCOL = 5
CACHE_FORMAT = 1
PACKAGE_DIR = Path(__file__).resolve().parent
# Libraries whose versions can change a stage's result or bytes: those pipeline/ imports
# (networkx and trimesh are pinned for the tests' cross-checks, but no stage uses them).
KEY_LIBRARIES = ("numpy", "scipy", "shapely", "PyYAML", "Jinja2", "manifold3d", "reportlab")
ROOTS = ("knot", "material", "fixture", "printer", "tolerance", "printing", "candidates", "rejected")


class Stage(namedtuple("Stage", "name func inputs doc")):
    """One row of the stage table (immutable).

    Attributes
    ----------
    name : str
        The artifact the stage returns (also the ``knotfix show`` name).
    func : str
        ``"module:function"``; called with the inputs as keyword arguments.
    inputs : tuple of str
        Artifact names: roots or earlier stages.
    doc : str
        One line for ``knotfix --help`` and the README.
    """

    __slots__ = ()

    @property
    def module(self) -> str:
        return self.func.split(":")[0]

    def load(self):
        import importlib

        module, name = self.func.split(":")
        return getattr(importlib.import_module(module), name)


STAGES = (
    Stage("diagram", "pipeline.diagram:diagram", ("knot", "tolerance"),
          "crossings, cells, knot units and bridges of the traced drawing (thesis §3, §6.1)"),
    Stage("rods", "pipeline.rods:rods", ("diagram", "knot", "material", "fixture", "tolerance", "printer"),
          "a rod per cell, the minimal subset that keeps every cell, doubled rods (§4.3.3, Thm 3)"),
    Stage("curve", "pipeline.curve:curve", ("rods", "diagram", "material"),
          "the taut string among the rods: tangent segments and arcs, contacts, rope length (§4.2)"),
    Stage("layout", "pipeline.layout.stage:layout",
          ("diagram", "rods", "knot", "material", "fixture", "tolerance", "printer", "candidates", "rejected"),
          "loose and tight rods, occlusion removal, tracks, order, checked motion, pull schedule (§4.2, §4.4)"),
    Stage("arrangement", "pipeline.arrangement.stage:arrangement",
          ("diagram", "layout", "knot", "material", "fixture", "tolerance", "printer"),
          "3D string path and the four or six arrangement pieces, or the spool plan (§4.1, §4.2, §4.3.1)"),
    Stage("drive", "pipeline.drive.stage:drive",
          ("layout", "arrangement", "rods", "diagram", "material", "fixture", "tolerance", "printer", "candidates"),
          "the tightening hardware: base plate, sliders, one-motor linkage or cam, or passive sliders (§4.3.2–§4.3.4)"),
    Stage("export", "pipeline.export:export",
          ("knot", "diagram", "rods", "curve", "layout", "arrangement", "drive", "material", "printer", "fixture",
           "tolerance"),
          "the bytes of every output file but the manifest: STL parts, fit-test coupon, plates, string path, previews"),
    Stage("verify", "pipeline.verify.stage:verify",
          ("arrangement", "export", "drive", "diagram", "material", "tolerance", "printer"),
          "on the STL bytes read back: printable, assembled, string in the channel, pieces come apart (DESIGN §5)"),
    Stage("sheet", "pipeline.sheet.stage:sheet",
          ("knot", "material", "fixture", "printing", "printer", "tolerance", "diagram", "layout", "arrangement",
           "drive", "export", "verify"),
          "what a print shop reads: the PDF assembly sheet, the build README, parts, plates and hardware tables"),
    Stage("files", "pipeline.files:files",
          ("knot", "material", "diagram", "rods", "curve", "layout", "arrangement", "drive", "export", "verify",
           "sheet"),
          "every output file of build/<name>/ as bytes: the encoded files, the sheet's and the manifest"),
)
STAGE_BY_NAME = {s.name: s for s in STAGES}


def compute(spec, target: str, keep=(), progress=None) -> dict:
    """The table run in memory for a loaded knot up to ``target``: ``{artifact: value}``
    (:func:`pipeline.runner.compute`, which this names where the table is)."""
    from pipeline.runner import compute as run

    return run(spec, target, keep=keep, progress=progress)


def upstream(name: str) -> list:
    """Stages needed for artifact ``name``, in table order (which is topological)."""
    need, order = {name}, []
    for stage in reversed(STAGES):
        if stage.name in need:
            order.append(stage)
            need.update(i for i in stage.inputs if i not in ROOTS)
    return list(reversed(order))


# ------------------------------------------------------------------ fingerprints


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def canonical_json(value) -> bytes:
    from pipeline.artifacts import to_jsonable

    return json.dumps(to_jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def root_fingerprint(value) -> str:
    """Fingerprint of a root artifact: hash of its canonical JSON (no pickle quirks)."""
    return sha256(canonical_json(value))


def library_versions() -> dict:
    out = {"python": f"{sys.version_info.major}.{sys.version_info.minor}"}
    listings: dict = {}
    for lib in KEY_LIBRARIES:
        found = _dist_info_version(lib, listings)
        out[lib] = found if found is not None else _metadata_version(lib)
    return out


def _metadata_version(lib: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(lib)
    except PackageNotFoundError:
        return "absent"


def _normalized(name: str) -> str:
    """``importlib.metadata``'s name normalisation (PEP 503, dashes as underscores)."""
    import re

    return re.sub(r"[-_.]+", "-", name).lower().replace("-", "_")


def _dist_info_version(lib: str, listings: dict | None = None) -> str | None:
    """``importlib.metadata.version(lib)`` without importing ``importlib.metadata`` (its import
    and search are a third of a fully cached build), or None where this short cut cannot be
    sure to agree: it follows the same search (the first ``sys.path`` entry holding a
    matching ``.dist-info`` or ``.egg-info``) only in the plain case — one ``.dist-info``
    there with a METADATA file whose Version header is on one line — and leaves the rest
    (zip files, eggs, several matches, finders other than the path finder) to
    ``importlib.metadata``. A test checks both agree."""
    finders = [f for f in sys.meta_path if hasattr(f, "find_distributions")]
    if len(finders) != 1 or getattr(finders[0], "__name__", "") != "PathFinder":
        return None
    want = _normalized(lib)
    listings = {} if listings is None else listings  # sys.path entry → {normalized name: [info folders]}
    for root in sys.path:
        if not isinstance(root, str) or os.path.basename(root).lower().endswith(".egg"):
            return None
        if root not in listings:
            try:
                children = os.listdir(root or ".")
            except OSError:
                children = None if os.path.exists(root or ".") else []  # None: a zip file, or unlistable
            infos = None if children is None else {}
            for c in children or ():
                low = c.lower()
                if low.endswith((".dist-info", ".egg-info")):
                    infos.setdefault(_normalized(low.rpartition(".")[0].partition("-")[0]), []).append(c)
            listings[root] = infos
        if listings[root] is None:
            return None
        matches = listings[root].get(want, [])
        if not matches:
            continue
        if len(matches) != 1 or not matches[0].lower().endswith(".dist-info"):
            return None
        try:
            text = Path(root or ".", matches[0], "METADATA").read_text(encoding="utf-8")
        except (OSError, ValueError):
            return None
        lines = text.split("\n")
        for i, line in enumerate(lines):
            if not line.strip():
                return None  # end of the headers, no Version
            name, sep, value = line.partition(":")
            if sep and name.lower() == "version":
                following = lines[i + 1] if i + 1 < len(lines) else ""
                if following[:1] in (" ", "\t") or "\r" in line:
                    return None  # a folded or unusual header: let the email parser read it
                return value.lstrip(" \t")
        return None
    return None


def _strip_docstrings(tree):
    import ast

    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _module_file(module: str, package_dir: Path = PACKAGE_DIR) -> Path | None:
    parts = module.split(".")
    if parts[0] != "pipeline":
        return None
    base = package_dir.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.exists():
            return candidate
    return None


def _named_imports(tree, module: str) -> set:
    """Every ``pipeline...`` name an import statement of ``tree`` names, whether or not it is a module."""
    import ast

    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("pipeline"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = module.split(".")[: -node.level]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("pipeline"):
                found.add(mod)
                found.update(f"{mod}.{a.name}" for a in node.names)  # `from pipeline.geom import planar`
    return found


def _pipeline_imports(tree, module: str, package_dir: Path) -> set:
    return {m for m in _named_imports(tree, module) if _module_file(m, package_dir) is not None}


def _data_files(tree) -> tuple:
    """Literal ``DATA_FILES = ("templates/x.j2", ...)`` of a module: files (relative to the
    repository root) that are part of its code version, like templates and fonts."""
    import ast

    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "DATA_FILES" for t in node.targets):
            return tuple(ast.literal_eval(node.value))
    return ()


CODE_CACHE_FORMAT = 1


class CodeVersions:
    """Hash of a module's code, the pipeline modules it imports (transitively) and
    the data files they declare in ``DATA_FILES``.

    Parsing is most of a fully cached build's time, so with ``store`` (a folder, e.g.
    ``build/.cache/code``) what one parse finds is kept per source: the file named by
    the sha256 of the module's name, the Python version and the source bytes holds the
    module's own hash, the names it imports and its data files' hashes. The hash is the
    one a parse gives (an entry is only ever written from a parse); the imports are
    filtered by which module files exist now and the data files are hashed again on
    every run, so a new module or an edited template counts as it would without the
    store. Entries are content-addressed and written by temp file + rename, so
    concurrent runs can only write the same bytes; one that is unreadable or not of the
    shape written here is a miss (parsed again and rewritten), and a store that cannot
    be written is not an error (the version is the same, just slower).
    """

    def __init__(self, package_dir: Path = PACKAGE_DIR, store: Path | None = None):
        self.package_dir = Path(package_dir)
        self.store = Path(store) if store is not None else None
        self._own: dict = {}
        self._deps: dict = {}
        self._files: dict = {}

    def _file(self, module: str):
        if module not in self._files:
            self._files[module] = _module_file(module, self.package_dir)
        return self._files[module]

    def _data_hashes(self, data_files) -> str:
        return "".join(sha256((self.package_dir.parent / rel).read_bytes()) for rel in data_files)

    def _parse(self, module: str, source: bytes) -> dict:
        import ast

        # Decoded as ``Path.read_text`` would (universal newlines), so the hash is the one it gave.
        tree = ast.parse(source.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n"))
        data_files = list(_data_files(tree))
        data = self._data_hashes(data_files)
        return {"format": CODE_CACHE_FORMAT, "module": module,
                "own": sha256(ast.dump(_strip_docstrings(tree)).encode() + data.encode()),
                "imports": sorted(_named_imports(tree, module)), "data_files": data_files, "data": data}

    def _entry_path(self, module: str, source: bytes) -> Path:
        ident = hashlib.sha256(f"{CODE_CACHE_FORMAT}\0{module}\0{sys.version}\0".encode() + source).hexdigest()
        return self.store / f"{ident}.json"

    def _stored(self, path: Path, module: str) -> dict | None:
        try:
            entry = json.loads(path.read_bytes())
        except (OSError, ValueError):
            return None
        ok = (isinstance(entry, dict) and entry.get("format") == CODE_CACHE_FORMAT and entry.get("module") == module
              and isinstance(entry.get("own"), str) and len(entry["own"]) == 64 and isinstance(entry.get("data"), str)
              and all(isinstance(entry.get(k), list) and all(isinstance(x, str) for x in entry[k])
                      for k in ("imports", "data_files")))
        if not ok:
            return None
        try:
            if self._data_hashes(entry["data_files"]) != entry["data"]:
                return None  # a template changed under an unchanged module: parse again
        except OSError:
            return None
        return entry

    def _save(self, path: Path, entry: dict) -> None:
        import tempfile

        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        except OSError:
            return
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(json.dumps(entry, sort_keys=True).encode())
            os.replace(tmp, path)
        except OSError:
            try:
                os.unlink(tmp)
            except OSError:
                pass

    def _read(self, module: str):
        if module not in self._own:
            source = self._file(module).read_bytes()
            entry = None
            if self.store is not None:
                path = self._entry_path(module, source)
                entry = self._stored(path, module)
            if entry is None:
                entry = self._parse(module, source)
                if self.store is not None:
                    self._save(path, entry)
            self._own[module] = entry["own"]
            self._deps[module] = {m for m in entry["imports"] if self._file(m) is not None}
        return self._own[module], self._deps[module]

    def closure(self, module: str) -> list:
        seen, todo = set(), [module]
        while todo:
            m = todo.pop()
            if m in seen:
                continue
            seen.add(m)
            todo.extend(self._read(m)[1])
        return sorted(seen)

    def version(self, module: str) -> str:
        return sha256("\n".join(f"{m}:{self._read(m)[0]}" for m in self.closure(module)).encode())


def stage_key(stage: Stage, input_fingerprints: dict, code: CodeVersions, libs: dict) -> str:
    """The content address of a stage's result (see the module docstring)."""
    record = {
        "format": CACHE_FORMAT,
        "stage": stage.name,
        "func": stage.func,
        "code": code.version(stage.module),
        "inputs": {name: input_fingerprints[name] for name in stage.inputs},
        "libraries": libs,
    }
    return sha256(json.dumps(record, sort_keys=True).encode())


# ------------------------------------------------------------------------- cache


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temp file in the same folder and a rename."""
    import tempfile

    from pipeline import fsutil

    fsutil.makedirs(path.parent)
    fsutil.fault("write", path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def stderr_note(text: str) -> None:
    print(f"note: {text}", file=sys.stderr, flush=True)


class Cache:
    """Content-addressed store of stage results under ``root`` (``build/.cache``).

    Anything malformed in it — a record that is not the JSON object ``store`` writes
    (``null``, ``[1]``, a wrong size or type), a payload that disagrees with its record,
    a file where a folder should be — is a miss: the entry is recomputed and repaired,
    and ``note`` is told (it prints ``note: ...`` on stderr).
    """

    def __init__(self, root: Path, note=stderr_note):
        self.root = Path(root)
        self.note = note or (lambda text: None)

    def _paths(self, stage: str, key: str):
        base = self.root / stage / key[:2]
        return base / f"{key}.pkl", base / f"{key}.meta"

    def meta(self, stage: str, key: str) -> dict | None:
        """The committed entry's meta, or None when missing or unreadable."""
        payload, meta = self._paths(stage, key)
        try:
            text = meta.read_text()
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:  # a folder, a file where a folder should be, not text
            self.note(f"cache entry {meta} cannot be read ({exc.__class__.__name__}); recomputing {stage}")
            return None
        try:
            info = json.loads(text)
            size = payload.stat().st_size
        except (OSError, ValueError):
            info, size = None, None
        if not _valid_meta(info, key) or size != info.get("size"):
            self.note(f"cache entry {meta} is malformed or does not match its payload; recomputing {stage}")
            return None
        return info

    def load(self, stage: str, key: str):
        """The stored value, or raise KeyError when missing or corrupt."""
        info = self.meta(stage, key)
        if info is None:
            raise KeyError(key)
        payload, _ = self._paths(stage, key)
        try:
            data = payload.read_bytes()
        except OSError as exc:
            raise KeyError(key) from exc
        import pickle

        if sha256(data) != info["sha256"]:
            self.note(f"cache entry {payload} does not match its record; recomputing {stage}")
            raise KeyError(key)
        try:
            return pickle.loads(data)
        except Exception as exc:  # a payload from an incompatible build
            raise KeyError(key) from exc

    def store(self, stage: str, key: str, value, rejected: bool = False) -> str:
        """Store ``value``; return its fingerprint (sha256 of the pickled bytes). ``rejected``:
        the value turns its candidate down, which the record says (``"rejected": true``), so
        a run knows to stop there from the record alone."""
        import pickle

        from pipeline import fsutil

        data = pickle.dumps(value, protocol=PICKLE_PROTOCOL)
        digest = sha256(data)
        payload, meta = self._paths(stage, key)
        fsutil.repair_folders(self.root, payload.parent, self.note)
        for path in (payload, meta):
            if path.is_dir() and not path.is_symlink():
                self.note(f"{path} was a folder, not a cache entry; replaced it")
                fsutil.remove_tree(path)
        atomic_write(payload, data)
        record = {"key": key, "stage": stage, "sha256": digest, "size": len(data), "fingerprint": digest}
        if rejected:
            record["rejected"] = True
        atomic_write(meta, json.dumps(record, sort_keys=True).encode())
        return digest


def _valid_meta(info, key: str) -> bool:
    """True for a record of the shape :meth:`Cache.store` writes, for ``key``."""
    return (isinstance(info, dict) and info.get("key") == key
            and isinstance(info.get("size"), int) and not isinstance(info.get("size"), bool)
            and all(isinstance(info.get(f), str) and len(info[f]) == 64 for f in ("sha256", "fingerprint")))
