"""Preview of the spool threading plan as SVG (DESIGN §4 ``previews/*.svg``).

Same look as :mod:`pipeline.previews`: the loose string in its strand's colour with the
under-pass gapped at every crossing, the rods at their loose positions, crossing labels,
and the plan's numbered steps as small discs along the route — re-grasps in red, with
the spool drawn dashed in the cells it goes down and comes up in. Pure and
byte-deterministic (fixed-precision numbers, no sets iterated unsorted).
"""

from __future__ import annotations

import numpy as np

from pipeline.geom.polyline import cumulative_length, cut_intervals, direction_at, point_at
from pipeline.svg import STRAND_COLOURS, Frame

REGRASP_COLOUR = "#c0392b"
ENDS_COLOUR = "#444444"
ROD_COLOUR = "#333333"
CELL_FILL = "#fde2c8"  # PALETTE[0]: the cells a re-grasp passes through
SPOOL_COLOUR = "#d9822b"
ROD_PASS_FILL = "#e4e4e4"
RELAX_ROUNDS = 40  # marker overlap removal: rounds of pairwise pushes


def _marker_anchors(plan, layout, r):
    """Per step: (anchor on the route (2,), marker centre (2,)), mm.

    Crossing visits sit a little before the crossing on their own pass (the two visits
    of one crossing then part), rod passes just outside the string on the side away from
    the rod, the ends beyond the ends.
    """
    strands = {sid: np.asarray(s, dtype=np.float64) for sid, s in zip(plan.strands, layout.loose_strands)}
    cums = {sid: cumulative_length(s) for sid, s in strands.items()}
    rods = {rod.id: np.asarray(rod.loose, dtype=np.float64) for rod in layout.rods}
    out = []
    for step in plan.steps:
        pts, cum = strands[step.strand], cums[step.strand]
        anchor = np.asarray(step.position, dtype=np.float64)
        d = direction_at(pts, cum, min(max(step.s_mm, 0.0), float(cum[-1])))
        if step.kind in ("over", "under"):
            centre = point_at(pts, cum, step.s_mm - 2.6 * r)
        elif step.kind == "rod":
            away = anchor - rods[step.rod]
            centre = anchor + away / max(np.hypot(*away), 1e-9) * 1.4 * r
        elif step.kind == "start":
            centre = anchor - d * 1.6 * r
        else:
            centre = anchor + d * 1.6 * r
        out.append((anchor, np.asarray(centre, dtype=np.float64)))
    return out


def _relax(centres, r, obstacles=()):
    """Push markers apart, and off fixed ``obstacles`` ((x, y, radius), mm), until none
    overlap or :data:`RELAX_ROUNDS` rounds have run. Deterministic (fixed visiting order)."""
    pts = np.array(centres, dtype=np.float64).reshape(-1, 2)
    fixed = np.array(obstacles, dtype=np.float64).reshape(-1, 3)
    gap = 2.15 * r
    for _ in range(RELAX_ROUNDS):
        moved = False
        for a in range(len(pts)):
            for b in range(a + 1, len(pts)):
                v = pts[b] - pts[a]
                dist = float(np.hypot(*v))
                if dist >= gap:
                    continue
                u = v / dist if dist > 1e-9 else np.array([1.0, 0.0])
                push = (gap - dist) / 2 + 1e-3
                pts[a] -= u * push
                pts[b] += u * push
                moved = True
            for x, y, rad in fixed:
                v = pts[a] - (x, y)
                dist = float(np.hypot(*v))
                if dist >= rad + 1.05 * r:
                    continue
                u = v / dist if dist > 1e-9 else np.array([0.0, 1.0])
                pts[a] += u * (rad + 1.05 * r - dist + 1e-3)
                moved = True
        if not moved:
            break
    return pts


def spool_svg(plan, layout, title: str) -> bytes:
    """The threading plan drawn over the loose layout.

    Parameters
    ----------
    plan : SpoolPlan
        From :func:`pipeline.spool_plan.spool_plan` for this layout.
    layout : Layout
        Its loose strands (the route, mm) and rods' loose positions.
    title : str

    Returns
    -------
    bytes
        UTF-8 SVG, 1 user unit = 1 mm.
    """
    import shapely

    from pipeline.geom.planar import bounded_faces, min_pair_distance

    strands = [np.asarray(s, dtype=np.float64) for s in layout.loose_strands]
    cums = [cumulative_length(s) for s in strands]
    rods = [np.asarray(r.loose, dtype=np.float64) for r in layout.rods]
    allpts = np.vstack(strands + [np.array(rods).reshape(-1, 2)])
    lo, hi = allpts.min(axis=0) - 10.0, allpts.max(axis=0) + 10.0
    size = float(max(hi - lo))
    stroke, font = size / 220.0, size / 55.0
    crossing_pts = [p for _, p in sorted({s.label: s.position for s in plan.steps if s.kind in ("over", "under")}.items())]
    # Markers shrink where crossings crowd, so the two visits of one crossing stay apart.
    r = min(font * 0.62, 0.12 * min_pair_distance(crossing_pts)) if crossing_pts else font * 0.62
    half = r * 0.75  # crossing label squares
    legend = _legend_rows(plan, float(hi[0] - lo[0]), r, half, font)
    legend_y = lo[1] - 2.2 * font  # first legend row, under the drawing
    bottom = legend_y - 2.0 * font * max(row for *_, row, _ in legend) - 1.2 * font
    frame = Frame(((lo[0], bottom), hi), margin=size * 0.06)
    required = [c for c in plan.cells if c.required_by]

    # Crossing labels (squares) in the quadrant between the two passes' outgoing halves
    # (the step markers sit on the incoming halves); cell labels at the spool's centre.
    visits: dict = {}
    for s in plan.steps:
        if s.kind in ("over", "under"):
            k = plan.strands.index(s.strand)
            visits.setdefault(s.label, []).append((np.asarray(s.position), direction_at(strands[k], cums[k], s.s_mm)))
    squares = []
    for label in sorted(visits):
        (at, da), (_, db) = visits[label][0], visits[label][-1]
        bis = da + db
        squares.append((label, at + bis / max(np.hypot(*bis), 1e-9) * (half + 2.5 * stroke)))
    obstacles = [(p[0], p[1], half * 1.3) for _, p in squares]
    obstacles += [(c.centre[0], c.centre[1], r * 1.6) for c in required]
    obstacles += [(p[0], p[1], plan.rod_radius_mm) for p in rods]
    anchors = _marker_anchors(plan, layout, r)
    centres = _relax([c for _, c in anchors], r, obstacles)

    # Cells a re-grasp passes through: shaded, the spool dashed where it goes down / up.
    faces = bounded_faces(strands)
    for cell in required:
        p = shapely.Point(cell.centre)
        for face in faces:
            if face.contains(p):
                frame.polyline(np.asarray(face.exterior.coords), "none", 0.0, closed=True, fill=CELL_FILL)
    for cell in required:
        colour = REGRASP_COLOUR if cell.cell == plan.min_clearance_cell else SPOOL_COLOUR
        frame.circle(cell.centre, plan.spool_diameter_mm / 2, stroke=colour, width=stroke * 0.8,
                     dash=f"{stroke * 3:.3f} {stroke * 2:.3f}")

    # The loose string, the under-pass gapped at each crossing.
    gap = 3.5 * stroke
    for k, (sid, pts) in enumerate(zip(plan.strands, strands)):
        gaps = [(s.s_mm - gap, s.s_mm + gap) for s in plan.steps if s.strand == sid and s.kind == "under"]
        for piece in cut_intervals(pts, cums[k], gaps):
            frame.polyline(piece, STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6)

    for rod, centre in zip(layout.rods, rods):
        frame.circle(centre, plan.rod_radius_mm, fill=ROD_COLOUR)
        frame.text(centre, str(rod.id), min(font * 0.6, plan.rod_radius_mm * 1.2), fill="#ffffff")
    for step, (anchor, _), centre in zip(plan.steps, anchors, centres):
        frame.polyline([anchor, centre], "#777777", stroke * 0.4)
    for label, at in squares:
        frame.polyline([at + [-half, -half], at + [half, -half], at + [half, half], at + [-half, half]], "#777777",
                       stroke * 0.4, closed=True, fill="#ffffff")
        frame.text(at, str(label), half * (1.2 if label < 10 else 0.95), fill="#333333", weight="bold")
    for step, centre in zip(plan.steps, centres):
        k = plan.strands.index(step.strand)
        fill, ink, ring = _marker_style(step, STRAND_COLOURS[k % len(STRAND_COLOURS)])
        frame.circle(centre, r, fill=fill, stroke=ring, width=stroke * 0.5)
        frame.text(centre, str(step.index), r * (1.0 if step.index < 100 else 0.8), fill=ink, weight="bold")
    for cell in required:
        frame.text(cell.centre, f"C{cell.cell}", r * 1.1, fill="#8a4d12", weight="bold")

    _legend(frame, legend, lo[0], legend_y, r, font, stroke)
    cells = ", ".join(f"C{c.cell} {c.clearance_mm:+.1f}" for c in required)
    clear = (f"least clearance {plan.min_clearance_mm:.1f} mm in cell {plan.min_clearance_cell} "
             f"(spool clearance per cell, mm: {cells})" if plan.min_clearance_cell else "no re-grasp passes a cell")
    caption = (f"{title} — spool threading plan: {len(plan.steps)} steps, {plan.regrasps} re-grasps "
               f"({plan.regrasps_reversed} if laid from the other end), ⌀{plan.spool_diameter_mm:g} mm spool, {clear}; "
               f"route {plan.route_length_mm:.0f} mm of string ({plan.taut_length_mm:.0f} mm once taut); "
               f"steps numbered along the string from the start eyelet; mm, y up")
    return frame.render(f"{title}: spool threading", caption, font * 0.9)


def _marker_style(step, strand_colour):
    """(fill, text colour, ring colour) of a step marker."""
    if step.regrasp:
        return REGRASP_COLOUR, "#ffffff", REGRASP_COLOUR
    if step.kind in ("start", "end"):
        return ENDS_COLOUR, "#ffffff", ENDS_COLOUR
    if step.kind == "rod":
        return ROD_PASS_FILL, "#222222", strand_colour
    return "#ffffff", "#222222", strand_colour


def _legend_rows(plan, width, r, half, font):
    """The legend's items placed in rows no wider than ``width`` (mm).

    Returns
    -------
    list of (symbol, style, x, row, text x) with x measured from the left edge.
    """
    size = font * 0.7
    items = [("disc", ("#ffffff", "#222222", STRAND_COLOURS[0]), r, "crossing visit"),
             ("disc", (ROD_PASS_FILL, "#222222", STRAND_COLOURS[0]), r, "rod pass"),
             ("disc", (REGRASP_COLOUR, "#ffffff", REGRASP_COLOUR), r, "re-grasp (spool under)"),
             ("disc", (ENDS_COLOUR, "#ffffff", ENDS_COLOUR), r, "end eyelet"),
             ("square", None, half, "crossing label"),
             ("rod", None, plan.rod_radius_mm, "rod"),
             ("spool", None, r * 1.3, "spool where a re-grasp passes a cell")]
    out, x, row = [], 0.0, 0
    for symbol, style, radius, text in items:
        span = 2 * radius + 0.8 * r + len(text) * size * 0.56
        if x > 0 and x + span > width:
            x, row = 0.0, row + 1
        out.append((symbol, style, radius, x, row, text))
        x += span + 2.5 * r
    return out


def _legend(frame, rows, x0, y0, r, font, stroke):
    """Draw :func:`_legend_rows` with its first row at height ``y0`` (mm)."""
    size = font * 0.7
    for symbol, style, radius, x, row, text in rows:
        x, y = x0 + x, y0 - row * 2.0 * font
        c = (x + radius, y)
        if symbol == "disc":
            fill, ink, ring = style
            frame.circle(c, radius, fill=fill, stroke=ring, width=stroke * 0.5)
            frame.text(c, "n", radius, fill=ink, weight="bold")
        elif symbol == "square":
            frame.polyline([(x, y - radius), (x + 2 * radius, y - radius), (x + 2 * radius, y + radius),
                            (x, y + radius)], "#777777", stroke * 0.4, closed=True, fill="#ffffff")
        elif symbol == "rod":
            frame.circle(c, radius, fill=ROD_COLOUR)
        else:
            frame.circle(c, radius, stroke=SPOOL_COLOUR, width=stroke * 0.8, dash=f"{stroke * 3:.3f} {stroke * 2:.3f}")
        frame.text((x + 2 * radius + 0.8 * r, y), text, size, anchor="start", fill="#333333")
