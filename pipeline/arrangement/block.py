"""The block's named dimensions: heights, bend radius and leading slider (mm).

See :mod:`pipeline.arrangement.stage` for the block's section: floor f, the bottom
layer's channel at zb, the bottom piece's top h1, the middle slab's top h2, the top
layer's channel at zt and the block's top H; R the bends' centreline radius.
"""

from __future__ import annotations

STRIP_MM = 12.0  # width of each x-margin holding bolts and ribs
DELTA = 0.5  # voids overshoot the faces they open through, mm


def dimensions(layout, material, fixture, tolerance) -> dict:
    """Heights, bend radius and slider of the block (mm); see the module docstring."""
    from pipeline.geom.channel import slider_min_radius

    c = float(layout.channel_mm)
    s = float(material["string_diameter_mm"])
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
    return {"c": c, "s": s, "wall": wall, "clr": tolerance.clearance_mm, "R": R, "r_slider": r_slider, "slider_d": d, "slider_l": length,
            "f": f, "m": m, "zb": zb, "h1": h1, "h2": h2, "zt": zt, "H": H,
            "lift": R + c / 2 + 1.0, "drop": R + c / 2 + 1.0}
