"""Part pictures for the parts list: vector projections of a part's STL, no GL.

Two orthographic views of the part as it lies on the bed, made from the written bytes:

* **plan** (looking down −z): the upward-facing triangles projected on (x, y), in
  ``BANDS`` height bands by each triangle's highest corner, drawn from the lowest band
  to the highest and lighter with height, so grooves, pockets and bosses read as a
  height map (the visible surface from above is the highest upward face);
* **front** (looking along +y): the silhouette of the triangles facing −y on (x, z).

Projection along an axis drops a coordinate, so no arithmetic touches the STL's float32
values before the union (Clipper2's, in manifold's ``CrossSection``: integer arithmetic
on the coordinates scaled to its fixed precision, exact on shared corners), and the drawn
coordinates are rounded to 0.01 pt: the pictures do not depend on the CPU. All lengths
in mm. A picture is a list of rings, (n, 2) arrays: outlines counter-clockwise, holes
clockwise, drawn with the even-odd rule.
"""

from __future__ import annotations

import numpy as np

BANDS = 4
GREYS = ("#8c99a6", "#a9b4bf", "#c6cfd8", "#e3e8ee")  # lowest band to highest
FRONT_GREY = "#b7c0ca"
EDGE = "#3b4650"


def _union(tri2d) -> list:
    """The union of (n, 3, 2) triangles as rings (module docstring). All of them are
    turned counter-clockwise and handed to Clipper2 at once with the positive fill rule,
    which is their union; slivers (under 1e-6 mm²) are dropped first."""
    from pipeline.geom.manifold_pool import manifold3d_module

    manifold3d = manifold3d_module()
    a, b, c = tri2d[:, 0], tri2d[:, 1], tri2d[:, 2]
    twice = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(twice) > 2e-6
    tri2d, twice = tri2d[keep], twice[keep]
    if len(tri2d) == 0:
        return []
    tri2d = np.where((twice < 0)[:, None, None], tri2d[:, ::-1], tri2d)
    union = manifold3d.CrossSection([np.ascontiguousarray(t) for t in tri2d], manifold3d.FillRule.Positive)
    return [np.asarray(r, dtype=np.float64) for r in union.to_polygons()]


def views(data: bytes) -> dict:
    """``{"plan": [(band, rings), ...], "front": rings, "bbox": ((x, y, z) min, max)}``
    of binary STL bytes (rings as in the module docstring, mm)."""
    from pipeline.geom.meshcheck import stl_corners

    tri = stl_corners(data).astype(np.float64)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    nz = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ny = (b[:, 2] - a[:, 2]) * (c[:, 0] - a[:, 0]) - (b[:, 0] - a[:, 0]) * (c[:, 2] - a[:, 2])
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    up = tri[nz > 0]
    top = up[:, :, 2].max(axis=1)
    span = max(float(hi[2] - lo[2]), 1e-9)
    band = np.minimum(((top - lo[2]) / span * BANDS).astype(int), BANDS - 1)
    plan = []
    for k in range(BANDS):
        sel = up[band == k]
        if len(sel):
            plan.append((k, _union(sel[:, :, :2])))
    front = _union(tri[ny < 0][:, :, [0, 2]])
    return {"plan": plan, "front": front,
            "bbox": (tuple(float(x) for x in lo), tuple(float(x) for x in hi))}


def _path(rings, fill, scale, dx, dy):
    from reportlab.graphics.shapes import Path
    from reportlab.lib import colors

    path = Path(fillColor=colors.HexColor(fill), strokeColor=colors.HexColor(EDGE), strokeWidth=0.3,
                fillMode=0)  # even-odd: holes stay open
    for ring in rings:
        pts = np.round(ring * scale + (dx, dy), 2)
        path.moveTo(float(pts[0, 0]), float(pts[0, 1]))
        for x, y in pts[1:]:
            path.lineTo(float(x), float(y))
        path.closePath()
    return path


def picture(data: bytes, width_pt: float, height_pt: float):
    """A reportlab ``Drawing`` of the part: plan on the left, front view on the right, both
    at one scale that fits ``width_pt`` × ``height_pt`` (points)."""
    from reportlab.graphics.shapes import Drawing

    v = views(data)
    (x0, y0, z0), (x1, y1, z1) = v["bbox"]
    w, d, h = max(x1 - x0, 1e-6), max(y1 - y0, 1e-6), max(z1 - z0, 1e-6)
    gap = 0.08 * max(w, d, h)
    scale = min((width_pt - 2) / (w + gap + w), (height_pt - 2) / max(d, h))
    drawing = Drawing(width_pt, height_pt)
    base_y = (height_pt - d * scale) / 2
    for k, rings in v["plan"]:
        drawing.add(_path(rings, GREYS[k], scale, 1 - x0 * scale, base_y - y0 * scale))
    fx = 1 + (w + gap) * scale
    drawing.add(_path(v["front"], FRONT_GREY, scale, fx - x0 * scale, (height_pt - h * scale) / 2 - z0 * scale))
    return drawing
