"""Preview of the spool threading plan as SVG (DESIGN §4 ``previews/*.svg``).

Same look as :mod:`pipeline.previews`: the loose string in its strand's colour with the
under-pass gapped at every crossing, the rods at their loose positions, crossing labels,
and the plan's numbered steps as small discs along the route — re-grasps in red, with
the spool drawn dashed in the cells it goes down and comes up in. Markers and labels
go through the label placer (:mod:`pipeline.svg_labels`), so none overlaps another.
Pure and byte-deterministic (fixed-precision numbers, no sets iterated unsorted).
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


def _define(frame, plan) -> None:
    """The legend entries the plan may draw (only drawn ones are written)."""
    frame.define("cell", "cell a re-grasp passes", ("rect", CELL_FILL, "none"))
    frame.define("spool", "spool where a re-grasp passes a cell", ("ring", SPOOL_COLOUR, True))
    frame.define("spool-tight", "the same, least clearance", ("ring", REGRASP_COLOUR, True))
    for k, sid in enumerate(plan.strands):
        frame.define(f"strand-{k}", f"string {sid}" if len(plan.strands) > 1 else "string (gap: the under-pass)",
                     ("line", STRAND_COLOURS[k % len(STRAND_COLOURS)], 0.3, None))
    frame.define("rod", "rod", ("disc", ROD_COLOUR, ROD_COLOUR))
    frame.define("crossing", "crossing label", ("rect", "#ffffff", "#777777"))
    frame.define("visit", "step: crossing visit", ("disc", "#ffffff", STRAND_COLOURS[0]))
    frame.define("rod-pass", "step: rod pass", ("disc", ROD_PASS_FILL, STRAND_COLOURS[0]))
    frame.define("regrasp", "step: re-grasp (spool under)", ("disc", REGRASP_COLOUR, REGRASP_COLOUR))
    frame.define("end", "step: end eyelet", ("disc", ENDS_COLOUR, ENDS_COLOUR))


def _crossing_squares(plan, strands, cums, half, stroke):
    """Per crossing label: (label, anchor (2,) mm, preferred direction (2,)) — the
    quadrant between the two passes' outgoing halves (the step markers sit on the
    incoming halves)."""
    visits: dict = {}
    for s in plan.steps:
        if s.kind in ("over", "under"):
            k = plan.strands.index(s.strand)
            visits.setdefault(s.label, []).append((np.asarray(s.position), direction_at(strands[k], cums[k], s.s_mm)))
    out = []
    for label in sorted(visits):
        (at, da), (_, db) = visits[label][0], visits[label][-1]
        bis = da + db
        out.append((label, at + bis / max(np.hypot(*bis), 1e-9) * (half + 2.5 * stroke)))
    return out


def _route(frame, plan, strands, cums, required, stroke) -> None:
    """Shaded cells, the spool circles and the string with its under-passes gapped."""
    import shapely

    from pipeline.geom.planar import bounded_faces

    faces = bounded_faces(strands)
    for cell in required:
        p = shapely.Point(cell.centre)
        for face in faces:
            if face.contains(p):
                frame.polyline(np.asarray(face.exterior.coords), "none", 0.0, closed=True, fill=CELL_FILL, key="cell")
    for cell in required:
        tight = cell.cell == plan.min_clearance_cell
        frame.circle(cell.centre, plan.spool_diameter_mm / 2, stroke=REGRASP_COLOUR if tight else SPOOL_COLOUR,
                     width=stroke * 0.8, dash=f"{stroke * 3:.3f} {stroke * 2:.3f}",
                     key="spool-tight" if tight else "spool")
    gap = 3.5 * stroke
    for k, (sid, pts) in enumerate(zip(plan.strands, strands)):
        gaps = [(s.s_mm - gap, s.s_mm + gap) for s in plan.steps if s.strand == sid and s.kind == "under"]
        for piece in cut_intervals(pts, cums[k], gaps):
            frame.polyline(piece, STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6, key=f"strand-{k}")


def spool_svg(plan, layout, title: str) -> bytes:
    """The threading plan drawn over the loose layout.

    Parameters
    ----------
    plan : SpoolPlan
        From :func:`pipeline.arrangement.spool.spool_plan` for this layout.
    layout : Layout
        Its loose strands (the route, mm) and rods' loose positions.
    title : str

    Returns
    -------
    bytes
        UTF-8 SVG, 1 user unit = 1 mm.
    """
    from pipeline.geom.planar import min_pair_distance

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
    frame = Frame((lo, hi), margin=size * 0.06)
    _define(frame, plan)
    required = [c for c in plan.cells if c.required_by]
    _route(frame, plan, strands, cums, required, stroke)
    for rod, centre in zip(layout.rods, rods):
        frame.circle(centre, plan.rod_radius_mm, fill=ROD_COLOUR, key="rod")
        frame.text(centre, str(rod.id), min(font * 0.6, plan.rod_radius_mm * 1.2), fill="#ffffff")
        frame.avoid_disc(centre, plan.rod_radius_mm)
    # placed in a fixed order: cell names, crossing squares, then the steps along the string
    for cell in required:
        frame.label(cell.centre, f"C{cell.cell}", r * 1.1, fill="#8a4d12", weight="bold")
    for label, at in _crossing_squares(plan, strands, cums, half, stroke):
        frame.marker(at, str(label), half, fill="#ffffff", ink="#333333", ring="#777777", width=stroke * 0.4,
                     centred=True, square=True, key="crossing", size=half * (1.2 if label < 10 else 0.95))
    for step, (anchor, centre) in zip(plan.steps, _marker_anchors(plan, layout, r)):
        k = plan.strands.index(step.strand)
        fill, ink, ring = _marker_style(step, STRAND_COLOURS[k % len(STRAND_COLOURS)])
        frame.marker(centre, str(step.index), r, fill=fill, ink=ink, ring=ring, width=stroke * 0.5, centred=True,
                     key=_marker_key(step), leader="#777777", leader_from=anchor)
    cells = ", ".join(f"C{c.cell} {c.clearance_mm:+.1f}" for c in required)
    clear = (f"least clearance {plan.min_clearance_mm:.1f} mm in cell {plan.min_clearance_cell} "
             f"(spool clearance per cell, mm: {cells})" if plan.min_clearance_cell else "no re-grasp passes a cell")
    caption = (f"{title} — spool threading plan: {len(plan.steps)} steps, {plan.regrasps} re-grasps "
               f"({plan.regrasps_reversed} if laid from the other end), ⌀{plan.spool_diameter_mm:g} mm spool, {clear}; "
               f"route {plan.route_length_mm:.0f} mm of string ({plan.taut_length_mm:.0f} mm once taut); "
               f"steps numbered along the string from the start eyelet; mm, y up")
    return frame.render(f"{title}: spool threading", caption, font * 0.9)


def _marker_key(step) -> str:
    """The legend key of a step marker (same order as :func:`_marker_style`)."""
    if step.regrasp:
        return "regrasp"
    if step.kind in ("start", "end"):
        return "end"
    return "rod-pass" if step.kind == "rod" else "visit"


def _marker_style(step, strand_colour):
    """(fill, text colour, ring colour) of a step marker."""
    if step.regrasp:
        return REGRASP_COLOUR, "#ffffff", REGRASP_COLOUR
    if step.kind in ("start", "end"):
        return ENDS_COLOUR, "#ffffff", ENDS_COLOUR
    if step.kind == "rod":
        return ROD_PASS_FILL, "#222222", strand_colour
    return "#ffffff", "#222222", strand_colour
