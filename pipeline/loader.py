"""Load a knot file: safe YAML with line marks, defaults, ``extends:``, schema checks.

The result is a :class:`~pipeline.artifacts.KnotSpec`. Every problem is a
:class:`~pipeline.errors.KnotError` with the file and line. This module imports only
the standard library and PyYAML.
"""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import yaml

from pipeline.artifacts import KnotSpec, LengthConstraint, StationaryConstraint, StrandSpec, Visit
from pipeline.errors import KnotError
from pipeline.params import Fixture, Material, Printer, Printing, Tolerance
from pipeline.schema import (DEFAULTS_SCHEMA, KNOT_SCHEMA, NAME_RE, REQUIRED_PARAMS, VISIT_RE,
                             check_relations, path_text)

DEFAULTS_FILE = "defaults.yaml"
MAX_FILE_BYTES = 8 * 1024 * 1024  # a traced knot is a few hundred kB at most


def display_path(path: Path) -> str:
    """The path as the user would type it (relative to the working folder when possible)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError, RuntimeError):  # elsewhere, a symlink loop, or a vanished working folder
        return str(path)


def parse_yaml(text: str, file: str):
    """Safe-load YAML keeping the line of every key.

    The document is built from the parser's event stream without recursion, so no
    nesting, alias or size can exhaust the stack: nesting is capped at
    :data:`MAX_DEPTH`, alias expansion at :data:`MAX_NODES`, and an alias inside the
    value it names (``&l [*l]``) is refused. libyaml's parser is used when PyYAML has
    it (10–20× faster on a dense trace), else PyYAML's own; both give the same values.

    Returns
    -------
    value : dict | list | scalar
    marks : dict
        key path tuple -> 1-based line.
    """
    _check_characters(text, file)
    loader = None
    try:
        loader = _EVENT_LOADER(text)
        return _compose(loader, file)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        what = (exc.problem or "not valid YAML").strip()
        raise KnotError(what, file=file, line=line, fix="fix the YAML syntax at this line") from None
    except yaml.YAMLError as exc:
        raise KnotError(f"not valid YAML: {exc}", file=file, fix="fix the YAML syntax") from None
    finally:
        if loader is not None:
            loader.dispose()


# libyaml's event parser when PyYAML was built with it; the events are the same.
_EVENT_LOADER = getattr(yaml, "CSafeLoader", None) or yaml.SafeLoader
_RESOLVER = yaml.resolver.Resolver()
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_SCALAR_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null")}
_NOT_TEXT_TAGS = {"tag:yaml.org,2002:timestamp", "tag:yaml.org,2002:binary"}
PLAIN_TAGS = {yaml.MappingStartEvent: "tag:yaml.org,2002:map", yaml.SequenceStartEvent: "tag:yaml.org,2002:seq"}
MAX_NODES = 1_000_000  # a traced knot has ~10^4 values; YAML aliases could expand without bound
MAX_DEPTH = 32  # a knot file nests 5 deep (strands → strand → points → point); YAML allows any depth
_NO_KEY = object()


def _check_characters(text: str, file: str) -> None:
    """Refuse characters YAML does not allow in a stream (NUL, BEL, ESC, ...), with line and column."""
    bad = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if bad:
        at = bad.start()
        line = text.count("\n", 0, at) + 1
        column = at - (text.rfind("\n", 0, at) + 1) + 1
        raise KnotError(f"control character U+{ord(bad.group()):04X} ({bad.group()!r}) at column {column}; "
                        "a knot file is plain text", file=file, line=line,
                        fix="delete the character (an editor or a copy-paste put it there)")


class _Open:
    """A mapping or sequence whose end event has not come yet."""

    __slots__ = ("value", "path", "anchor", "size", "key")

    def __init__(self, value, path, anchor):
        self.value, self.path, self.anchor, self.size, self.key = value, path, anchor, 1, _NO_KEY


def _compose(loader, file):
    """The document of an event stream as plain values, and the line of every key path."""
    def error(what, event, fix=None, where=None):
        return KnotError(what, file=file, line=event.start_mark.line + 1, where=where, fix=fix)

    loader.get_event()  # StreamStart
    if loader.check_event(yaml.StreamEndEvent):
        raise KnotError("the file is empty", file=file, fix="start from a copy of another file in knots/")
    loader.get_event()  # DocumentStart
    marks: dict = {}
    anchors: dict = {}  # name -> (value, expanded size); None while its value is still open
    stack: list = []
    budget = MAX_NODES
    root = None
    done = False
    while not done:
        event = loader.get_event()
        parent = stack[-1] if stack else None
        if isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            stack.pop()
            value, size, anchor = parent.value, parent.size, parent.anchor
            if anchor is not None:
                anchors[anchor] = (value, size)
        elif isinstance(event, yaml.DocumentEndEvent):
            break
        elif parent is not None and isinstance(parent.value, dict) and parent.key is _NO_KEY:
            parent.key = _key(event, anchors, parent, marks, error, file)
            continue
        else:
            path = parent.path + ((parent.key,) if isinstance(parent.value, dict) else (len(parent.value),)) \
                if parent is not None else ()
            marks.setdefault(path, event.start_mark.line + 1)
            if isinstance(event, yaml.AliasEvent):
                if event.anchor not in anchors:
                    raise error(f"the alias *{event.anchor} names no anchor &{event.anchor} above it", event,
                                fix=f"define &{event.anchor} before using it, or write the value out")
                if anchors[event.anchor] is None:
                    raise error(f"the alias *{event.anchor} lies inside the value it names (a recursive alias)",
                                event, fix="write the values out: a knot file holds no cycles")
                value, size = anchors[event.anchor]
            elif isinstance(event, yaml.ScalarEvent):
                value, size = _scalar(event, error, path), 1
                if event.anchor is not None:
                    anchors[event.anchor] = (value, 1)
            else:  # a mapping or sequence starts
                tag = event.tag
                if tag is not None and tag != "!" and tag != PLAIN_TAGS[type(event)]:
                    raise error(f"this YAML tag is not allowed: {tag} (knot files are safe-loaded: plain maps, "
                                "lists, numbers, strings)", event, fix="remove the tag", where=path_text(path))
                if len(stack) >= MAX_DEPTH:
                    raise error(f"the YAML nests more than {MAX_DEPTH} levels deep", event,
                                fix="a knot file nests 5 levels (strands → strand → points → point); "
                                    "remove the extra brackets")
                budget -= 1
                if budget < 0:
                    raise _too_many(error, event)
                opened = _Open({} if isinstance(event, yaml.MappingStartEvent) else [], path, event.anchor)
                if event.anchor is not None:
                    anchors[event.anchor] = None
                stack.append(opened)
                continue
            budget -= size
            if budget < 0:
                raise _too_many(error, event)
        if not stack:
            root, done = value, True
            continue
        holder = stack[-1]
        if isinstance(holder.value, dict):
            holder.value[holder.key] = value
            holder.key = _NO_KEY
        else:
            holder.value.append(value)
        holder.size += size
    if loader.check_event(yaml.DocumentEndEvent):
        loader.get_event()
    if not loader.check_event(yaml.StreamEndEvent):
        raise error("the file holds more than one YAML document", loader.peek_event(),
                    fix="keep one document: remove the '---' line and what follows it, or merge them")
    return root, marks


def _too_many(error, event):
    return error(f"the file expands to more than {MAX_NODES} values (YAML aliases?)", event,
                 fix="write the values out; do not nest aliases")


def _key(event, anchors, parent, marks, error, file):
    """A mapping key: a plain word or number, not yet used in this mapping."""
    if isinstance(event, yaml.ScalarEvent) and event.tag is None and event.value == "<<" and event.implicit[0]:
        raise error("YAML merge keys (<<) are not supported", event, where=path_text(parent.path),
                    fix="write the keys out")
    if isinstance(event, yaml.ScalarEvent):
        key = _scalar(event, error, parent.path)
    elif isinstance(event, yaml.AliasEvent) and anchors.get(event.anchor) is not None:
        key = anchors[event.anchor][0]
    else:
        key = None
    if not isinstance(key, (str, int)):
        raise error("mapping keys must be plain words", event, where=path_text(parent.path),
                    fix="write 'key: value' with a plain word as the key")
    if key in parent.value:
        raise error(f"key {key!r} appears twice", event, where=path_text(parent.path),
                    fix="keep one of the two entries")
    marks[parent.path + (key,)] = event.start_mark.line + 1
    return key


_PLAIN_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]{0,17})")
_PLAIN_FLOAT = re.compile(r"[-+]?(?:0|[1-9][0-9]{0,17})\.[0-9]{1,17}")


def _scalar(event, error, path):
    """A plain value: string, number, boolean or null (tags resolved as the safe loader does)."""
    tag = event.tag
    if tag is None and event.implicit[0]:  # fast path for the common plain numbers (same values as below)
        if _PLAIN_FLOAT.fullmatch(event.value):
            return float(event.value)
        if _PLAIN_INT.fullmatch(event.value):
            return int(event.value)
    if tag is None or tag == "!":
        tag = _RESOLVER.resolve(yaml.ScalarNode, event.value, event.implicit)
        if tag == "tag:yaml.org,2002:value":  # a plain '=' is text here
            tag = "tag:yaml.org,2002:str"
    if tag in _NOT_TEXT_TAGS:
        raise error(f"unexpected value {event.value!r}", event, where=path_text(path), fix="quote it if it is text")
    if tag not in _SCALAR_TAGS:
        raise error(f"this YAML tag is not allowed: {tag} (knot files are safe-loaded: plain maps, lists, numbers, "
                    "strings)", event, where=path_text(path), fix="remove the tag")
    node = yaml.ScalarNode(tag, event.value, event.start_mark, event.end_mark, event.style)
    try:
        return _CONSTRUCTOR.yaml_constructors[tag](_CONSTRUCTOR, node)
    except Exception:  # noqa: BLE001 — PyYAML's scalar constructors: 4301 digits, !!bool maybe, !!int ''
        shown = event.value if len(event.value) <= 40 else f"{event.value[:20]}… ({len(event.value)} characters)"
        raise error(f"{shown!r} cannot be read as {tag.rsplit(':', 1)[-1]}", event, where=path_text(path),
                    fix="write a plain number of sensible size, or quote the value if it is text") from None


def read_yaml_file(path: Path, sources: list | None = None):
    """Read and parse one YAML file; errors name the file. With ``sources``, append
    ``("file", path, sha256 of the bytes read)`` to it (see :func:`load_knot`)."""
    shown = display_path(path)
    data = read_regular_file(path, shown, MAX_FILE_BYTES)
    if sources is not None:
        import hashlib

        sources.append(("file", str(path), hashlib.sha256(data).hexdigest()))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KnotError(f"not UTF-8 text (byte {exc.start})", file=shown, line=data.count(b"\n", 0, exc.start) + 1,
                        fix="save the file as UTF-8") from None
    return parse_yaml(text, shown)


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


def read_regular_file(path: Path, shown: str, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes.

    Opened without blocking and checked with fstat before reading, so a FIFO, a device
    or a folder under a knot file's name is refused instead of hanging or reading forever.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise KnotError("no such knot file", file=shown,
                        fix="check the name; `knotfix list` shows the library") from None
    except OSError as exc:
        raise KnotError(f"cannot read the file ({exc.strerror})", file=shown,
                        fix="check the file's permissions and the folders above it") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = next((name for test, name in _KINDS if test(info.st_mode)), "not a file")
            raise KnotError(f"this is {kind}, not a regular file", file=shown,
                            fix="a knot file is a plain text file: replace it with one")
        if info.st_size > limit:
            raise KnotError(f"the file is {info.st_size // 1024} kB; knot files are at most {limit // 1024} kB",
                            file=shown, fix="simplify the tracing")
        chunks, size = [], 0
        while size <= limit:
            try:
                chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            except BlockingIOError:  # not possible for a regular file; refuse rather than spin
                raise KnotError("the file cannot be read without waiting", file=shown) from None
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise KnotError(f"cannot read the file ({exc.strerror})", file=shown) from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:  # grew while being read
        raise KnotError(f"the file is more than {limit // 1024} kB; knot files are at most {limit // 1024} kB",
                        file=shown, fix="simplify the tracing")
    return data


def deep_merge(base: dict, over: dict) -> dict:
    """Mappings merge key by key; anything else in ``over`` replaces ``base``.

    The result's mappings are new; lists and scalars are shared with the inputs (nothing
    here mutates a parsed value, and copying a dense trace's 10^4 points costs seconds).
    """
    out = {key: _copy_maps(value) for key, value in base.items()}
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = _copy_maps(value)
    return out


def _copy_maps(value):
    return {k: _copy_maps(v) for k, v in value.items()} if isinstance(value, dict) else value


def knot_path(name_or_path: str, knots_dir: Path) -> Path:
    """Resolve ``overhand`` or ``knots/overhand.yaml`` to a file inside ``knots_dir``."""
    candidate = Path(name_or_path)
    if candidate.suffix not in (".yaml", ".yml"):
        if not NAME_RE.fullmatch(name_or_path):
            raise KnotError(f"{name_or_path!r} is not a knot name",
                            fix="knot names are lower-case letters, digits and '-' (see `knotfix list`)")
        candidate = knots_dir / f"{name_or_path}.yaml"
    if candidate.stem == Path(DEFAULTS_FILE).stem:
        raise KnotError(f"{DEFAULTS_FILE} holds the defaults every knot starts from; it is not a knot",
                        file=display_path(candidate), fix="name a knot file (see `knotfix list`)")
    return candidate


def load_knot(name_or_path: str, knots_dir: Path | str = "knots", sources: list | None = None) -> KnotSpec:
    """Load, merge and validate a knot file.

    Parameters
    ----------
    name_or_path : str
        A knot name (``overhand``) or a path to its YAML.
    knots_dir : path
        The knot library; ``defaults.yaml`` and ``extends:`` targets are read from it.
    sources : list, optional
        Filled with what the result depends on besides the code: ``("file", path,
        sha256)`` per file read, ``("absent", path)`` for a defaults file not there and
        ``("isfile", path)`` for the photo (:mod:`pipeline.knotmemo` checks them again).

    Raises
    ------
    KnotError
        On any problem, with file and line.
    """
    knots_dir = Path(knots_dir)
    path = knot_path(name_or_path, knots_dir)
    raw, marks, origins = _load_with_extends(path, knots_dir, (), sources)
    shown = display_path(path)
    defaults_path = knots_dir / DEFAULTS_FILE
    defaults = {}
    if not defaults_path.exists():
        if sources is not None:
            sources.append(("absent", str(defaults_path)))
    else:
        defaults, dmarks = read_yaml_file(defaults_path, sources)
        if not isinstance(defaults, dict):
            raise KnotError("the defaults file must be a mapping", file=display_path(defaults_path))
        try:
            DEFAULTS_SCHEMA.check(defaults, ())
        except KnotError as exc:
            raise exc.located(display_path(defaults_path), _line(dmarks, exc)) from None
    merged = deep_merge(defaults, raw)
    for group, key in REQUIRED_PARAMS:
        if isinstance(merged.get(group, {}), dict) and key not in merged.get(group, {}):
            raise KnotError(f"{group}.{key} is not set", file=shown, where=f"{group}.{key}",
                            fix=f"set it in the knot file or in {display_path(defaults_path)}")
    try:
        checked = KNOT_SCHEMA.check(merged, ())
        check_relations(checked, {f"{p[0]}.{p[1]}" for p in origins if len(p) == 2})
        spec = _spec_from(checked, shown, path, knots_dir, marks, sources)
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


def _load_with_extends(path: Path, knots_dir: Path, seen: tuple, sources: list | None = None):
    shown = display_path(path)
    if not _inside(path, knots_dir):
        raise KnotError("the knot file lies outside the knot library", file=shown,
                        fix=f"keep knot files in {display_path(knots_dir)}/")
    raw, marks = read_yaml_file(path, sources)
    origins = {p: (shown, line) for p, line in marks.items()}  # key path -> (file, line) after merging
    if not isinstance(raw, dict):
        raise KnotError("a knot file is a mapping of keys (name:, strands:, ...)", file=shown,
                        line=marks.get((), 1), fix="write one 'key: value' per line at the top level, as in "
                                                   "knots/overhand.yaml")
    parent = raw.get("extends")
    if parent is None:
        return raw, marks, origins
    if not isinstance(parent, str) or not NAME_RE.fullmatch(parent):
        raise KnotError("'extends' names another knot, e.g. 'extends: double-coin'", file=shown,
                        line=marks.get(("extends",)), where="extends",
                        fix="write the name of a knot in the library (its file name without .yaml)")
    if parent == Path(DEFAULTS_FILE).stem:
        raise KnotError(f"'extends: {parent}' names the defaults file; every knot starts from it already, and it "
                        "is not a knot", file=shown, line=marks.get(("extends",)), where="extends",
                        fix="remove the 'extends:' key, or name a knot in the library")
    if parent in seen + (path.stem,):
        raise KnotError("'extends' makes a cycle: " + " → ".join(seen + (path.stem, parent)), file=shown,
                        line=marks.get(("extends",)), where="extends", fix="remove one of the 'extends:' keys")
    parent_path = knots_dir / f"{parent}.yaml"
    if not parent_path.exists():
        raise KnotError(f"'extends' names {parent!r}, but {display_path(parent_path)} does not exist",
                        file=shown, line=marks.get(("extends",)), where="extends",
                        fix="check the name with `knotfix list`")
    base, _, base_origins = _load_with_extends(parent_path, knots_dir, seen + (path.stem,), sources)
    base = {k: v for k, v in base.items() if k not in ("name", "extends")}
    inherited = {p: o for p, o in base_origins.items()
                 if p and p[0] not in ("name", "extends") and not _overridden(raw, p)}
    return deep_merge(base, raw), marks, {**inherited, **origins}


def _inside(path: Path, folder: Path) -> bool:
    try:
        Path(path).resolve().relative_to(Path(folder).resolve())
        return True
    except (ValueError, OSError, RuntimeError):  # outside, or a path that cannot be resolved (a symlink loop)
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


def _spec_from(d: dict, shown: str, path: Path, knots_dir: Path, marks: dict, sources=None) -> KnotSpec:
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
        try:
            found = photo_path.is_file()
        except (OSError, ValueError):
            found = False
        if not found:
            raise KnotError(f"the photo {display_path(photo_path)} does not exist (or is not a file)",
                            where="source.photo", fix="put the photo there, correct the path (relative to the "
                                                      "knot file), or drop the photo: key")
        if sources is not None:
            sources.append(("isfile", str(photo_path)))
    tol_over = d.get("tolerance", {})
    tolerance = Tolerance(**{k: float(v) for k, v in tol_over.items()})
    if not math.isfinite(source["mm_per_px"]):
        raise KnotError("mm_per_px is not finite", where="source.mm_per_px")
    return KnotSpec(
        name=d["name"], title=d["title"], derivation=d["derivation"], file=shown,
        mm_per_px=source["mm_per_px"], photo=photo, strands=strands, constraints=tuple(constraints),
        material=Material.from_mapping(d.get("material", {})), fixture=Fixture.from_mapping(d.get("fixture", {})),
        printer=Printer.from_mapping(d.get("printer", {})),
        tolerance=tolerance, extends=d.get("extends"), marks=marks, printing=Printing.from_mapping(d.get("printing", {})),
    )
