"""Publishing ``build/<name>/`` atomically, and the record that says what it holds.

Files are written to a staging folder, then, under the caller's per-knot lock, the
staging folder and the old one swap places in one ``renameat2(RENAME_EXCHANGE)``
(:func:`pipeline.fsutil.swap_in`; a safe two-rename fallback elsewhere) and the old one
is deleted. A failed write removes the staging folder at once. The record
(``build/.cache/published/<name>.json``: the files stage's key and each file's sha256
and size) lets a cached build republish only when the folder differs from it in any way
(an edited, missing or extra file).
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from pipeline import dag, fsutil


def record_path(ws, name: str) -> Path:
    return ws.build_dir / ".cache" / "published" / f"{name}.json"


def is_published(ws, name: str, files_key: str) -> bool:
    """True when build/<name>/ holds exactly the files of ``files_key``, unmodified, and nothing else."""
    path = record_path(ws, name)
    try:
        record = json.loads(path.read_text())
    except FileNotFoundError:
        return False
    except (OSError, ValueError):
        record = None
    if not _valid_record(record):
        ws.cache.note(f"the publish record {path} is malformed; publishing build/{name}/ again")
        return False
    if record["key"] != files_key:
        return False
    out = ws.out_dir(name)
    if _folder_files(out) != set(record["files"]):
        return False
    for rel, (digest, size) in record["files"].items():
        try:
            info = os.lstat(out / rel)
            if not stat.S_ISREG(info.st_mode) or info.st_size != size or dag.sha256((out / rel).read_bytes()) != digest:
                return False
        except OSError:
            return False
    return True


def _valid_record(record) -> bool:
    """A publish record as :func:`publish` writes it: its key and, per file, [sha256, size]."""
    if not isinstance(record, dict) or not isinstance(record.get("key"), str) or not isinstance(record.get("files"), dict):
        return False
    files = record["files"]
    return bool(files) and all(
        isinstance(rel, str) and isinstance(v, list) and len(v) == 2 and isinstance(v[0], str)
        and isinstance(v[1], int) and not isinstance(v[1], bool) for rel, v in files.items())


def _folder_files(out: Path) -> set | None:
    """Every entry of ``out`` that is not a folder holding others, as POSIX relative paths
    (an empty folder counts too, so that the set differs from any record)."""
    found = set()
    try:
        if not os.path.isdir(out) or os.path.islink(out):
            return None
        for here, dirs, files in os.walk(out):
            rel = Path(here).relative_to(out)
            for d in list(dirs):
                if os.path.islink(Path(here) / d):  # a link to a folder is an entry, not part of the tree
                    files.append(d)
                    dirs.remove(d)
            if not dirs and not files and here != str(out):
                found.add(rel.as_posix() + "/")
            found.update((rel / f).as_posix() for f in files)
    except OSError:
        return None
    return found


def clean_staging(ws, name: str) -> Path:
    """Remove what killed builds of this knot left in build/.staging/ (caller holds the lock)."""
    staging_root = ws.build_dir / ".staging"
    if staging_root.is_dir() or os.path.lexists(staging_root):
        fsutil.repair_folders(ws.build_dir, staging_root, ws.cache.note)
        for stale in staging_root.glob(f"{name}.*"):
            fsutil.remove_tree(stale)
    return staging_root


def publish(ws, name: str, files: dict, files_key: str) -> None:
    """Write ``files`` (relative path → bytes) as build/<name>/, atomically. Caller holds the lock."""
    import uuid  # only when publishing (a fully cached build of an unchanged folder does not)

    staging_root = clean_staging(ws, name)
    fsutil.repair_folders(ws.build_dir, staging_root, ws.cache.note)
    staging = staging_root / f"{name}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
    try:
        for rel, data in sorted(files.items()):
            path = staging / rel
            fsutil.makedirs(path.parent)
            fsutil.fault("stage", path)
            path.write_bytes(data)
        out = ws.out_dir(name)
        old = fsutil.swap_in(staging, out, staging_root / f"{name}.old.{os.getpid()}.{uuid.uuid4().hex[:8]}")
    except BaseException:
        fsutil.remove_tree(staging)  # a full disk gets its space back at once
        raise
    if old is not None:
        fsutil.remove_tree(old)
    record = {"key": files_key, "files": {rel: [dag.sha256(d), len(d)] for rel, d in sorted(files.items())}}
    path = record_path(ws, name)
    fsutil.repair_folders(path.parents[1], path.parent, ws.cache.note)  # build/.cache: the build's own
    dag.atomic_write(path, json.dumps(record, sort_keys=True).encode())
