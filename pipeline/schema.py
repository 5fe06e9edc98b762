"""The knot-file schema: every key, its type, unit and range, in one table.

The loader walks a parsed YAML tree against :data:`KNOT_SCHEMA`. A key's unit is in
its name (``_mm``, ``_deg``, ``_px``); the README's format section is written from
this table. Each check raises :class:`~pipeline.errors.KnotError` naming the key
path; the loader adds the file and line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from pipeline.errors import KnotError
from pipeline.params import Printer, Tolerance

NAME_RE = re.compile(r"^[a-z0-9][a-z0-9-]*$")
STRAND_ID_RE = re.compile(r"^[a-z0-9]+$")
# One visit of a Gauss code: label, over (+) or under (-), optional handedness
# r (right-handed, positive crossing) or l (left-handed, negative crossing).
VISIT_RE = re.compile(r"^([1-9][0-9]{0,8})([+-])([rl]?)$")  # labels 1 … 999999999


def path_text(path) -> str:
    """``("strands", 0, "points")`` → ``strands[0].points``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _number_text(value) -> str:
    """A number as text; a huge integer by its size (str() of a 5000-digit int raises)."""
    if isinstance(value, int) and value.bit_length() > 64:
        return f"a {int(value.bit_length() * 0.30103) + 1}-digit number"
    return f"{value}"


# Characters no knot text may hold: C0/C1 controls (but tab and newlines), lone surrogates
# (they cannot be written as UTF-8) and the two XML non-characters (the previews are SVG).
CONTROL_RE = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufffe\uffff]")


def _type_name(value) -> str:
    if value is None:
        return "nothing (null)"
    return {bool: "a boolean", int: "a number", float: "a number", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)


@dataclass(frozen=True)
class Num:
    """A finite number in [lo, hi] (an absurd value is an error, not a clamp)."""

    lo: float
    hi: float
    unit: str = ""
    integer: bool = False
    why: str = ""  # why the range is what it is (then the fix says so)

    def check(self, value, path):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise KnotError(f"expected a number{self._unit()}, got {_type_name(value)}",
                            where=path_text(path), fix=f"write a plain number{self._unit()}, e.g. {self._example()}")
        if isinstance(value, float) and not math.isfinite(value):
            raise KnotError(f"{value} is not a finite number", where=path_text(path),
                            fix=f"give a real value between {self.lo} and {self.hi}{self._unit()}")
        if self.integer and int(value) != value:
            raise KnotError(f"expected a whole number, got {value}", where=path_text(path))
        if not (self.lo <= value <= self.hi):  # exact for integers of any size (no float conversion)
            fix = f"{self.why}: give a value in [{self.lo}, {self.hi}]" if self.why else \
                "check the unit (the key name says it) and the value"
            raise KnotError(f"{_number_text(value)}{self._unit()} is outside the sensible range "
                            f"[{self.lo}, {self.hi}]", where=path_text(path), fix=fix)
        return float(value) if not self.integer else int(value)

    def _unit(self):
        return f" in {self.unit}" if self.unit else ""

    def _example(self):
        return repr(self.lo if self.lo > 0 else (self.lo + self.hi) / 2)


@dataclass(frozen=True)
class Str:
    pattern: re.Pattern | None = None
    hint: str = ""
    choices: tuple = ()
    nonempty: bool = False

    def check(self, value, path):
        if not isinstance(value, str):
            raise KnotError(f"expected a string, got {_type_name(value)}", where=path_text(path),
                            fix=self.hint or "quote the value")
        bad = CONTROL_RE.search(value)
        if bad:
            raise KnotError(f"the text holds the control character U+{ord(bad.group()):04X} at position "
                            f"{bad.start() + 1}", where=path_text(path),
                            fix="remove it (a YAML escape such as \\x07 or \\u0000 writes one)")
        if self.nonempty and not value.strip():
            raise KnotError("the text is empty", where=path_text(path), fix=self.hint or "write a value or drop the key")
        if self.choices and value not in self.choices:
            raise KnotError(f"{value!r} is not one of {', '.join(self.choices)}", where=path_text(path),
                            fix=f"use one of: {', '.join(self.choices)}")
        if self.pattern is not None and not self.pattern.fullmatch(value):
            raise KnotError(f"{value!r} is not allowed here", where=path_text(path), fix=self.hint)
        return value


@dataclass(frozen=True)
class ListOf:
    item: object
    min_len: int = 0
    max_len: int = 10**6
    exact_len: int | None = None

    def check(self, value, path):
        if not isinstance(value, list):
            raise KnotError(f"expected a list, got {_type_name(value)}", where=path_text(path),
                            fix="write a YAML list: [a, b, ...] or one '- item' per line")
        if self.exact_len is not None and len(value) != self.exact_len:
            raise KnotError(f"expected {self.exact_len} entries, got {len(value)}", where=path_text(path),
                            fix=f"give exactly {self.exact_len} entries here")
        if len(value) < self.min_len:
            raise KnotError(f"expected at least {self.min_len} entries, got {len(value)}", where=path_text(path),
                            fix=f"give at least {self.min_len} entries here")
        if len(value) > self.max_len:
            raise KnotError(f"expected at most {self.max_len} entries, got {len(value)}", where=path_text(path),
                            fix=f"give at most {self.max_len} entries here")
        return [self.item.check(v, path + (i,)) for i, v in enumerate(value)]


@dataclass(frozen=True)
class Map:
    """A mapping with known keys; unknown keys are errors (with a suggestion)."""

    keys: dict
    required: tuple = ()
    doc: dict = field(default_factory=dict)

    def check(self, value, path):
        if not isinstance(value, dict):
            raise KnotError(f"expected a mapping (key: value), got {_type_name(value)}", where=path_text(path),
                            fix="write one 'key: value' per line, indented under it, or {key: value, ...}")
        for key in value:
            if key not in self.keys:
                raise KnotError(f"unknown key {key!r}", where=path_text(path + (key,)),
                                fix=_suggest(key, self.keys))
        for key in self.required:
            if key not in value:
                raise KnotError(f"missing required key {key!r}", where=path_text(path),
                                fix=f"add '{key}:' here")
        return {k: self.keys[k].check(v, path + (k,)) for k, v in value.items()}


@dataclass(frozen=True)
class OneOf:
    """A mapping that must match exactly one of several shapes, told apart by a key."""

    shapes: dict  # discriminating key -> Map

    def check(self, value, path):
        if not isinstance(value, dict):
            raise KnotError(f"expected a mapping, got {_type_name(value)}", where=path_text(path),
                            fix="write the entry as {key: value, ...}, e.g. {stationary: [\"5\"]}")
        for key, shape in self.shapes.items():
            if key in value:
                return shape.check(value, path)
        raise KnotError("cannot tell what kind of entry this is", where=path_text(path),
                        fix="an entry has one of the keys: " + ", ".join(self.shapes))


def _suggest(key, known) -> str:
    import difflib

    close = difflib.get_close_matches(str(key), list(known), n=1)
    base = "known keys here: " + ", ".join(sorted(known))
    return (f"did you mean {close[0]!r}? " if close else "") + base


PX = Num(-1e6, 1e6, "px")
POINT = ListOf(PX, exact_len=2)
VISIT = Str(re.compile(r"^[1-9][0-9]{0,8}[+-]$"), hint="a crossing visit like \"4+\" (label, then + over or - under)")

STRAND = Map(
    {"id": Str(STRAND_ID_RE, hint="strand ids are lower-case letters/digits, e.g. a"),
     "points": ListOf(POINT, min_len=2, max_len=100_000),
     "gauss": Str(hint='write the code as a string: "1+ 2- 3+ 1- 2+ 3-"')},
    required=("id", "points", "gauss"))

CONSTRAINT = OneOf({
    "length_mm": Map({"from": VISIT, "to": VISIT, "length_mm": Num(1.0, 10_000.0, "mm")},
                     required=("from", "to", "length_mm")),
    "stationary": Map({"stationary": ListOf(Str(re.compile(r"^[1-9][0-9]{0,8}$"),
                                                hint="name crossings by label, e.g. \"5\""), min_len=1)},
                      required=("stationary",)),
})

# Ranges that follow from what the numbers mean; every other tolerance is a length in [0, 50] mm.
_TOLERANCE_RANGES = {
    "geom_eps_mm": Num(1e-12, 0.01, "mm", why="points this close are one point: keep it far below the tracing's "
                                               "precision (0.03 mm)"),
    "vertex_gap_mm": Num(1e-9, 5.0, "mm"),
    "point_gap_mm": Num(1e-9, 5.0, "mm"),
    "min_crossing_angle_deg": Num(10.0, 90.0, "degrees",
                                  why="a crossing shallower than 10° is nearly a tangency, which no channel holds "
                                      "apart"),
    "dense_spacing_mm": Num(0.0, 1.0, "mm", why="traces with points closer than this are simplified; 0 turns it off"),
    "simplify_mm": Num(0.001, 0.1, "mm", why="a simplified trace must stay far closer to the tracing than the "
                                             "string's diameter"),
}
TOLERANCE = Map({name: _TOLERANCE_RANGES.get(name) or Num(0.0, 90.0 if name.endswith("_deg") else 50.0,
                                                          "degrees" if name.endswith("_deg") else "mm")
                 for name in Tolerance.field_names()})

KNOT_SCHEMA = Map(
    {
        "name": Str(NAME_RE, hint="lower-case letters, digits and '-', equal to the file name"),
        "title": Str(),
        "derivation": Str(hint="say where the Gauss code comes from and how it was read"),
        "extends": Str(NAME_RE, hint="the name of another knot in knots/"),
        "source": Map({"photo": Str(hint="a path inside knots/, e.g. photos/overhand.jpg", nonempty=True),
                       "mm_per_px": Num(1e-4, 10.0, "mm per px")}, required=("mm_per_px",)),
        "strands": ListOf(STRAND, min_len=1, max_len=64),
        "constraints": ListOf(CONSTRAINT),
        "material": Map({"string_diameter_mm": Num(0.5, 20.0, "mm"),
                         "friction_mu": Num(0.0, 2.0, "(dimensionless)")}),
        "fixture": Map({
            "arrangement": Str(choices=("auto", "four-piece", "six-piece", "spool")),
            "tightening": Str(choices=("none", "sliders", "tilted")),
            "tight": Str(choices=("traced", "reduce")),
            "channel_mm": Num(2.0, 30.0, "mm"),
            "rod_diameter_mm": Num(1.0, 30.0, "mm"),
            "rod_height_mm": Num(5.0, 500.0, "mm"),
            "slider_carriage_mm": Num(2.0, 100.0, "mm"),
            "spool_diameter_mm": Num(2.0, 200.0, "mm"),
            "slider_diameter_mm": Num(1.0, 30.0, "mm"),
            "slider_length_mm": Num(1.0, 60.0, "mm"),
            "bend_radius_mm": Num(1.0, 100.0, "mm"),
            "air_inlets": Str(choices=("auto", "on", "off")),
            "air_inlet_spacing_mm": Num(20.0, 2000.0, "mm"),
            "min_tension_ratio": Num(0.0, 1.0, "(fraction of the end tension)"),
            "drive": Str(choices=("auto", "passive", "linkage", "cam")),
            "drive_shaft": Str(choices=("d-shaft-5", "servo-horn")),
            "base_thickness_mm": Num(3.0, 30.0, "mm"),
            "slider_height_mm": Num(3.0, 50.0, "mm"),
            "crank_pin_diameter_mm": Num(2.0, 12.0, "mm"),
            "end_tension_n": Num(0.05, 100.0, "N"),
            "slider_friction_mu": Num(0.0, 2.0, "(dimensionless)"),
        }),
        "printer": Map({"bed_mm": ListOf(Num(20.0, 2000.0, "mm"), exact_len=3),
                        "nozzle_mm": Num(0.1, 2.0, "mm", why="printer nozzles are 0.1 to 2 mm wide"),
                        "hole_compensation_mm": Num(-0.5, 1.0, "mm", why="printed holes come out 0–0.5 mm small")}),
        "printing": Map({
            "filament": Str(nonempty=True, hint="name the material, e.g. PLA"),
            "layer_height_mm": Num(0.04, 1.0, "mm"),
            "perimeters": Num(1, 10, "(lines)", integer=True),
            "infill_percent": Num(0.0, 100.0, "%"),
            "filament_diameter_mm": Num(1.0, 3.5, "mm"),
            "density_g_cm3": Num(0.5, 3.0, "g/cm³"),
            "speed_mm_s": Num(1.0, 500.0, "mm/s", why="an average extrusion speed"),
            "top_layers": Num(0, 50, "(layers)", integer=True),
            "bottom_layers": Num(0, 50, "(layers)", integer=True),
        }),
        "tolerance": TOLERANCE,
    },
    required=("name", "title", "derivation", "source", "strands"),
)

# Keys the defaults file may set (a subset of the knot schema).
DEFAULTS_SCHEMA = Map({k: KNOT_SCHEMA.keys[k] for k in ("material", "fixture", "printer", "tolerance", "printing")})

# Parameters the stages need; knots/defaults.yaml normally supplies them all.
REQUIRED_PARAMS = (
    ("material", "string_diameter_mm"),
    ("fixture", "arrangement"), ("fixture", "tightening"), ("fixture", "channel_mm"), ("fixture", "rod_diameter_mm"),
    ("fixture", "rod_height_mm"), ("fixture", "slider_carriage_mm"), ("fixture", "drive"), ("fixture", "drive_shaft"),
    ("fixture", "base_thickness_mm"), ("fixture", "slider_height_mm"), ("fixture", "crank_pin_diameter_mm"),
    ("fixture", "end_tension_n"), ("fixture", "slider_friction_mu"), ("material", "friction_mu"),
    ("printer", "bed_mm"),
    ("printing", "filament"), ("printing", "layer_height_mm"), ("printing", "perimeters"),
    ("printing", "infill_percent"), ("printing", "filament_diameter_mm"), ("printing", "density_g_cm3"),
    ("printing", "speed_mm_s"), ("printing", "top_layers"), ("printing", "bottom_layers"),
)


def check_relations(d: dict, given=frozenset()) -> None:
    """Ranges that follow from other fields (after :data:`KNOT_SCHEMA` checked each one).

    ``given`` holds the key paths (``material.string_diameter_mm``) the knot file or its
    parents set; the error points at the one of them the user should change.
    """
    tol = d.get("tolerance", {})
    nozzle = d.get("printer", {}).get("nozzle_mm", Printer.nozzle_mm)
    wall = tol.get("min_wall_mm", Tolerance.min_wall_mm)
    if wall < nozzle:
        where = _pick(given, "tolerance.min_wall_mm", "printer.nozzle_mm")
        raise KnotError(f"a {wall:g} mm wall is thinner than one nozzle width (printer.nozzle_mm = {nozzle:g} mm): "
                        "no printer can make it", where=where,
                        fix=f"raise tolerance.min_wall_mm to at least {nozzle:g} mm (the default 1.2 mm is three "
                            "0.4 mm lines), or set printer.nozzle_mm to your printer's finer nozzle")
    material, fixture = d.get("material", {}), d.get("fixture", {})
    if "string_diameter_mm" in material and "channel_mm" in fixture:
        string, channel = material["string_diameter_mm"], fixture["channel_mm"]
        clearance = tol.get("clearance_mm", Tolerance.clearance_mm)
        need = string + 2.0 * clearance
        if channel < need:
            where = _pick(given, "material.string_diameter_mm", "fixture.channel_mm", "tolerance.clearance_mm")
            advice = {"material.string_diameter_mm": f"use a string of at most {channel - 2 * clearance:g} mm "
                                                     "(material.string_diameter_mm)",
                      "fixture.channel_mm": f"raise fixture.channel_mm to at least {need:g} mm",
                      "tolerance.clearance_mm": f"lower tolerance.clearance_mm to at most "
                                                f"{max(0.0, (channel - string) / 2):g} mm"}
            others = [text for key, text in advice.items() if key != where]
            raise KnotError(f"a {channel:g} mm channel cannot hold a {string:g} mm string with {clearance:g} mm "
                            f"clearance on each side: it needs at least string + 2 × clearance = {need:g} mm",
                            where=where, fix=f"{advice[where]} (or {others[0]}, or {others[1]})")


def _pick(given, *keys) -> str:
    """The first of ``keys`` the knot file sets, else the first."""
    return next((k for k in keys if k in given), keys[0])
