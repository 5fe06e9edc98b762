"""The block's named dimensions: heights, bend radius and leading slider (mm).

:class:`Block` names every dimension the arrangement's modules share (they take it as
``dim``). The block's section, drawn in :mod:`pipeline.arrangement.stage`: floor f below
the bottom layer's channel (its centreline at zb), the bottom piece's top h1 = zb + R, the
middle slab of thickness m up to h2, the top layer's channel at zt = h2 + R and the block's
top H = zt + c/2 + f; R the bends' centreline radius. Heights are on the grid
(:mod:`pipeline.geom.grid`), so the block, its layers and every boolean agree exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

STRIP_MM = 12.0  # width of each x-margin holding bolts and ribs
DELTA = 0.5  # voids overshoot the faces they open through, mm


@dataclass(frozen=True)
class Block:
    """The arrangement block's dimensions, all in mm (module docstring).

    Attributes
    ----------
    c, s : float
        Channel width (square section) and string diameter.
    wall, clr : float
        ``tolerance.min_wall_mm`` and ``tolerance.clearance_mm``.
    R : float
        The bends' centreline radius: ``fixture.bend_radius_mm`` (default 0.8 c), at least
        the leading slider's least radius ``r_slider`` and c/2 + 0.5, on the grid.
    r_slider, slider_d, slider_l : float
        The least bend radius the leading slider passes (:func:`pipeline.geom.channel.slider_min_radius`),
        its diameter (default (c + s)/2) and length (default its diameter: a ball).
    f, m : float
        Floor under (over) a layer's channel, 2 walls; the middle slab's thickness, 3 walls.
    zb, h1, h2, zt, H : float
        Heights above the block's base: the bottom layer's centreline, the bottom piece's
        top, the middle slab's top, the top layer's centreline, the block's top.
    lift, drop : float
        How far the top pieces rise and the bottom pieces drop before any slides
        (R + c/2 + 1: clear of the bends and the string).
    """

    c: float
    s: float
    wall: float
    clr: float
    R: float
    r_slider: float
    slider_d: float
    slider_l: float
    f: float
    m: float
    zb: float
    h1: float
    h2: float
    zt: float
    H: float
    lift: float
    drop: float

    @classmethod
    def for_layout(cls, layout, material, fixture, tolerance) -> Block:
        """The block for ``layout.channel_mm``, ``material.string_diameter_mm``, the
        fixture's slider and bend radius and the tolerance's wall and clearance; raises
        ValueError when the slider is not between the string and the channel in width."""
        from pipeline.geom.channel import slider_min_radius

        c = float(layout.channel_mm)
        s = float(material.string_diameter_mm)
        wall = tolerance.min_wall_mm
        d = float(fixture.get("slider_diameter_mm", (c + s) / 2))
        length = float(fixture.get("slider_length_mm", d))  # default: a ball (or a cylinder as long as wide)
        if not s < d < c:
            raise ValueError(f"the leading slider ({d:g} mm) must be wider than the string ({s:g} mm) and narrower "
                             f"than the channel ({c:g} mm)")
        r_slider = slider_min_radius(c, d, length)
        R = max(float(fixture.get("bend_radius_mm", 0.8 * c)), r_slider, c / 2 + 0.5)
        from pipeline.geom.grid import snap_float

        # heights on the grid, so the block, its layers and every boolean agree exactly
        R = snap_float(R)
        f, m = snap_float(2 * wall), snap_float(3 * wall)
        zb = snap_float(f + c / 2)
        h1 = zb + R
        h2 = h1 + m
        zt = h2 + R
        H = snap_float(zt + c / 2 + f)
        return cls(c=c, s=s, wall=wall, clr=tolerance.clearance_mm, R=R, r_slider=r_slider, slider_d=d,
                   slider_l=length, f=f, m=m, zb=zb, h1=h1, h2=h2, zt=zt, H=H,
                   lift=R + c / 2 + 1.0, drop=R + c / 2 + 1.0)
