"""Parameters: the one tolerance object and the per-knot build parameters.

Every length is in millimetres and says so in its name. :class:`Tolerance` is the
single place where numerical and manufacturing tolerances live; each field says why
it has its value. Knot files may override its fields under ``tolerance:``.

:class:`Material`, :class:`Fixture`, :class:`Printer` and :class:`Printing` are the knot
file's parameter groups, frozen and typed; their defaults are ``knots/defaults.yaml``'s
(a test holds the two equal), which the loader merges under every knot file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class Tolerance:
    """Every tolerance the pipeline uses, in mm or degrees.

    Attributes
    ----------
    geom_eps_mm : float
        Coordinates closer than this are the same point. Traced coordinates carry
        about 0.1 px (≈ 0.03 mm at 0.25 mm/px) of rounding; 1e-6 mm is far below
        that and far above float64 noise at fixture sizes (~1e-13 mm).
    vertex_gap_mm : float
        A crossing nearer than this to a polyline vertex counts as "on the vertex":
        the drawing would then not be a regular projection to the eye, and a
        perturbation could add or drop the crossing. 0.05 mm ≈ 0.2 px at 0.25 mm/px.
    point_gap_mm : float
        Two crossings nearer than this are one point where three or more strands
        meet (not a regular projection).
    min_crossing_angle_deg : float
        Shallower crossings are rejected: they are nearly tangencies, which a
        channel cannot reproduce (the two channels would merge over a long run).
    clearance_mm : float
        Gap of every sliding fit and between the string and what it must not touch
        (DESIGN §5 default 0.3 mm, a typical FDM fit).
    min_wall_mm : float
        The thinnest wall or feature a part may have (DESIGN §5 default 1.2 mm,
        three 0.4 mm extrusion lines); at least ``printer.nozzle_mm``.
    dense_spacing_mm : float
        A strand whose median point spacing is below this is a *dense trace* (an SVG
        import, a fine hand trace) and is simplified before the checks
        (:mod:`pipeline.geom.simplify`). 0.25 mm is five vertex gaps: with points that
        close, most crossings lie within ``vertex_gap_mm`` of a point and no edit can
        move them clear. The library's traces are 0.95–1.8 mm apart and are never
        simplified. 0 turns simplification off.
    simplify_mm : float
        A dense trace is simplified so that no traced point lies farther than this
        from the simplified line: 0.02 mm, 1/175 of the default 3.5 mm string and
        1/25 of the thinnest one the schema allows, below the tracing's own rounding.
    """

    geom_eps_mm: float = 1e-6
    vertex_gap_mm: float = 0.05
    point_gap_mm: float = 0.05
    min_crossing_angle_deg: float = 20.0
    clearance_mm: float = 0.3
    min_wall_mm: float = 1.2
    dense_spacing_mm: float = 0.25
    simplify_mm: float = 0.02

    @classmethod
    def field_names(cls):
        return tuple(f.name for f in fields(cls))

    def to_dict(self):
        return {name: getattr(self, name) for name in self.field_names()}


# ------------------------------------------------------------------ parameter groups


class _Group(Mapping):
    """A parameter group: a frozen dataclass read by attribute (``fixture.channel_mm``).

    It is also a read-only mapping of the keys that are set (an optional key left None
    is absent), so ``fixture.get("bend_radius_mm", default)`` reads an optional key and
    ``to_dict()`` is the group as the knot file gives it (its cache fingerprint)."""

    def _present(self) -> tuple:
        return tuple(f.name for f in fields(self) if getattr(self, f.name) is not None)

    def __getitem__(self, key):
        if key not in self._present():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._present())

    def __len__(self) -> int:
        return len(self._present())

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in self._present()}

    @classmethod
    def field_names(cls):
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, values):
        """The group from a validated mapping (``pipeline.schema``: known keys only)."""
        return cls(**dict(values))


@dataclass(frozen=True, eq=False)
class Material(_Group):
    """``material:`` — the string.

    Attributes
    ----------
    string_diameter_mm : float
        The cord (thesis: nylon and yarn cords of 3–4 mm).
    friction_mu : float
        Effective string-on-rod friction, rods on bearings (the capstan estimate).
    """

    string_diameter_mm: float = 3.5
    friction_mu: float = 0.1


@dataclass(frozen=True, eq=False)
class Fixture(_Group):
    """``fixture:`` — what is built (knots/defaults.yaml explains each key; DESIGN §2).

    Attributes
    ----------
    arrangement : str
        ``four-piece`` | ``six-piece`` | ``spool`` | ``auto``.
    tightening : str
        ``none`` | ``sliders`` | ``tilted``.
    tight : str
        ``traced`` (the photo's geometry) | ``reduce`` (ReduceRopeLength, thesis §4.3.3).
    channel_mm, rod_diameter_mm, rod_height_mm, slider_carriage_mm, spool_diameter_mm : float
        Channel side (§4.1: 7–8 mm best), the bought rod, its free length above the base,
        a slider carriage's footprint, the threading plan's spool.
    slider_diameter_mm, slider_length_mm, bend_radius_mm : float or None
        The leading slider (default: a ball halfway between string and channel) and the
        least bend (default 0.8 channel); None: the default (:class:`pipeline.arrangement.block.Block`).
    air_inlets : str
        ``auto`` | ``on`` | ``off``: extra air inlets (thesis Fig 4.2).
    air_inlet_spacing_mm : float
        One extra air inlet per this much channel.
    min_tension_ratio : float
        Below this share of the end tension a stationary rod is powered.
    drive, drive_shaft : str
        ``auto`` | ``passive`` | ``linkage`` | ``cam``; ``d-shaft-5`` | ``servo-horn``.
    base_thickness_mm, slider_height_mm, crank_pin_diameter_mm : float
        The drive's base plate, a carriage's height above it, the crank pins.
    end_tension_n : float
        The pull on each string end, N.
    slider_friction_mu : float
        A printed carriage on a printed plate.
    """

    arrangement: str = "auto"
    tightening: str = "sliders"
    tight: str = "traced"
    channel_mm: float = 7.5
    rod_diameter_mm: float = 6.0
    rod_height_mm: float = 60.0
    slider_carriage_mm: float = 9.0
    spool_diameter_mm: float = 20.0
    slider_diameter_mm: float | None = None
    slider_length_mm: float | None = None
    bend_radius_mm: float | None = None
    air_inlets: str = "auto"
    air_inlet_spacing_mm: float = 200.0
    min_tension_ratio: float = 0.25
    drive: str = "auto"
    drive_shaft: str = "d-shaft-5"
    base_thickness_mm: float = 6.0
    slider_height_mm: float = 8.0
    crank_pin_diameter_mm: float = 4.0
    end_tension_n: float = 2.0
    slider_friction_mu: float = 0.3


@dataclass(frozen=True, eq=False)
class Printer(_Group):
    """``printer:`` — the machine.

    Attributes
    ----------
    bed_mm : tuple of 3 float
        x, y, z build volume.
    nozzle_mm : float
        Nozzle width: the least wall (``Tolerance.min_wall_mm``) is at least one.
    hole_compensation_mm : float
        Every hole for a bought part is cut this much wider (:mod:`pipeline.fits`).
    """

    bed_mm: tuple = (250.0, 210.0, 210.0)
    nozzle_mm: float = 0.4
    hole_compensation_mm: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "bed_mm", tuple(self.bed_mm))
        object.__setattr__(self, "hole_compensation_mm", float(self.hole_compensation_mm))


@dataclass(frozen=True, eq=False)
class Printing(_Group):
    """``printing:`` — every part's print settings and the sheet's estimates
    (:mod:`pipeline.sheet.bom`).

    Attributes
    ----------
    filament : str
    layer_height_mm, infill_percent, filament_diameter_mm, density_g_cm3, speed_mm_s : float
        The average extrusion speed fits PrusaSlicer 2.5 over perimeters, infill and travel.
    perimeters, top_layers, bottom_layers : int
    """

    filament: str = "PLA"
    layer_height_mm: float = 0.2
    perimeters: int = 3
    infill_percent: float = 20.0
    filament_diameter_mm: float = 1.75
    density_g_cm3: float = 1.24
    top_layers: int = 5
    bottom_layers: int = 4
    speed_mm_s: float = 27.0


GROUPS = {"material": Material, "fixture": Fixture, "printer": Printer, "printing": Printing}
