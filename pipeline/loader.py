"""Load a knot file: safe YAML with line marks, defaults, ``extends:``, schema checks.

The result is a :class:`~pipeline.artifacts.KnotSpec`. Every problem is a
:class:`~pipeline.errors.KnotError` with the file and line. This module imports only
the standard library and PyYAML.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import yaml

from pipeline.artifacts import KnotSpec, LengthConstraint, StationaryConstraint, StrandSpec, Visit
from pipeline.errors import KnotError
from pipeline.params import Tolerance
from pipeline.schema import DEFAULTS_SCHEMA, KNOT_SCHEMA, NAME_RE, REQUIRED_PARAMS, VISIT_RE, path_text

DEFAULTS_FILE = "defaults.yaml"
MAX_FILE_BYTES = 8 * 1024 * 1024  # a traced knot is a few hundred kB at most


def display_path(path: Path) -> str:
    """The path as the user would type it (relative to the working folder when possible)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def parse_yaml(text: str, file: str):
    """Safe-load YAML keeping the line of every key.

    Returns
    -------
    value : dict | list | scalar
    marks : dict
        key path tuple -> 1-based line.
    """
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise KnotError("the file is empty", file=file,
                            fix="start from a copy of another file in knots/")
        marks: dict = {}
        value = _construct(loader, node, (), marks, file)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        what = (exc.problem or "not valid YAML").strip()
        fix = "fix the YAML syntax at this line"
        if "could not determine a constructor" in str(exc):
            what = "this YAML tag is not allowed (knot files are safe-loaded: plain maps, lists, numbers, strings)"
            fix = "remove the tag"
        raise KnotError(what, file=file, line=line, fix=fix) from None
    except yaml.YAMLError as exc:
        raise KnotError(f"not valid YAML: {exc}", file=file) from None
    finally:
        loader.dispose()
    return value, marks


PLAIN_TAGS = {yaml.MappingNode: "tag:yaml.org,2002:map", yaml.SequenceNode: "tag:yaml.org,2002:seq"}


MAX_NODES = 1_000_000  # a traced knot has ~10^4 values; YAML aliases could expand without bound


def _construct(loader, node, path, marks, file, budget=None):
    budget = budget if budget is not None else [MAX_NODES]
    budget[0] -= 1
    if budget[0] < 0:
        raise KnotError(f"the file expands to more than {MAX_NODES} values (YAML aliases?)", file=file,
                        line=node.start_mark.line + 1, fix="write the values out; do not nest aliases")
    marks.setdefault(path, node.start_mark.line + 1)
    if type(node) in PLAIN_TAGS and node.tag != PLAIN_TAGS[type(node)]:  # e.g. !!python/object/apply on a list
        raise KnotError(f"this YAML tag is not allowed: {node.tag} (knot files are safe-loaded: plain maps, lists, "
                        "numbers, strings)", file=file, line=node.start_mark.line + 1, where=path_text(path),
                        fix="remove the tag")
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int)):
                raise KnotError("mapping keys must be plain words", file=file,
                                line=key_node.start_mark.line + 1, where=path_text(path))
            if key in out:
                raise KnotError(f"key {key!r} appears twice", file=file, line=key_node.start_mark.line + 1,
                                where=path_text(path), fix="keep one of the two entries")
            marks[path + (key,)] = key_node.start_mark.line + 1
            out[key] = _construct(loader, value_node, path + (key,), marks, file, budget)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_construct(loader, item, path + (i,), marks, file, budget) for i, item in enumerate(node.value)]
    value = loader.construct_object(node, deep=True)
    if isinstance(value, (bytes, bytearray)) or type(value).__name__ in ("date", "datetime"):
        raise KnotError(f"unexpected value {node.value!r}", file=file, line=node.start_mark.line + 1,
                        where=path_text(path), fix="quote it if it is text")
    return value


def read_yaml_file(path: Path):
    """Read and parse one YAML file; errors name the file."""
    shown = display_path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise KnotError("no such knot file", file=shown,
                        fix="check the name; `knotfix list` shows the library") from None
    except OSError as exc:
        raise KnotError(f"cannot read the file ({exc.strerror})", file=shown) from None
    if len(data) > MAX_FILE_BYTES:
        raise KnotError(f"the file is {len(data) // 1024} kB; knot files are at most "
                        f"{MAX_FILE_BYTES // 1024} kB", file=shown, fix="simplify the tracing")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KnotError(f"not UTF-8 text (byte {exc.start})", file=shown, line=data.count(b"\n", 0, exc.start) + 1,
                        fix="save the file as UTF-8") from None
    return parse_yaml(text, shown)


def deep_merge(base: dict, over: dict) -> dict:
    """Mappings merge key by key; anything else in ``over`` replaces ``base``."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def knot_path(name_or_path: str, knots_dir: Path) -> Path:
    """Resolve ``overhand`` or ``knots/overhand.yaml`` to a file inside ``knots_dir``."""
    candidate = Path(name_or_path)
    if candidate.suffix not in (".yaml", ".yml"):
        if not NAME_RE.match(name_or_path):
            raise KnotError(f"{name_or_path!r} is not a knot name",
                            fix="knot names are lower-case letters, digits and '-' (see `knotfix list`)")
        candidate = knots_dir / f"{name_or_path}.yaml"
    return candidate


def load_knot(name_or_path: str, knots_dir: Path | str = "knots") -> KnotSpec:
    """Load, merge and validate a knot file.

    Parameters
    ----------
    name_or_path : str
        A knot name (``overhand``) or a path to its YAML.
    knots_dir : path
        The knot library; ``defaults.yaml`` and ``extends:`` targets are read from it.

    Raises
    ------
    KnotError
        On any problem, with file and line.
    """
    knots_dir = Path(knots_dir)
    path = knot_path(name_or_path, knots_dir)
    raw, marks, origins = _load_with_extends(path, knots_dir, ())
    shown = display_path(path)
    defaults_path = knots_dir / DEFAULTS_FILE
    defaults = {}
    if defaults_path.exists():
        defaults, dmarks = read_yaml_file(defaults_path)
        if not isinstance(defaults, dict):
            raise KnotError("the defaults file must be a mapping", file=display_path(defaults_path))
        try:
            DEFAULTS_SCHEMA.check(defaults, ())
        except KnotError as exc:
            raise exc.located(display_path(defaults_path), _line(dmarks, exc)) from None
    merged = deep_merge(defaults, raw)
    for group, key in REQUIRED_PARAMS:
        if key not in merged.get(group, {}):
            raise KnotError(f"{group}.{key} is not set", file=shown, where=f"{group}.{key}",
                            fix=f"set it in the knot file or in {display_path(defaults_path)}")
    try:
        checked = KNOT_SCHEMA.check(merged, ())
        spec = _spec_from(checked, shown, path, knots_dir, marks)
    except KnotError as exc:
        file, line = shown, None
        if exc.line is None and exc.where:  # a key inherited through 'extends:' is shown in the file it is in
            file, line = _best_mark(origins, exc.where) or (shown, None)
        raise exc.located(file, line) from None
    if spec.name != path.stem:
        raise KnotError(f"name {spec.name!r} differs from the file name {path.stem!r}", file=shown,
                        line=marks.get(("name",)), where="name",
                        fix=f"write 'name: {path.stem}' or rename the file")
    return spec


def _line(marks, exc: KnotError):
    """Best line for an error whose ``where`` is a key path text."""
    if exc.line is not None or not exc.where:
        return exc.line
    return _best_mark(marks, exc.where)


def _best_mark(marks, where: str):
    """The mark of the deepest key path that the path text ``where`` lies under (or None)."""
    best = None
    for path, mark in marks.items():
        text = path_text(path)  # a whole-component prefix: fixture.tight is not a prefix of fixture.tightening
        if path and (where == text or where.startswith((text + ".", text + "["))):
            if best is None or len(path) > len(best[0]):
                best = (path, mark)
    return best[1] if best else None


def _overridden(child: dict, path: tuple) -> bool:
    """True when ``child`` replaces the value at ``path`` (deep_merge merges mappings only)."""
    node = child
    for key in path:
        if not isinstance(node, dict) or key not in node:
            return False
        node = node[key]
        if not isinstance(node, dict):
            return True
    return True


def _load_with_extends(path: Path, knots_dir: Path, seen: tuple):
    shown = display_path(path)
    resolved = path.resolve()
    if not _inside(resolved, knots_dir):
        raise KnotError("the knot file lies outside the knot library", file=shown,
                        fix=f"keep knot files in {display_path(knots_dir)}/")
    raw, marks = read_yaml_file(path)
    origins = {p: (shown, line) for p, line in marks.items()}  # key path -> (file, line) after merging
    if not isinstance(raw, dict):
        raise KnotError("a knot file is a mapping of keys (name:, strands:, ...)", file=shown,
                        line=marks.get((), 1), fix="write one 'key: value' per line at the top level, as in "
                                                   "knots/overhand.yaml")
    parent = raw.get("extends")
    if parent is None:
        return raw, marks, origins
    if not isinstance(parent, str) or not NAME_RE.match(parent):
        raise KnotError("'extends' names another knot, e.g. 'extends: double-coin'", file=shown,
                        line=marks.get(("extends",)), where="extends",
                        fix="write the name of a knot in the library (its file name without .yaml)")
    if parent in seen + (path.stem,):
        raise KnotError("'extends' makes a cycle: " + " → ".join(seen + (path.stem, parent)), file=shown,
                        line=marks.get(("extends",)), where="extends", fix="remove one of the 'extends:' keys")
    parent_path = knots_dir / f"{parent}.yaml"
    if not parent_path.exists():
        raise KnotError(f"'extends' names {parent!r}, but {display_path(parent_path)} does not exist",
                        file=shown, line=marks.get(("extends",)), where="extends",
                        fix="check the name with `knotfix list`")
    base, _, base_origins = _load_with_extends(parent_path, knots_dir, seen + (path.stem,))
    base = {k: v for k, v in base.items() if k not in ("name", "extends")}
    inherited = {p: o for p, o in base_origins.items()
                 if p and p[0] not in ("name", "extends") and not _overridden(raw, p)}
    return deep_merge(base, raw), marks, {**inherited, **origins}


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
        return True
    except ValueError:
        return False


def parse_gauss(text: str, path) -> tuple:
    """``"1+ 2- 3+r"`` → (Visit, ...). Tokens split on spaces or commas."""
    tokens = [t for t in text.replace(",", " ").split() if t]
    if not tokens:
        raise KnotError("the Gauss code is empty", where=path_text(path),
                        fix='write the crossings met along the strand, e.g. "1+ 2- 3+ 1- 2+ 3-"')
    visits = []
    for i, token in enumerate(tokens):
        m = VISIT_RE.match(token)
        if not m:
            raise KnotError(f"token {i + 1} {token!r} is not a crossing visit", where=path_text(path),
                            fix="each token is a label, + (over) or - (under), and optionally r/l for "
                                "handedness, e.g. 4+ or 4-r")
        hand = {"": 0, "r": 1, "l": -1}[m.group(3)]
        visits.append(Visit(int(m.group(1)), m.group(2) == "+", hand))
    return tuple(visits)


def check_code(strands: tuple) -> None:
    """Every label exactly twice over all strands, once over and once under; handedness agrees."""
    seen: dict = {}
    for si, strand in enumerate(strands):
        for vi, visit in enumerate(strand.gauss):
            seen.setdefault(visit.label, []).append((si, vi, visit))
    for label, uses in sorted(seen.items()):
        where = path_text(("strands", uses[0][0], "gauss"))
        if len(uses) != 2:
            raise KnotError(f"label {label} appears {len(uses)} time(s); every crossing is met exactly twice",
                            where=where, fix=f"give crossing {label} one over (+) and one under (-) visit")
        a, b = uses[0][2], uses[1][2]
        if a.over == b.over:
            sign = "+" if a.over else "-"
            raise KnotError(f"label {label} is marked {sign} both times; one pass is over (+), the other under (-)",
                            where=where, fix=f"change one of the two {label}{sign} visits")
        if a.hand and b.hand and a.hand != b.hand:
            raise KnotError(f"crossing {label} has handedness r at one visit and l at the other", where=where,
                            fix="handedness belongs to the crossing: give both visits the same letter")


def _spec_from(d: dict, shown: str, path: Path, knots_dir: Path, marks: dict) -> KnotSpec:
    strands = []
    ids = set()
    for i, s in enumerate(d["strands"]):
        if s["id"] in ids:
            raise KnotError(f"strand id {s['id']!r} is used twice", where=path_text(("strands", i, "id")),
                            fix="give each strand its own id")
        ids.add(s["id"])
        pts = tuple((float(x), float(y)) for x, y in s["points"])
        strands.append(StrandSpec(s["id"], pts, parse_gauss(s["gauss"], ("strands", i, "gauss"))))
    strands = tuple(strands)
    check_code(strands)
    tokens = {v.token for s in strands for v in s.gauss}
    labels = {v.label for s in strands for v in s.gauss}
    constraints = []
    for i, c in enumerate(d.get("constraints", [])):
        if "length_mm" in c:
            for key in ("from", "to"):
                if c[key] not in tokens:
                    raise KnotError(f"visit {c[key]!r} is not in any strand's Gauss code",
                                    where=path_text(("constraints", i, key)),
                                    fix="name a visit that appears in a code, e.g. \"4+\"")
            if c["from"] == c["to"]:
                raise KnotError("a length constraint needs two different visits",
                                where=path_text(("constraints", i)), fix="name two different visits in from: and to:")
            constraints.append(LengthConstraint(c["from"], c["to"], c["length_mm"], i))
        else:
            for label in c["stationary"]:
                if int(label) not in labels:
                    raise KnotError(f"crossing {label} is not in the Gauss code",
                                    where=path_text(("constraints", i, "stationary")),
                                    fix="name crossings by a label that appears in a strand's code, e.g. \"1\"")
            constraints.append(StationaryConstraint(tuple(int(x) for x in c["stationary"]), i))
    source = d["source"]
    photo = source.get("photo")
    if photo is not None:
        photo_path = (path.parent / photo)
        if Path(photo).is_absolute() or not _inside(photo_path, knots_dir):
            raise KnotError(f"photo path {photo!r} leaves the knot library", where="source.photo",
                            fix="put the photo in knots/photos/ and give the path relative to the knot file")
    tol_over = d.get("tolerance", {})
    tolerance = Tolerance(**{k: float(v) for k, v in tol_over.items()})
    if not math.isfinite(source["mm_per_px"]):
        raise KnotError("mm_per_px is not finite", where="source.mm_per_px")
    return KnotSpec(
        name=d["name"], title=d["title"], derivation=d["derivation"], file=shown,
        mm_per_px=source["mm_per_px"], photo=photo, strands=strands, constraints=tuple(constraints),
        material=dict(d.get("material", {})), fixture=dict(d.get("fixture", {})),
        printer={"bed_mm": tuple(d.get("printer", {}).get("bed_mm", (250.0, 210.0, 210.0)))},
        tolerance=tolerance, extends=d.get("extends"), marks=marks,
    )
