"""Golden hashes: ``tests/golden/<name>.json`` records every output file's sha256
and a summary of the diagram, so a CI diff says what changed. Written only by
``make golden``; the tests compare fresh builds against them.
"""

from __future__ import annotations

import json
from pathlib import Path


def golden_record(ws, name: str) -> dict:
    """Build ``name`` and return its golden record."""
    from pipeline.runner import build_knot

    build_knot(name, ws, progress=None)
    out = ws.out_dir(name)
    manifest = json.loads((out / "manifest.json").read_bytes())
    files = {rel: info["sha256"] for rel, info in manifest["files"].items()}
    arr = manifest.get("arrangement", {})
    summary = {"crossings": manifest["crossings"], "cells": manifest["cells"], "arrangement": arr.get("variant"),
               "channel_mm": arr.get("channel_mm"), "block_mm": arr.get("block_mm"),
               "parts": sorted(p["name"] for p in manifest.get("parts", []))}
    return {"name": name, "files": files, "summary": summary}


def write_golden(ws, folder: Path) -> list:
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
