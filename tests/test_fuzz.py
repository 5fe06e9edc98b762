"""A fuzzer over the knot library (issue #12): no mutant of a valid knot file crashes knotfix.

Each example takes one of the library's files (a knot, or ``defaults.yaml``) and
mutates it one to three times — bytes (flips, control characters, invalid UTF-8,
cuts), YAML features (anchors, aliases, tags, documents, merge keys, deep nesting),
the parsed tree (a value replaced by another type or an absurd number, keys dropped
or added, re-dumped in flow or block style), the parameters (material, fixture,
printer, tolerance: values inside their ranges, at the edges and just past them) and
the drawing itself (points moved onto others, repeated, dropped, resampled densely; Gauss
tokens swapped or re-signed). It then runs, in
process, what ``knotfix check`` runs first: the loader and the schema, the root
fingerprints the runner takes, and the ``diagram`` stage (``rods`` and ``layout`` would
cost seconds per valid mutant). Every run must pass or raise the project's own
:class:`~pipeline.errors.KnotError` (exit status 2); any other exception fails the test.

The budget is fixed so that CI is repeatable: ``FUZZ_EXAMPLES`` examples from seed
``FUZZ_SEED``, each under a deadline. ``make fuzz`` runs a larger budget from a random
seed, which it prints; ``KNOTFIX_FUZZ_SEED`` and ``KNOTFIX_FUZZ_EXAMPLES`` set them. A
failure it finds becomes a case in ``tests/bad/``.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

from conftest import KNOTS
from pipeline import dag
from pipeline.diagram import diagram
from pipeline.errors import KnotError
from pipeline.loader import load_knot
from pipeline.runner import roots_of
from pipeline.schema import KNOT_SCHEMA, ListOf, Num, Str

FUZZ_SEED = int(os.environ.get("KNOTFIX_FUZZ_SEED", "20261217"))
FUZZ_EXAMPLES = int(os.environ.get("KNOTFIX_FUZZ_EXAMPLES", "250"))
DEADLINE_MS = 10_000  # one example: ~10 ms to 0.5 s, a 30k-point dense mutant ~2 s; generous for a shared CI machine

FILES = sorted(p.name for p in KNOTS.glob("*.yaml"))
TEXTS = {name: (KNOTS / name).read_bytes() for name in FILES}
# libyaml's loader and dumper when PyYAML has them: the pure-Python ones cost ~0.3 s per example.
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
PARSED = {name: yaml.load(TEXTS[name], Loader=LOADER) for name in FILES}
KNOT_NAMES = [n[:-5] for n in FILES if n != "defaults.yaml"]
CHILDREN = {n[:-5]: [c[:-5] for c in FILES if (PARSED[c] or {}).get("extends") == n[:-5]] for n in FILES}

# ------------------------------------------------------------------------ values

NASTY_NUMBERS = [0, -0.0, 1e-300, -1, 10**400, -(10**400), 2**64, float("nan"), float("inf"), float("-inf"), 1e308,
                 0.4, 10, 20, 30, 1e-4, 1e6, 5e-7]
NASTY_TEXT = ["", " ", "\x00", "\x07", "\x1b[31m", "\ud800", "\ufffe", "a\nb", "é", "1+", "1-r", "2+l", "99999+",
              "1+ 1-", "auto", "six-piece", "spool", "none", "tilted", "reduce", "defaults", "overhand", "../x",
              "/etc/passwd", "photos/x.jpg", "~", "null", "- x", "{a: 1}", "&a", "*a", "!!python/name:os.system",
              "1" * 60 + "+"]

leaf = st.one_of(
    st.none(), st.booleans(), st.sampled_from(NASTY_NUMBERS), st.sampled_from(NASTY_TEXT),
    st.integers(min_value=-(10**30), max_value=10**30), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12))
values = st.recursive(leaf, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                    st.dictionaries(st.one_of(st.text(max_size=8), st.integers()),
                                                                    inner, max_size=3)), max_leaves=8)
KEYS = ["name", "title", "derivation", "extends", "source", "mm_per_px", "photo", "strands", "id", "points", "gauss",
        "constraints", "from", "to", "length_mm", "stationary", "material", "string_diameter_mm", "friction_mu",
        "fixture", "arrangement", "tightening", "tight", "channel_mm", "rod_diameter_mm", "printer", "bed_mm",
        "nozzle_mm", "tolerance", "min_wall_mm", "min_crossing_angle_deg", "clearance_mm", "vertex_gap_mm",
        "geom_eps_mm", "point_gap_mm", "dense_spacing_mm", "simplify_mm", "<<", "titel", 0, True, None]


# --------------------------------------------------------------------- mutations


def _paths(node, path=()):
    """Every (path) into a parsed tree, the root included."""
    out = [path]
    if isinstance(node, dict):
        for k, v in node.items():
            out.extend(_paths(v, path + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.extend(_paths(v, path + (i,)))
    return out


def _get(node, path):
    for p in path:
        node = node[p]
    return node


def _editable(node, max_depth: int = 50, max_nodes: int = 300_000) -> bool:
    """True when the tree edits can walk ``node``: not too deep (they recurse) and not too
    big once aliases are expanded (a few nested aliases make 10^9 values). No recursion."""
    todo, seen = [(node, 1)], 0
    while todo:
        here, depth = todo.pop()
        seen += 1
        if depth > max_depth or seen > max_nodes:
            return False
        if isinstance(here, dict):
            todo.extend((v, depth + 1) for v in here.values())
        elif isinstance(here, list):
            todo.extend((v, depth + 1) for v in here)
    return True


def _copy(node):
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


@st.composite
def tree_mutation(draw, data):
    """Replace, drop or add something in the parsed tree."""
    data = _copy(data)
    paths = _paths(data)
    if draw(st.booleans()):  # half the time away from the points, which are most of the paths
        paths = [p for p in paths if "points" not in p] or paths
    path = paths[draw(st.integers(0, len(paths) - 1))]
    op = draw(st.sampled_from(["replace", "replace", "drop", "add", "duplicate", "number"]))
    if not path:
        return draw(values) if op == "replace" else data
    parent, key = _get(data, path[:-1]), path[-1]
    if op == "replace":
        parent[key] = draw(values)
    elif op == "drop":
        del parent[key]
    elif op == "add" and isinstance(parent, dict):
        parent[draw(st.sampled_from(KEYS))] = draw(values)
    elif op == "duplicate" and isinstance(parent, list):
        parent.insert(key, _copy(parent[key]))
    elif op == "number" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
        parent[key] = draw(st.sampled_from([lambda x: x * 10, lambda x: -x, lambda x: x + 1e-9, lambda x: 0,
                                            lambda x: x * 1e6, lambda x: x / 3]))(parent[key])
    return data


@st.composite
def drawing_mutation(draw, data):
    """Geometry and code edits that keep the file well-formed (the diagram's checks)."""
    data = _copy(data)
    strands = data.get("strands") if isinstance(data, dict) else None
    if not isinstance(strands, list) or not strands:
        return data
    s = strands[draw(st.integers(0, len(strands) - 1))]
    if not isinstance(s, dict):
        return data
    pts, code = s.get("points"), s.get("gauss")
    if not isinstance(pts, list) or len(pts) < 3 or not isinstance(code, str):
        return data
    i = draw(st.integers(1, len(pts) - 2))
    op = draw(st.sampled_from(["onto-next", "onto-other", "nudge", "drop", "reverse", "swap-code", "flip-sign",
                               "hand", "relabel", "cut", "densify"]))
    if op == "densify":  # an SVG import or a fine hand trace: the simplification path
        import numpy as np

        from pipeline.geom.polyline import resample

        try:
            arr = np.array(pts, dtype=float)
            step = draw(st.sampled_from([0.3, 0.7, 1.0, 2.0]))
            dense = np.round(resample(arr, step), draw(st.integers(0, 2)))
        except (ValueError, TypeError):
            return data
        if len(dense) <= 30_000:
            s["points"] = dense.tolist()
    elif op == "onto-next":
        pts[i] = list(pts[i + 1])
    elif op == "onto-other":
        pts[i] = list(pts[draw(st.integers(0, len(pts) - 1))])
    elif op == "nudge":
        d = draw(st.sampled_from([1e-9, 1e-4, 0.05, 1.0, 40.0, 400.0]))
        pts[i] = [pts[i][0] + d * draw(st.sampled_from([-1, 1])), pts[i][1] + d * draw(st.sampled_from([-1, 0, 1]))]
    elif op == "drop":
        del pts[i:i + draw(st.integers(1, max(1, len(pts) // 3)))]
    elif op == "reverse":
        pts.reverse()
    elif op == "cut":
        del pts[draw(st.integers(2, len(pts))):]
    else:
        tokens = code.split()
        if len(tokens) >= 2:
            a, b = draw(st.integers(0, len(tokens) - 1)), draw(st.integers(0, len(tokens) - 1))
            if op == "swap-code":
                tokens[a], tokens[b] = tokens[b], tokens[a]
            elif op == "flip-sign":
                tokens[a] = tokens[a].translate(str.maketrans("+-", "-+"))
            elif op == "hand":
                tokens[a] = tokens[a].rstrip("rl") + draw(st.sampled_from(["r", "l", ""]))
            else:
                tokens[a] = str(draw(st.integers(1, 40))) + tokens[a].lstrip("0123456789")
        s["gauss"] = " ".join(tokens)
    return data


PARAMS = [(group, key, spec) for group in ("material", "fixture", "printer", "tolerance")
          for key, spec in KNOT_SCHEMA.keys[group].keys.items()]


def _in_range(spec):
    """Values a parameter's schema entry accepts, its edges, and just past them."""
    if isinstance(spec, Num):
        lo, hi = spec.lo, spec.hi
        return st.one_of(st.floats(lo, hi), st.sampled_from([lo, hi, (lo + hi) / 2, lo * 0.999999 - 1e-12,
                                                             hi * 1.000001 + 1e-12]))
    if isinstance(spec, ListOf) and isinstance(spec.item, Num):
        return st.lists(_in_range(spec.item), min_size=spec.exact_len or 0, max_size=spec.exact_len or 3)
    if isinstance(spec, Str) and spec.choices:
        return st.sampled_from(spec.choices)
    return values


@st.composite
def param_mutation(draw, data):
    """Set a parameter (material, fixture, printer, tolerance) to a value in or at the edge of its range."""
    data = _copy(data)
    if not isinstance(data, dict):
        return data
    for _ in range(draw(st.integers(1, 3))):
        group, key, spec = draw(st.sampled_from(PARAMS))
        if not isinstance(data.get(group), dict):
            data[group] = {}
        data[group][key] = draw(_in_range(spec))
    return data


YAML_SNIPPETS = [b"&a ", b"*a ", b"*nope ", b"!!python/object/apply:os.system ", b"!!binary ", b"!!set ", b"!!omap ",
                 b"!!timestamp ", b"!!bool ", b"!!int ", b"!!float ", b"!!null ", b"!!str ", b"!foo ", b"! ", b"? ", b"<<: *a\n", b"---\n", b"...\n", b"%YAML 1.1\n",
                 b"%TAG ! tag:x,2000:\n", b"[" * 40 + b"]" * 40, b"x: " + b"[" * 600 + b"]" * 600 + b"\n", b"x: &r [*r]\n", b"x: &m {k: *m}\n", b"&x [*x]", b"&y {k: *y}", b"{", b"[", b"'", b'"',
                 b"|", b">", b"\t", b"- ", b": ", b"#", b"\xef\xbb\xbf", b"2024-01-01", b"2024-13-45", b"0x1F",
                 b"1_000", b"1:30:00", b".nan", b"-.inf", b"0o17", b"012", b"1" * 500, b"9" * 4400]


@st.composite
def byte_mutation(draw, data: bytes):
    """Bytes: flips, inserts (control characters, invalid UTF-8, YAML syntax), cuts, copies."""
    op = draw(st.sampled_from(["flip", "insert", "snippet", "snippet", "delete", "truncate", "copy"]))
    pos = draw(st.integers(0, len(data)))
    if op == "flip" and data:
        pos = min(pos, len(data) - 1)
        return data[:pos] + bytes([draw(st.integers(0, 255))]) + data[pos + 1:]
    if op == "insert":
        return data[:pos] + draw(st.binary(min_size=1, max_size=6)) + data[pos:]
    if op == "snippet":
        if draw(st.booleans()):  # at a line start: a new key or document line
            pos = data.rfind(b"\n", 0, pos) + 1
        return data[:pos] + draw(st.sampled_from(YAML_SNIPPETS)) + data[pos:]
    if op == "delete":
        return data[:pos] + data[pos + draw(st.integers(1, 200)):]
    if op == "truncate":
        return data[:pos]
    end = min(len(data), pos + draw(st.integers(1, 300)))
    return data[:pos] + data[pos:end] * draw(st.integers(2, 4)) + data[pos:]


def _dump(data, flow: bool) -> bytes:
    try:
        return yaml.dump(data, Dumper=DUMPER, sort_keys=False, default_flow_style=flow, allow_unicode=True,
                         width=100).encode()
    except UnicodeEncodeError:  # a lone surrogate: PyYAML's own emitter writes it as a \uD800 escape
        return yaml.dump(data, Dumper=yaml.SafeDumper, sort_keys=False, default_flow_style=flow, width=100).encode()


@st.composite
def mutants(draw):
    """(file name, mutated bytes, knot to load)."""
    file = draw(st.sampled_from(FILES))
    stem = file[:-5]
    load = draw(st.sampled_from(KNOT_NAMES)) if stem == "defaults" else \
        draw(st.sampled_from([stem] + CHILDREN.get(stem, [])))
    text, data, fresh = TEXTS[file], None, True
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["bytes", "tree", "drawing", "drawing", "params"]))
        if kind == "bytes":
            if data is not None:
                text, data = _dump(data, draw(st.booleans())), None
            text = draw(byte_mutation(text))
        else:
            if data is None and fresh:
                data = PARSED[file]
            elif data is None:
                try:
                    data = yaml.load(text, Loader=LOADER)
                except Exception:  # noqa: BLE001 — PyYAML itself crashes on some (e.g. !!timestamp x)
                    continue  # a byte mutant the reference parser cannot read: keep it as bytes
                if not _editable(data):  # keep a deep or alias-bombed mutant as bytes
                    data = None
                    continue
            mutate = {"tree": tree_mutation, "drawing": drawing_mutation, "params": param_mutation}[kind]
            data = draw(mutate(data))
        fresh = False
    if data is not None:
        try:
            text = _dump(data, draw(st.booleans()))
        except yaml.YAMLError:
            pass
    return file, text, load


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def run_one(sandbox: Path, file: str, text: bytes, load: str) -> str:
    """Load the mutant and run its diagram; 'ok' or 'error' (a KnotError); anything else raises."""
    knots = sandbox / "knots"
    shutil.rmtree(knots, ignore_errors=True)
    knots.mkdir()
    for name in FILES:
        (knots / name).write_bytes(TEXTS[name])
    (knots / file).write_bytes(text)
    try:
        spec = load_knot(load, knots)
        roots = roots_of(spec)
        for value in roots.values():  # what the runner fingerprints next
            dag.root_fingerprint(value)
        diagram(roots["knot"], roots["tolerance"])
    except KnotError as exc:
        text = exc.render()
        assert text.startswith("error: ") and exc.what, text
        return "refused by the loader or schema" if "spec" not in locals() else "refused by the diagram"
    return "passed the diagram"


@seed(FUZZ_SEED)
@settings(max_examples=FUZZ_EXAMPLES, deadline=DEADLINE_MS, database=None, print_blob=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
@given(mutant=mutants())
def test_no_mutant_crashes_the_loader_schema_or_diagram(sandbox, mutant):
    file, text, load = mutant
    event(run_one(sandbox, file, text, load))  # `pytest --hypothesis-show-statistics` shows the split


def test_library_files_pass_the_fuzz_harness(sandbox):
    """The harness itself: unmutated files load and draw."""
    for name in KNOT_NAMES:
        assert run_one(sandbox, f"{name}.yaml", TEXTS[f"{name}.yaml"], name) == "passed the diagram", name
