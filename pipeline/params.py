"""Parameters: the one tolerance object and the per-knot build parameters.

Every length is in millimetres and says so in its name. :class:`Tolerance` is the
single place where numerical and manufacturing tolerances live; each field says why
it has its value. Knot files may override its fields under ``tolerance:``.
"""

from __future__ import annotations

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
