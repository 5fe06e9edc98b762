"""Printed drive parts made of prisms: the plan regions (shapely, mm) extruded and placed.

Every drive part prints lying on its base at the origin; its assembly transform moves
it back to where it stands. All lengths in mm.
"""

from __future__ import annotations

from pipeline.artifacts import Part

COLOURS = {"base-plate": "#c9c9c9", "slider": "#d9822b", "collar": "#d9822b", "coupler": "#2e6b30",
           "crank": "#1f3b73", "cam-plate": "#1f3b73", "motor-mount": "#7a7a7a", "leg": "#9a9a9a",
           "carrier": "#d9822b", "knob": "#1f3b73", "spacer": "#b0b0b0", "pinion": "#1f3b73", "guide": "#7a7a7a"}


def circle(c, r, segments=64):
    """A ``segments``-gon of radius r (mm) about c, as a shapely Polygon."""
    from shapely.geometry import Polygon

    from pipeline.geom import solid as so

    return Polygon(so.circle(c, r, segments))


def centred(region):
    """``region`` moved so its bounding box starts at the origin, and the move."""
    from shapely import affinity

    x0, y0, _, _ = region.bounds
    return affinity.translate(region, -x0, -y0), (x0, y0)


def placed_part(name, role, region, thickness: float, assembly_z: float) -> Part:
    """A prism part printed at the origin; its assembly transform moves it back."""
    from pipeline.geom import solid as so

    local, (dx, dy) = centred(region)
    solid = so.prism([local], 0.0, thickness)
    v, t = so.arrays(solid)
    return _part(name, role, v, t, (dx, dy, assembly_z))


def footed_part(name, role, base, base_t: float, columns, height: float, assembly_z: float) -> Part:
    """A part printed foot down: ``base`` (a plan region) ``base_t`` thick, and ``columns``
    (regions) rising from 0.5 mm inside it to ``height`` above it; in the assembly the
    base's underside stands at ``assembly_z``."""
    from shapely import affinity

    from pipeline.geom import solid as so

    local, (dx, dy) = centred(base)
    pieces = [so.prism([local], 0.0, base_t)]
    pieces += [so.prism([affinity.translate(c, -dx, -dy)], base_t - 0.5, base_t + height) for c in columns]
    v, t = so.arrays(so.union(pieces))
    return _part(name, role, v, t, (dx, dy, assembly_z))


def _part(name, role, v, t, translate) -> Part:
    from pipeline.geom import solid as so

    move = so.transform_matrix(translate=translate)
    return Part(name=name, role=role, colour=COLOURS[role], vertices=v, triangles=t,
                assembly_transform=tuple(tuple(round(float(x), 9) for x in row) for row in move),
                removal_order=0, moves=(), piece=name)
