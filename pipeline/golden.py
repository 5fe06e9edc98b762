"""Golden records: ``tests/golden/<name>.json`` says what a knot's build folder holds,
so a CI failure says what moved, not only that bytes changed.

A record (``"format": 2``) holds the sha256 of every file in ``build/<name>/``
(``manifest.json`` included, hashed as it is on disk), per part the volume (mm³,
rounded to 1e-3), the bounding box (mm, 1e-4) and the triangle count read back from
the STL bytes (not from the manifest), and a summary of the manifest. Written only
by ``make golden``; the tests compare fresh builds against them with
:func:`compare_records`.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

FORMAT = 2


def folder_record(out: Path, name: str) -> dict:
    """The golden record of the build folder ``out`` (of knot ``name``)."""
    from pipeline.diff import is_stl_name, mesh_stats, parse_stl

    files = {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(Path(out).rglob("*")) if p.is_file()}
    manifest = json.loads(files["manifest.json"])
    arr = manifest.get("arrangement", {})
    summary = {"crossings": manifest["crossings"], "cells": manifest["cells"], "arrangement": arr.get("variant"),
               "channel_mm": arr.get("channel_mm"), "block_mm": arr.get("block_mm"),
               "parts": sorted(p["name"] for p in manifest.get("parts", []))}
    return {"name": name, "format": FORMAT,
            "files": {rel: hashlib.sha256(data).hexdigest() for rel, data in files.items()},
            "parts": {rel: mesh_stats(parse_stl(data, f"{out}/{rel}")).record()
                      for rel, data in files.items() if is_stl_name(rel)},
            "summary": summary}


def golden_record(ws, name: str) -> dict:
    """Build ``name`` in the workspace ``ws`` and return its golden record."""
    from pipeline.runner import build_knot

    build_knot(name, ws, progress=None)
    return folder_record(ws.out_dir(name), name)


def compare_records(expected: dict, got: dict) -> list:
    """What differs between two golden records, one line each (empty: nothing).

    Parts first, with the change of volume (mm³), bounding box (per axis, mm) and
    triangle count (or that only their bytes changed), then the other files that were
    added, removed or changed, then the summary's fields.
    """
    from pipeline.diff import stats_changes

    lines = []
    if expected.get("format") != FORMAT:
        lines.append(f"the golden record is in an older format (no per-part volume, bbox and triangle count, "
                     f"no manifest.json hash); run `make golden` to rewrite it as format {FORMAT}")
    old_files, new_files = expected.get("files", {}), got.get("files", {})
    if "parts" in expected:
        moved = stats_changes(expected["parts"], got["parts"])
        named = {line.split(":", 1)[0] for line in moved}
        lines += sorted(moved + [f"{rel}: bytes changed; volume, bbox and triangle count the same "
                                 f"(to 1e-3 mm³, 1e-4 mm)"
                                 for rel in set(expected["parts"]) & set(got["parts"])
                                 if rel not in named and old_files.get(rel) != new_files.get(rel)])
        others = [rel for rel in sorted(set(old_files) | set(new_files)) if rel not in expected["parts"]
                  and rel not in got["parts"]]
    else:  # the old format: only the hashes it has are comparable
        others = sorted(old_files)
    for status, rels in (("added", [r for r in others if r not in old_files]),
                         ("removed", [r for r in others if r not in new_files]),
                         ("changed", [r for r in others if r in old_files and r in new_files
                                      and old_files[r] != new_files[r]])):
        if rels and not (status == "added" and "parts" not in expected):
            lines.append(f"{status}: {', '.join(rels)}")
    for key in sorted(set(expected.get("summary", {})) | set(got.get("summary", {}))):
        a, b = expected.get("summary", {}).get(key), got.get("summary", {}).get(key)
        if a != b:
            lines.append(f"summary.{key}: {a} → {b}")
    return lines


def write_golden(ws, folder: Path) -> list:
    """Rewrite ``folder/<knot>.json`` for every knot of the workspace; one status line per knot."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    for path in sorted(ws.knots_dir.glob("*.yaml")):
        if path.name == "defaults.yaml":
            continue
        record = golden_record(ws, path.stem)
        target = folder / f"{path.stem}.json"
        text = json.dumps(record, indent=2, sort_keys=True) + "\n"
        old = target.read_text() if target.exists() else None
        target.write_text(text)
        lines.append(f"{path.stem}: {'unchanged' if old == text else 'written'}")
    return lines
