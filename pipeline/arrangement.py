"""Stage ``arrangement``: the 3D string path and the pieces of the arrangement fixture.

Thesis §4.1 (Theorem 1: four pieces suffice for any knot), §4.1.2 and §4.2 (six
pieces around rods), DESIGN §5 "one workable scheme for separation". For the spool
variant this stage returns the threading plan instead (§4.3.1).

The block, in the assembly frame (x along the layout's cut axis, z up)::

    z = H ─┬──────────────────────┐  top piece: floor f above the top layer's channel;
           │   top grooves, open ↓ │  grooves open downwards, with the top bends
    z = h2 ┼──────────────────────┤  middle slab (thickness m ≥ 3 walls): flat faces,
           │   vertical holes      │  only the straight vertical holes (and rod holes)
    z = h1 ┼──────────────────────┤  bottom piece: grooves open upwards, bottom bends,
           │   bottom grooves ↑    │  floor f below the bottom layer's channel
    z = 0  ┴──────────────────────┘

A groove is the channel swept to its piece's face (R + c/2 deep, R the bend radius),
so a piece moving away perpendicular to the layers never touches the string; each
bend of radius R lies wholly inside its grooved piece. The middle slab (and, in the
six-piece variant, the top and bottom pieces too) is cut by the staircase wall
y = f(x) through the centre of every vertical element: the vertical holes and the
rods. The elements' x-intervals are disjoint (the layout's occlusion plan), so the
steps sit between them and each half slides off along ∓y.

Removal (the manifest's ``removal``): the clamp bolts first (hardware), then the air
accessories (:mod:`pipeline.air`: inlet fittings slide off along the string, manifold
plates lift or drop off); then

* four-piece: top +z; middle halves ∓y; bottom −z;
* six-piece: top halves +z then ∓y past the rods; middle halves ∓y; bottom halves −z
  (``free_below_mm`` of space needed below the block) then ∓y.

Alignment: ribs on the bottom piece, straddling the cut in the block's two x-margins,
run along y in slots of the middle halves (open at the cut, so each half slides off
them); ribs on the middle halves sit in blind slots of the top piece (a middle half
cannot leave while the top is on). Bolts clamp the stack through the x-margins.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.grid import GRID_MM

from pipeline import fits
from pipeline.fits import RIB, ROD_HOLE_SEGMENTS, TAB
from pipeline.artifacts import Arrangement, Part
from pipeline.errors import CandidateRejected
from pipeline.geom.fins import cut_fault, fin_flags
from pipeline.geom.polyline import frozen

COLOURS = {"inlet-fitting": "#9a9a9a", "air-manifold-top": "#b0b0b0", "air-manifold-bottom": "#b0b0b0",
           "top": "#4f7cac", "middle-front": "#e0a030", "middle-back": "#c8553d", "bottom": "#5a9e6f",
           "top-front": "#4f7cac", "top-back": "#7fa7d0", "bottom-front": "#5a9e6f", "bottom-back": "#8cc09b"}
BOLT_DIAMETER_MM = 3.4  # M3 clearance (printed + printer.hole_compensation_mm: pipeline.fits)
STRIP_MM = 12.0  # width of each x-margin holding bolts and ribs
DELTA = 0.5  # voids overshoot the faces they open through, mm
RIG_LENGTH_MM, RIG_TURNS, RIG_MODULE_MM = 1500.0, 12, 470.0  # thesis §4.1 test rig


def arrangement(diagram, layout, knot, material, fixture, tolerance, printer) -> Arrangement:
    """The arrangement fixture for the layout's loose configuration (module docstring).

    Parameters
    ----------
    diagram : Diagram
    layout : Layout
        Its loose strands, rods, vertical sections and occlusion axis.
    knot : KnotSpec
    material, fixture, printer : dict
    tolerance : Tolerance

    Returns
    -------
    Arrangement

    Raises
    ------
    CandidateRejected
        When the fixture cannot be built for this candidate (``auto`` tries the next).
    """
    if layout.arrangement == "spool":
        from pipeline.spool_plan import spool_plan

        plan = spool_plan(diagram, layout, material, fixture, tolerance)
        return Arrangement(variant="spool", channel_mm=0.0, frame={}, block_mm=(0.0, 0.0, 0.0), heights={},
                           bend_radius_mm=0.0, slider={}, string_path=(), plan_runs=(), sections=(), cut=(), cut_outer=(),
                           rods=(), rod_radius_mm=float(fixture["rod_diameter_mm"]) / 2, rod_z_mm=(0.0, 0.0),
                           bolts=(), keys=(), inlets=(), parts=(), tiles=(), voids=(), free_below_mm=0.0,
                           rods_straight_above_mm=0.0,
                           removal_notes=(), stats={}, spool=plan, notes=())
    try:
        return _fixture(diagram, layout, material, fixture, tolerance, printer)
    except ValueError as exc:
        raise CandidateRejected(f"the {layout.arrangement} fixture ({layout.channel_mm:g} mm channel) cannot be "
                                f"built: {exc}", where="fixture.arrangement", variant=layout.arrangement,
                                channel_mm=layout.channel_mm,
                                fix="use fixture.arrangement: auto or spool, or a different channel_mm") from None


# ------------------------------------------------------------------ dimensions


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


# --------------------------------------------------------------------- fixture


def _rot(points, axis_deg):
    a = math.radians(axis_deg)
    ca, sa = math.cos(a), math.sin(a)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([ca * p[:, 0] + sa * p[:, 1], -sa * p[:, 0] + ca * p[:, 1]])


def _fixture(diagram, layout, material, fixture, tolerance, printer) -> Arrangement:
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    from pipeline.geom import channel as ch
    from pipeline.geom.bends import bend_limited
    from pipeline.geom.grid import snap
    from pipeline.geom.topology import check_signed_code

    dim = dimensions(layout, material, fixture, tolerance)
    c, R, wall, clr = dim["c"], dim["R"], dim["wall"], tolerance.clearance_mm
    six = layout.arrangement == "six-piece"
    axis = float(layout.occlusion.get("axis_deg", 0.0))
    rod_r = float(fixture["rod_diameter_mm"]) / 2
    rod_hole = fits.hole_radius(2 * rod_r, 2 * clr, printer)  # rods slide through: clearance all round
    # Geometry enters the fixture on the grid (pipeline.geom.grid): the layout's solvers
    # leave last-bit noise of up to ~1e-10 mm, which must not reach buffers, booleans or
    # the counts of samples along the channel.
    # Kinks of the drawing become bends of radius ≥ R (a blown string snags on kinks);
    # the vertical sections stay where the occlusion plan packed them.
    holes = [[] for _ in layout.loose_strands]
    for rec in layout.vertical_sections:
        holes[diagram.cpaths[rec["cpath"]].strand].append(snap(_rot(rec["position"], axis)[0]))
    strands = [snap(bend_limited(s, R, pins=holes[k]))
               for k, s in enumerate(ch.densify([snap(_rot(s, axis)) for s in layout.loose_strands]))]
    ref = diagram.signed_code()
    code = check_signed_code(strands, ref)
    if not code.ok:
        raise ValueError(f"the loose strands lost the knot ({code.reason})")
    visits = [list(st.visits) for st in diagram.strands]
    secs = []
    for rec in layout.vertical_sections:
        cp = diagram.cpaths[rec["cpath"]]
        secs.append((cp.strand, f"section {rec['from']}/{rec['to']}", snap(_rot(rec["position"], axis)[0]),
                     rec["from"], rec["to"]))
    rods = [(r.id, snap(_rot(r.loose, axis)[0])) for r in layout.rods] if six else []

    def route(shift, extend=None):
        return ch.build_route([s - shift for s in strands], visits, code.visit_s,
                              [(k, key, p - shift, a, b) for k, key, p, a, b in secs], channel_mm=c,
                              bend_radius_mm=R, z_bottom=dim["zb"], z_top=dim["zt"], extend=extend)

    # 1. the block's plan rectangle: channels, holes and rods plus margins
    first = route(np.zeros(2))
    shapes = [LineString(r.points).buffer(c / 2, cap_style="flat") for r in first.runs]
    shapes += [Point(s.q).buffer(c / 2) for s in first.sections]
    shapes += [Point(p).buffer(rod_hole) for _, p in rods]
    x0, y0, x1, y1 = unary_union(shapes).bounds
    edge = 2 * wall + 1.0
    lo = snap([x0 - edge - STRIP_MM, y0 - edge])
    size = snap([x1 - x0 + 2 * (edge + STRIP_MM), y1 - y0 + 2 * edge])
    X, Y = float(size[0]), float(size[1])
    # 2. the ends leave the block along their tangent, or turning gently away from
    # the other channels when the straight way passes too close
    extend = _exits(first, strands, lo, X, Y, dim, [p - lo for _, p in rods], rod_hole)
    final = route(lo, extend)
    sections = final.sections
    rods = [(i, p - lo) for i, p in rods]
    # 3. the top view keeps the knot; each crossing's over pass is on the top layer
    fault = ch.top_view_fault(final.path3d, ref, visits, final.layer_z, [st.id for st in diagram.strands])
    if fault:
        raise ValueError(f"the channel's {fault}")

    # 4. the cut y = f(x) through every vertical element
    # (half-widths as the layout's occlusion plan spaced them; see layout/candidates.py)
    inside = (dim["s"] / 2 + clr + c / 2) / 2  # a step through a section's hole: string-side clear
    elems = [(s.q[0], s.q[1], (c + wall + clr) / 2, s.key, inside) for s in sections]
    elems += [(float(p[0]), float(p[1]), rod_hole + wall, f"rod {i}", None) for i, p in rods]
    cut = _staircase(elems, X)
    # The top and bottom pieces (six-piece) hold only the rods among the vertical
    # elements: the string leaves their grooves as they lift or drop, before they slide.
    # So their cut passes through the rods alone, stepping where it runs along no groove.
    rod_elems = [e for e in elems if e[4] is None]
    cut_outer = _steps_clear_of_grooves(_staircase(rod_elems, X), rod_elems, final, dim, rods, rod_hole, X, Y) \
        if six else cut

    # 5. solids
    bolt_d = BOLT_DIAMETER_MM + fits.compensation(printer)
    m_solids = _solids(final, dim, rods, rod_hole, bolt_d, clr, cut, cut_outer, X, Y, six, fixture, material)
    free_below = dim["drop"] + 1.0
    rod_z = (-free_below, -free_below + float(fixture["rod_height_mm"]))
    parts, notes_r, tiles = _parts(m_solids, dim, X, Y, six, printer, final, rods, rod_hole, rod_z[1])
    stats = _stats(final, dim, m_solids)
    heights = {k: round(dim[k], 6) for k in ("f", "zb", "h1", "h2", "zt", "H")}
    if six and rod_z[1] < dim["H"] + dim["lift"]:
        raise ValueError(f"the rods ({fixture['rod_height_mm']:g} mm) end below the top halves' lift "
                         f"({dim['H'] + dim['lift'] + free_below:.1f} mm above the base needed)")
    return Arrangement(
        variant=layout.arrangement, channel_mm=c,
        frame={"axis_deg": axis, "offset": [float(lo[0]), float(lo[1])]},
        block_mm=(X, Y, float(dim["H"])), heights=heights, bend_radius_mm=float(R),
        slider={"diameter_mm": dim["slider_d"], "length_mm": dim["slider_l"], "min_bend_radius_mm": dim["r_slider"]},
        string_path=tuple((diagram.strands[k].id, frozen(p)) for k, p in enumerate(final.path3d)),
        plan_runs=tuple((r.strand, r.layer, frozen(r.points)) for r in final.runs),
        sections=tuple({"key": s.key, "strand": s.strand, "q": list(s.q), "t": list(s.t), "from": s.from_layer,
                        "to": s.to_layer} for s in sections),
        cut=tuple(cut), cut_outer=tuple(cut_outer), rods=tuple((i, (float(p[0]), float(p[1]))) for i, p in rods), rod_radius_mm=rod_r,
        rod_z_mm=rod_z, bolts=m_solids["bolts"], keys=m_solids["keys"], inlets=m_solids["inlets"],
        parts=tuple(parts), tiles=tiles, voids=_declared_voids(m_solids, dim, X, Y), free_below_mm=float(free_below),
        rods_straight_above_mm=float(dim["lift"]) if six else 0.0,
        removal_notes=tuple(_removal_notes(parts)), stats=stats, spool=None, notes=tuple(notes_r))


EXIT_MIN_DEG = 45.0  # a channel leaves the block at least this far from along its face
EXIT_TURNS_DEG = (0, 15, -15, 30, -30, 45, -45, 60, -60, 75, -75, 90, -90, 105, -105, 120, -120)


def _exits(route, strands, lo, X, Y, dim, rods, rod_hole):
    """Per strand, the (head, tail) polylines from its ends to the block faces.

    Each end first tries its tangent; then arcs of radius 2c + R turning by 15°, 30°, …
    either way, then straight on. An exit is taken when it meets its face within 45° of
    square (``EXIT_MIN_DEG``) and keeps a channel and a wall from every other channel,
    vertical hole, rod and earlier exit (mm, block frame).
    """
    from shapely.geometry import LineString, Point
    from shapely.ops import substring

    c, wall, R = dim["c"], dim["wall"], dim["R"]
    need = c + wall + 0.5
    runs = [(r.strand, np.asarray(r.points) - lo) for r in route.runs]
    holes = [Point(np.asarray(s.q) - lo) for s in route.sections]
    rod_pts = [Point(p) for p in rods]
    placed, out = [], []
    for k, s in enumerate(strands):
        pts = np.asarray(s, dtype=np.float64) - lo
        ends = []
        for which, p, d in (("start", pts[0], pts[0] - pts[min(3, len(pts) - 1)]),
                            ("end", pts[-1], pts[-1] - pts[max(-4, -len(pts))])):
            others = [LineString(rp) for kk, rp in runs if kk != k]
            # the own strand, less the first 3 channels of it from this end (by arc length)
            own = pts if which == "start" else pts[::-1]
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(own, axis=0).T))])
            far = own[arc >= 3 * need]
            if len(far) > 1:
                others.append(LineString(far))
            near_own = LineString(own[arc < 3 * need + 1.0]) if (arc < 3 * need + 1.0).sum() > 1 else None
            chosen = None
            for turn in EXIT_TURNS_DEG:
                path = _exit_path(p, d, turn, 2 * c + R, X, Y)
                line = LineString(np.vstack([[p], path]))
                skip = c / 2 + wall + 0.5
                crosses_own = near_own is not None and line.length > skip and \
                    substring(line, skip, line.length).distance(near_own) < c / 2 + wall
                if not crosses_own and _meets_face_at(np.vstack([[p], path]), X, Y) >= EXIT_MIN_DEG and \
                        all(line.distance(o) >= need for o in others + placed) and \
                        all(line.distance(h) >= need for h in holes) and \
                        all(line.distance(r) >= rod_hole + c / 2 + wall for r in rod_pts):
                    chosen = path
                    break
            if chosen is None:
                raise ValueError(f"the {which} of strand {k + 1} cannot reach the block's side a channel and a "
                                 f"wall clear of the other channels")
            placed.append(LineString(np.vstack([[p], chosen])))
            ends.append(chosen)
        out.append((ends[0][::-1], ends[1]))
    return out


def _meets_face_at(path, X, Y) -> float:
    """The angle (degrees) between a channel's last stretch and the block face it ends on
    (90: square to the face). A channel meeting its face at a glancing angle leaves a
    feather edge of material between them, thinner than any wall."""
    a, b = np.asarray(path[-2], dtype=np.float64), np.asarray(path[-1], dtype=np.float64)
    d = b - a
    n = float(np.hypot(*d))
    if n < 1e-9:
        return 90.0
    on_x = min(abs(b[0]), abs(b[0] - X)) <= min(abs(b[1]), abs(b[1] - Y))
    return math.degrees(math.asin(min(1.0, abs(d[0 if on_x else 1]) / n)))


def _exit_path(p, d, turn_deg, radius, X, Y):
    """Points after p: an arc of ``radius`` turning by ``turn_deg`` (0: none) from direction
    d, then straight on to the face of [0, X] × [0, Y] (the last point is on the face)."""
    d = np.asarray(d, dtype=np.float64) / np.linalg.norm(d)
    pts, q = [], np.asarray(p, dtype=np.float64)
    if turn_deg:
        sgn = 1.0 if turn_deg > 0 else -1.0
        n = np.array([-d[1], d[0]]) * sgn
        centre = q + radius * n
        steps = max(2, int(abs(turn_deg) / 5))
        for a in np.radians(np.linspace(0, abs(turn_deg), steps + 1)[1:]):
            v = q - centre
            rot = np.array([[math.cos(sgn * a), -math.sin(sgn * a)], [math.sin(sgn * a), math.cos(sgn * a)]])
            pts.append(centre + rot @ v)
        t = math.radians(turn_deg)
        d = np.array([d[0] * math.cos(t) - d[1] * math.sin(t), d[0] * math.sin(t) + d[1] * math.cos(t)])
    seq = [q] + pts
    for i in range(1, len(seq)):  # the arc itself may reach the face
        a, b = seq[i - 1], seq[i]
        if not (0 <= b[0] <= X and 0 <= b[1] <= Y):
            face = _to_face(a, b - a, X, Y)
            return np.array(pts[:i - 1] + [face])
    return np.array(pts + [_to_face(seq[-1], d, X, Y)])


def _to_face(p, direction, X, Y):
    """Where the ray from p along direction leaves the rectangle [0, X] × [0, Y]."""
    d = np.asarray(direction, dtype=np.float64)
    n = np.linalg.norm(d)
    if n < 1e-9:
        return None
    d = d / n
    ts = []
    for i, (lo_, hi_) in enumerate(((0.0, X), (0.0, Y))):
        if d[i] > 1e-12:
            ts.append((hi_ - p[i]) / d[i])
        elif d[i] < -1e-12:
            ts.append((lo_ - p[i]) / d[i])
    t = min(ts)
    return p + t * d


def _staircase(elems, X):
    """Steps (x0, x1, y) of the cut y = f(x): flat through each element's centre.

    Between neighbours the step goes through a string section's hole — ``inside`` mm
    from its centre, past the string and its clearance, so the hole's void takes the
    step and no thin fin is left — or, between two rods, midway (rod intervals carry a
    wall on either side). ``elems`` are (x, y, half-width, key, inside or None).
    """
    elems = sorted(elems, key=lambda e: (e[0], e[1]))
    for (xa, _, wa, ka, _), (xb, _, wb, kb, _) in zip(elems, elems[1:]):
        if xa + wa > xb - wb + 2 * GRID_MM:  # planned exactly; each centre snapped by ≤ half a cell
            raise ValueError(f"{ka} and {kb} overlap along the cut axis ({xb - xa:.2f} mm apart, "
                             f"{wa + wb:.2f} mm needed)")
    if not elems:
        return [(0.0, X, 0.0)]
    out, start = [], -1.0
    for i, (x, y, w, _, inside) in enumerate(elems):
        if i == len(elems) - 1:
            end = X + 1.0
        else:
            xb, _, wb, _, inside_b = elems[i + 1]
            end = x + inside if inside is not None else xb - inside_b if inside_b is not None else \
                (x + w + xb - wb) / 2
        out.append((float(start), float(end), float(y)))
        start = end
    return out


def _groove_regions(route, dim, rods, rod_hole):
    """Plan regions of the top and bottom pieces' voids: runs, bends, rod holes."""
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    from pipeline.geom.polyline import cumulative_length, sub_polyline

    c, R = dim["c"], dim["R"]
    out = {}
    for layer in ("top", "bottom"):
        shapes = [LineString(r.points).buffer(c / 2) for r in route.runs if r.layer == layer]
        for sec in route.sections:
            plan = np.asarray(route.plan[sec.strand])
            cum = cumulative_length(plan)
            s0 = _arc_on(plan, sec.q)
            a, b = (s0 - R - 1, s0 + c / 2) if sec.from_layer == layer else (s0 - c / 2, s0 + R + 1)
            shapes.append(LineString(sub_polyline(plan, cum, max(0.0, a), min(float(cum[-1]), b))).buffer(c / 2))
        shapes += [Point(p).buffer(rod_hole) for _, p in rods]
        out[layer] = unary_union(shapes)
    return out


def _bend_cores(route, dim):
    """Plan region (shapely) over the steep half of every bend between a layer and its
    vertical hole, widened by half a channel and a wall. A cut plane crossing a bend where
    it rises steeper than 60° meets the channel at a glancing angle and leaves a feather
    edge, however square the crossing looks in plan; so cuts do not cross these."""
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    from pipeline.geom.polyline import cumulative_length, sub_polyline

    c, R, wall = dim["c"], dim["R"], dim["wall"]
    shapes = []
    for sec in route.sections:
        plan = np.asarray(route.plan[sec.strand])
        cum = cumulative_length(plan)
        s0 = _arc_on(plan, sec.q)
        for a, b in ((s0 - R / 2, s0), (s0, s0 + R / 2)):
            piece = sub_polyline(plan, cum, max(0.0, a), min(float(cum[-1]), b))
            if len(piece) > 1:
                shapes.append(LineString(piece).buffer(c / 2 + wall))
    return unary_union(shapes)


def _steps_clear_of_grooves(cut, elems, route, dim, rods, rod_hole, X, Y):
    """The six-piece top and bottom halves' cut: flat through each rod, and between two
    rods the staircase (one step, or two with a level between) that runs along no groove
    and crosses no steep bend (:func:`_stair_between`).

    ``cut`` is :func:`_staircase` of the rod elements ``elems``: one flat per rod, which
    needs the cut flat at its height over ρ, its hole and a wall, either side of its centre.
    """
    from pipeline.geom import solid as so

    regions = list(_groove_regions(route, dim, rods, rod_hole).values())
    cores = _bend_cores(route, dim)
    wall = dim["wall"]
    elems = sorted(elems, key=lambda e: (e[0], e[1]))
    if not elems:
        return list(cut)
    rho = so.circle_reach(rod_hole, ROD_HOLE_SEGMENTS) + wall
    levels = (RIB[1] / 2 + 3.0, Y - RIB[1] / 2 - 3.0)
    transitions = []  # (x, level after it)
    for i in range(len(elems) - 1):
        (xa, ya, *_), (xb, yb, *_) = elems[i], elems[i + 1]
        transitions += _stair_between((xa + rho, ya), (xb - rho, yb), cut[i][1], regions, cores, wall, levels)
    out, x_prev, y_now = [], cut[0][0], elems[0][1]
    for x, y in transitions:
        out.append((float(x_prev), float(x), float(y_now)))
        x_prev, y_now = x, y
    out.append((float(x_prev), float(cut[-1][1]), float(y_now)))
    return _free_ends(out, elems[0], elems[-1], regions, wall, rho, X, Y, cores)


STAIR_GRID_MM = 0.5  # where steps and levels may go, and how finely faults are counted
STAIR_TOOTH_MM = 4.0  # the least flat between two steps


def _stair_between(a, b, default, regions, cores, wall, levels) -> list:
    """Steps [(x, level after), ...] from a = (x0, ya) to b = (x1, yb), x0 ≤ steps ≤ x1:
    none (ya = yb), one, or two with a level ym between, whichever has the least fault
    (the length along which the cut leaves a fin or crosses a steep bend: see
    :func:`pipeline.geom.fins.cut_fault`), then the fewest steps, then the nearest ``default``.

    Faults are counted on a raster of ``STAIR_GRID_MM``: every point of the box between
    the elements is tested once for a vertical and once for a horizontal cut through it,
    and a segment's fault is its points' count (prefix sums), so all O(nx² · ny) two-step
    stairs are compared exactly on that raster in one numpy pass per level.
    """
    g = STAIR_GRID_MM
    (x0, ya), (x1, yb) = a, b
    xs = np.arange(x0, x1 + 1e-9, g) if x1 > x0 else np.array([(x0 + x1) / 2])
    ys = np.unique(np.concatenate([np.arange(levels[0], levels[1] + 1e-9, g), [ya, yb]]))
    bad_v, bad_h = _fault_raster(xs, ys, regions, cores, wall)
    ia, ib = int(np.searchsorted(ys, ya)), int(np.searchsorted(ys, yb))
    # prefix sums: along x per row (horizontal cuts), along y per column (vertical cuts)
    ph = np.concatenate([np.zeros((len(ys), 1)), np.cumsum(bad_h, axis=1)], axis=1) * g
    pv = np.concatenate([np.zeros((1, len(xs))), np.cumsum(bad_v, axis=0)], axis=0) * g

    def h(row, c0, c1):  # row's fault from column c0 to c1 (inclusive)
        return ph[row, c1 + 1] - ph[row, c0]

    def v(col, r0, r1):
        lo_, hi_ = min(r0, r1), max(r0, r1)
        return pv[hi_ + 1, col] - pv[lo_, col]

    n = len(xs)
    best = None

    def offer(key, steps):
        nonlocal best
        if best is None or key < best[0]:
            best = (key, steps)

    full = n - 1
    if ia == ib:
        offer((round(h(ia, 0, full), 6), 0, 0.0, 0.0), [])
    for k in range(n):  # one step at xs[k]
        fault = h(ia, 0, k) + v(k, ia, ib) + h(ib, k, full) if ia != ib else None
        if fault is not None:
            offer((round(fault, 6), 1, abs(float(xs[k]) - default), float(xs[k])), [(float(xs[k]), yb)])
    if best is not None and best[0][0] == 0.0:
        return best[1]
    # two steps: x1 < x2 a tooth apart, a level ym between
    tooth = int(math.ceil(STAIR_TOOTH_MM / g))
    if n > tooth:
        ha = np.array([h(ia, 0, k) for k in range(n)])
        hb = np.array([h(ib, k, full) for k in range(n)])
        k1, k2 = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        ok = k2 - k1 >= tooth
        for m in range(len(ys)):
            if m in (ia, ib):
                continue
            up = np.abs(pv[max(ia, m) + 1] - pv[min(ia, m)])  # v(col, ia, m) for every column
            down = np.abs(pv[max(ib, m) + 1] - pv[min(ib, m)])
            mid = ph[m, k2 + 1] - ph[m, k1]
            cost = ha[k1] + up[k1] + mid + down[k2] + hb[k2]
            cost = np.where(ok, np.rint(cost * 1e6) / 1e6, np.inf)
            j = int(np.argmin(cost))
            c1, c2 = int(k1.flat[j]), int(k2.flat[j])
            if np.isfinite(cost.flat[j]):
                offer((float(cost.flat[j]), 2, abs(float(xs[c1]) - default) + abs(float(xs[c2]) - default),
                       float(xs[c1])), [(float(xs[c1]), float(ys[m])), (float(xs[c2]), yb)])
    return best[1] if best is not None else [(float(xs[n // 2]), yb)]


def _fault_raster(xs, ys, regions, cores, wall):
    """(bad_v, bad_h): (len(ys), len(xs)) bools, whether a vertical / horizontal cut
    through each point there leaves a fin (:func:`pipeline.geom.fins.fin_flags`) or crosses a steep bend's
    core."""
    import shapely

    gx, gy = np.meshgrid(xs, ys)
    pts = shapely.points(gx.ravel(), gy.ravel())
    bad_v, bad_h = fin_flags(pts, regions, wall, [(0.0, 1.0), (1.0, 0.0)])
    if cores is not None and not cores.is_empty:
        inside = shapely.contains(cores, pts)
        bad_v |= inside
        bad_h |= inside
    shape = (len(ys), len(xs))
    return bad_v.reshape(shape), bad_h.reshape(shape)


def _free_ends(cut, first, last, regions, wall, rho, X, Y, cores):
    """Past the first and the last element the cut is free: where its flat end would run
    along a groove, step it to the level (within the block, rib room kept) that does not."""
    lo_y, hi_y = RIB[1] / 2 + 3.0, Y - RIB[1] / 2 - 3.0
    out = list(cut)
    # the first flat: from x = −1 to the first element's strip
    x_e, y_e = first[0], first[1]
    base = cut_fault([(0.0, y_e), (x_e - rho, y_e)], regions, cores, wall)
    if base > 0 and x_e - rho > STRIP_MM + 4:
        step = _end_step(base, lo_y, hi_y, np.arange(STRIP_MM + 3.0, x_e - rho, 1.0), regions, cores, wall,
                         lambda xs, ys: ([(0.0, ys), (xs, ys)], [(xs, ys), (xs, y_e)], [(xs, y_e), (x_e - rho, y_e)]))
        if step is not None:
            xs, ys = step
            x0, x1, y = out[0]
            out = [(x0, xs, ys), (xs, x1, y)] + out[1:]
    x_e, y_e = last[0], last[1]
    base = cut_fault([(x_e + rho, y_e), (X, y_e)], regions, cores, wall)
    if base > 0 and X - (x_e + rho) > STRIP_MM + 4:
        step = _end_step(base, lo_y, hi_y, np.arange(X - STRIP_MM - 3.0, x_e + rho, -1.0), regions, cores, wall,
                         lambda xs, ys: ([(xs, ys), (X, ys)], [(xs, y_e), (xs, ys)], [(x_e + rho, y_e), (xs, y_e)]))
        if step is not None:
            xs, ys = step
            x0, x1, y = out[-1]
            out = out[:-1] + [(x0, xs, y), (xs, x1, ys)]
    return out


def _end_step(base, lo_y, hi_y, xs_range, regions, cores, wall, segments):
    """The (x, level) of a step at a free end of the cut with less fin than ``base``
    (the first with none), or None; ``segments(x, level)`` gives the cut's three pieces."""
    best = (base, None)
    for ys in np.arange(lo_y, hi_y, 2.0):
        for xs in xs_range:
            fin = sum(cut_fault(seg, regions, cores, wall) for seg in segments(xs, ys))
            if fin < best[0] - 1e-9:
                best = (fin, (float(xs), float(ys)))
            if best[0] == 0:
                return best[1]
    return best[1]


def cut_polygon(cut, Y):
    """The front region y < f(x) (shapely Polygon), overshooting the block by 1 mm."""
    from shapely.geometry import Polygon

    pts = [(cut[0][0], -1.0), (cut[-1][1], -1.0)]
    for x0, x1, y in reversed(cut):
        pts += [(x1, y), (x0, y)]
    return Polygon(pts)


def _solids(route, dim, rods, rod_hole, bolt_d, clr, cut, cut_outer, X, Y, six, fixture, material):
    """Every solid of the fixture (manifolds), keyed by name; see the module docstring."""
    from shapely.geometry import LineString, Point, Polygon

    from pipeline.geom import channel as ch
    from pipeline.geom import solid as so

    c, R, f, H = dim["c"], dim["R"], dim["f"], dim["H"]
    h1, h2, zb, zt = dim["h1"], dim["h2"], dim["zb"], dim["zt"]
    voids = {"top": [], "bottom": [], "middle": []}
    for run in route.runs:
        # round caps: where a run meets its bend the cap tucks under the bend's rising
        # floor instead of leaving a corner sticking out on the inside of a turn (the
        # open ends run on past the block's faces, so their caps are outside it)
        foot = LineString(_open_ends(run, c, X, Y)).buffer(c / 2, cap_style="round", join_style="round", quad_segs=8)
        if run.layer == "bottom":
            voids["bottom"].append(so.prism([foot], f, h1 + DELTA))
        else:
            voids["top"].append(so.prism([foot], h2 - DELTA, H - f))
    for s in route.sections:
        plan = route.plan[s.strand]
        s_on = _arc_on(plan, s.q)
        for layer in ("bottom", "top"):
            side = -1 if s.from_layer == layer else 1  # the layer's run is before / after the hole
            floor_z, face_z = (f, h1) if layer == "bottom" else (H - f, h2)
            for slab in ch.bend_slices(plan, s_on, side, layer, R=R, c=c, floor_z=floor_z, face_z=face_z,
                                       layer_z=zb if layer == "bottom" else zt, overshoot=DELTA):
                voids[layer].append(so.hull(slab))
        voids["middle"].append(so.prism([so.circle(s.q, c / 2)], h1 - DELTA, h2 + DELTA))
    reliefs = _hole_reliefs(cut, [(s.q, c / 2) for s in route.sections], dim["wall"])
    if reliefs:
        voids["middle"].append(so.prism(reliefs, h1 - DELTA, h2 + DELTA))
    through = [so.prism([so.circle(p, rod_hole, ROD_HOLE_SEGMENTS)], -DELTA, H + DELTA) for _, p in rods]

    # margins: bolts and keys in the two x-strips, clear of channels and of the cut
    taken = [LineString(r.points).buffer(c / 2 + dim["wall"]) for r in route.runs]
    front, front_outer = cut_polygon(cut, Y), cut_polygon(cut_outer, Y)
    bolts, keys, key_solids = [], [], {"rib_bottom": [], "slot_middle": [], "rib_middle": [], "slot_top": []}
    rw, rl, rh = RIB
    for xs in (STRIP_MM / 2 + 1.0, X - STRIP_MM / 2 - 1.0):
        fy, fo = _f_at(cut, xs), _f_at(cut_outer, xs)
        # a bolt near each corner: the first spot, walking in from the corner, that keeps
        # clear of the channels and (a rib's half length further) of both cuts
        for ys in (np.arange(5.0, Y / 3, 0.5), np.arange(Y - 5.0, 2 * Y / 3, -0.5)):
            for yb in ys:
                spot = Point(xs, yb).buffer(bolt_d / 2 + dim["wall"])
                if min(abs(yb - fy), abs(yb - fo)) > rl / 2 + bolt_d / 2 + dim["wall"] + 1.0 and \
                        not any(spot.intersects(t) for t in taken):
                    bolts.append((float(xs), float(yb), bolt_d))
                    break
        rib = Polygon([(xs - rw / 2, fy - rl / 2), (xs + rw / 2, fy - rl / 2), (xs + rw / 2, fy + rl / 2),
                       (xs - rw / 2, fy + rl / 2)])
        if 0 < fy - rl / 2 and fy + rl / 2 < Y and not any(rib.buffer(clr + dim["wall"]).intersects(t) for t in taken):
            key_solids["rib_bottom"].append(so.prism([rib], h1 - DELTA, h1 + rh))
            key_solids["slot_middle"].append(so.prism([rib.buffer(clr, join_style="mitre")], h1 - DELTA,
                                                      h1 + rh + clr))
            keys.append({"rib_on": "bottom", "slot_in": "middle", "centre": [float(xs), float(fy)],
                         "size_mm": [rw, rl, rh], "along": "y"})
        for side, yc in (("front", (fy + 0.0) / 2), ("back", (fy + Y) / 2)):
            lm = min(8.0, abs(fy - (0.0 if side == "front" else Y)) - 4 * dim["wall"])
            if lm < 4.0:
                continue
            rib2 = Polygon([(xs - rw / 2, yc - lm / 2), (xs + rw / 2, yc - lm / 2), (xs + rw / 2, yc + lm / 2),
                            (xs - rw / 2, yc + lm / 2)])
            if any(rib2.buffer(clr + dim["wall"]).intersects(Point(b[0], b[1]).buffer(b[2] / 2)) for b in bolts):
                continue
            if any(rib2.buffer(clr + dim["wall"]).intersects(t) for t in taken):
                continue
            # its slot must lie wholly in the top half above that middle half
            if (side == "front" and yc + lm / 2 + clr + dim["wall"] > fo) or \
                    (side == "back" and yc - lm / 2 - clr - dim["wall"] < fo):
                continue
            key_solids["rib_middle"].append(so.prism([rib2], h2 - DELTA, h2 + rh))
            key_solids["slot_top"].append(so.prism([rib2.buffer(clr, join_style="mitre")], h2 - DELTA, h2 + rh + clr))
            keys.append({"rib_on": f"middle-{side}", "slot_in": "top", "centre": [float(xs), float(yc)],
                         "size_mm": [rw, lm, rh], "along": "z"})
    bolt_solids = [so.prism([so.circle((x, y), d / 2)], -DELTA, H + DELTA) for x, y, d in bolts]

    # inlets: the channel's open ends, and extra air inlets along long runs
    inlets, inlet_solids = _inlets(route, dim, material, fixture, X, Y, cut_outer if six else None,
                                   layers=("top",) if six else ("top", "bottom"))

    out = {"voids": {k: so.union(v) for k, v in voids.items()}, "through": so.union(through + bolt_solids),
           "rods": so.union(through), "bolt_solids": so.union(bolt_solids),
           "inlet_top": so.union(inlet_solids["top"]), "inlet_bottom": so.union(inlet_solids["bottom"]),
           "front": so.prism([front], -DELTA - 50.0, H + DELTA + 50.0),
           "front_outer": so.prism([front_outer], -DELTA - 50.0, H + DELTA + 50.0),
           "bolts": tuple(bolts), "keys": tuple(keys), "inlets": tuple(inlets), "cut": cut, "cut_outer": cut_outer}
    for k, v in key_solids.items():
        out[k] = so.union(v)
    return out


RELIEF_MIN_DEG = 60.0  # the least angle of material where the cut leaves a hole


def _cut_segments(cut):
    """The cut y = f(x) as segments: its flats and the steps between them."""
    segs = [((x0, y), (x1, y)) for x0, x1, y in cut]
    segs += [((a[1], a[2]), (a[1], b[2])) for a, b in zip(cut, cut[1:]) if abs(a[2] - b[2]) > 1e-9]
    return segs


def _relief_reach(d, r, h, extent, min_deg):
    """How far along a cut segment (from the foot of the hole's centre, mm) a relief must
    reach so that material meets the cut at ``min_deg`` or more: the wedge at the relief's
    corner E is 180° − (atan(d/u) + asin(r/|OE|)), u the distance along the segment."""
    for u in np.arange(h, extent + 1e-9, 0.05):
        if u <= 0:
            continue
        wedge = 180.0 - math.degrees(math.atan2(d, u) + math.asin(min(1.0, r / math.hypot(d, u))))
        if wedge >= min_deg:
            return float(u)
    return float(extent)


def _hole_reliefs(cut, holes, wall, min_deg: float = RELIEF_MIN_DEG) -> list:
    """Plan polygons widening vertical holes where the cut leaves them at a glancing angle.

    A cut plane at distance d < r from a hole's centre meets its wall at acos(d/r): near
    d = r that leaves a feather edge of material on the side holding the centre. Each such
    crossing gets the hull of the hole and a point E further along the cut, placed so that
    the material at E meets the cut at ``min_deg`` or more; the string, in the middle of
    the hole, is not touched, and the relief stays within the hole's own wall zone.
    """
    from shapely.geometry import MultiPoint

    from pipeline.geom import solid as so

    out = []
    for q, radius in holes:
        o = np.asarray(q, dtype=np.float64)
        r = so.circle_reach(radius)
        ring = so.circle(o, radius)
        for a, b in _cut_segments(cut):
            a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
            length = float(np.linalg.norm(b - a))
            if length < 1e-9:
                continue
            t = (b - a) / length
            foot = float(np.dot(o - a, t))  # the centre's foot on the segment's line
            d = abs(float(t[0] * (o - a)[1] - t[1] * (o - a)[0]))
            if d >= r or math.degrees(math.acos(d / r)) >= min_deg:
                continue
            h = math.sqrt(r * r - d * d)
            for sgn in (1.0, -1.0):
                at = foot + sgn * h  # where the segment leaves the hole
                if not (1e-6 < at < length - 1e-6):
                    continue
                extent = (length - foot) if sgn > 0 else foot
                u = _relief_reach(d, r, h, min(extent, h + r + wall), min_deg)
                e = a + t * (foot + sgn * u)
                out.append(MultiPoint([tuple(p) for p in ring] + [tuple(e)]).convex_hull)
    return out


def _open_ends(run, c, X, Y):
    """A run's plan polyline with its open ends carried on through the block face far
    enough that the whole flat end of the channel lies outside: by (c/2)·tan θ + 1/cos θ
    + 1 mm, θ the angle between the channel and the face's normal."""
    pts = np.asarray(run.points, dtype=np.float64)
    out = [pts]
    for head, at_end, (p, prev) in ((True, run.starts_at_end, (pts[0], pts[1])),
                                    (False, run.ends_at_end, (pts[-1], pts[-2]))):
        if not at_end:
            continue
        d = p - prev
        d = d / np.linalg.norm(d)
        normal = max(abs(d[0]), abs(d[1])) if (p[0] <= 1e-6 or p[0] >= X - 1e-6 or p[1] <= 1e-6 or
                                              p[1] >= Y - 1e-6) else 1.0
        cos_t = max(normal, 0.2)
        e = (c / 2) * math.sqrt(1 - cos_t * cos_t) / cos_t + 1 / cos_t + 1.0
        extra = p + e * d
        out = [np.vstack([[extra], out[0]])] if head else [np.vstack([out[0], [extra]])]
    return out[0]


def _arc_on(plan, q):
    from pipeline.geom.channel import _arc_of
    from pipeline.geom.polyline import cumulative_length

    pts = np.asarray(plan)
    return _arc_of(pts, cumulative_length(pts), q)


def _f_at(cut, x):
    for x0, x1, y in cut:
        if x0 <= x <= x1:
            return y
    return cut[-1][2] if x > cut[-1][1] else cut[0][2]


def _inlets(route, dim, material, fixture, X, Y, cut=None, layers=("top", "bottom")):
    """Open ends (inlet and outlet on the block's faces) and extra air inlets.

    Air inlets (thesis Fig 4.2) are holes narrower than the string and the slider, from
    the block's top face down into a top-layer run (or from the bottom face up into a
    bottom run), one every ``fixture.air_inlet_spacing_mm`` of channel; ``air_inlets:
    auto`` adds them to strands longer than twice that spacing. They keep R + c from a
    run's bends and, when ``cut`` (a six-piece staircase) is given, a wall off the cut;
    only runs on ``layers`` get them (a six-piece fixture's rods fill the space below).
    """
    from shapely import LineString, Point

    from pipeline.geom import solid as so

    c, s, R, wall = dim["c"], dim["s"], dim["R"], dim["wall"]
    d_air = min(2.0, 0.6 * min(s, dim["slider_d"]))
    spacing = float(fixture["air_inlet_spacing_mm"])
    mode = fixture["air_inlets"]
    cut_line = None
    if cut is not None:
        cut_line = LineString([p for x0, x1, y in cut for p in ((x0, y), (x1, y))])
    out, solids = [], {"top": [], "bottom": []}
    for k, path in enumerate(route.path3d):
        p = np.asarray(path)
        for end, point, inner in (("inlet", p[0], p[1]), ("outlet", p[-1], p[-2])):
            face = ("x=0" if point[0] <= 0.5 else f"x={X:.1f}" if point[0] >= X - 0.5 else
                    "y=0" if point[1] <= 0.5 else f"y={Y:.1f}")
            out_dir = (point - inner)[:2] / max(float(np.hypot(*(point - inner)[:2])), 1e-12)
            out.append({"strand": k, "kind": end, "point": [float(v) for v in point], "face": face,
                        "direction": [float(v) for v in out_dir]})
        length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        if mode == "off" or (mode == "auto" and length <= 2 * spacing):
            continue
        spots, along = [], 0.0  # (arc along the strand's channel, xy, layer)
        for r in (r for r in route.runs if r.strand == k):
            pts = np.asarray(r.points)
            if r.layer not in layers:
                along += float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) + 2 * R
                continue
            cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
            for q, sq in zip(pts, cum):
                if R + c <= sq <= cum[-1] - R - c and \
                        (cut_line is None or cut_line.distance(Point(q)) >= d_air / 2 + wall + 0.5):
                    spots.append((along + float(sq), q, r.layer))
            along += float(cum[-1]) + 2 * R
        last = -np.inf
        for w in np.arange(spacing, length - spacing / 2, spacing):
            # the first spot at or past this target, and half a spacing past the last one
            pick = next((sp for sp in spots if sp[0] >= max(w, last + spacing / 2)), None)
            if pick is None:
                break
            last, xy, layer = pick
            if layer == "top":
                solids["top"].append(so.prism([so.circle(xy, d_air / 2, AIR_BORE_SEGMENTS)], dim["zt"],
                                              dim["H"] + DELTA))
            else:
                solids["bottom"].append(so.prism([so.circle(xy, d_air / 2, AIR_BORE_SEGMENTS)], -DELTA, dim["zb"]))
            out.append({"strand": k, "kind": "air", "point": [float(xy[0]), float(xy[1])], "layer": layer,
                        "diameter_mm": d_air})
    return out, solids


def _declared_voids(m, dim, X, Y):
    """The voids the pieces leave by design, each clipped to the slab it is cut from."""
    from pipeline.geom import solid as so

    h1, h2, H = dim["h1"], dim["h2"], dim["H"]
    sb, sm, st = so.box(0, 0, 0, X, Y, h1), so.box(0, 0, h1, X, Y, h2), so.box(0, 0, h2, X, Y, H)
    items = [("channel, bottom layer", m["voids"]["bottom"] ^ sb), ("vertical holes", m["voids"]["middle"] ^ sm),
             ("channel, top layer", m["voids"]["top"] ^ st), ("rod and bolt holes", m["through"] ^ so.box(0, 0, 0, X, Y, H)),
             ("air inlets", (m["inlet_top"] ^ st) + (m["inlet_bottom"] ^ sb)),
             ("key clearance, middle", (m["slot_middle"] ^ sm) - m["rib_bottom"]),
             ("key clearance, top", (m["slot_top"] ^ st) - m["rib_middle"])]
    out = []
    for name, solid in items:
        if not solid.is_empty():
            v, t = so.arrays(solid)
            out.append((name, v, t))
    return tuple(out)


def piece_solids(m, dim, X, Y, six):
    """The fixture's pieces in assembly pose: name → manifold."""
    from pipeline.geom import solid as so

    h1, h2, H = dim["h1"], dim["h2"], dim["H"]
    bottom = (so.box(0, 0, 0, X, Y, h1) + m["rib_bottom"]) - m["voids"]["bottom"] - m["through"] - m["inlet_bottom"]
    middle = ((so.box(0, 0, h1, X, Y, h2) - m["slot_middle"]) + m["rib_middle"]) - m["voids"]["middle"] - m["through"]
    top = so.box(0, 0, h2, X, Y, H) - m["voids"]["top"] - m["through"] - m["inlet_top"] - m["slot_top"]
    front, outer = m["front"], m["front_outer"]
    pieces = {}
    if six:
        pieces["top-front"], pieces["top-back"] = top ^ outer, top - outer
    else:
        pieces["top"] = top
    pieces["middle-front"], pieces["middle-back"] = middle ^ front, middle - front
    if six:
        pieces["bottom-front"], pieces["bottom-back"] = bottom ^ outer, bottom - outer
    else:
        pieces["bottom"] = bottom
    return {name: _drop_slivers(solid) for name, solid in pieces.items()}


def _drop_slivers(solid, min_volume_mm3: float = 1e-3):
    """A piece less the zero-volume shells booleans can leave where faces coincide
    (real fragments are kept, and verify rejects a piece in two)."""
    from pipeline.geom import solid as so

    parts = solid.decompose()
    if len(parts) < 2:
        return solid
    return so.union([p for p in parts if abs(p.volume()) >= min_volume_mm3])


def removal_moves(pieces, dim, X, Y, cut, six, cut_outer=None) -> dict:
    """name → (order, moves): the removal sequence of the module docstring; each half
    slides until it is clear of the block's footprint (1 mm beyond)."""
    ys = [y for _, _, y in cut]
    df, db = max(ys) + 1.0, Y - min(ys) + 1.0
    yo = [y for _, _, y in (cut_outer or cut)]
    dfo, dbo = max(yo) + 1.0, Y - min(yo) + 1.0
    lift, drop = dim["lift"], dim["drop"]
    if six:
        plan = [("top-front", [(0, 0, lift), (0, -dfo, 0)]), ("top-back", [(0, 0, lift), (0, dbo, 0)]),
                ("middle-front", [(0, -df, 0)]), ("middle-back", [(0, db, 0)]),
                ("bottom-front", [(0, 0, -drop), (0, -dfo, 0)]), ("bottom-back", [(0, 0, -drop), (0, dbo, 0)])]
    else:
        plan = [("top", [(0, 0, lift)]), ("middle-front", [(0, -df, 0)]), ("middle-back", [(0, db, 0)]),
                ("bottom", [(0, 0, -drop)])]
    return {name: (i + 1, tuple(tuple(float(v) for v in mv) for mv in moves)) for i, (name, moves) in enumerate(plan)}


def _parts(m, dim, X, Y, six, printer, route, rods, rod_hole, rod_top):
    """Parts in print pose with their assembly transforms and removal moves; a piece
    larger than the bed prints as tiles (see :func:`tile_cuts`). The air accessories
    (:mod:`pipeline.air`) come off first."""
    from pipeline import air
    from pipeline.geom import solid as so
    from pipeline.geom.grid import snap

    pieces = piece_solids(m, dim, X, Y, six)
    moves = removal_moves(pieces, dim, X, Y, m["cut"], six, m["cut_outer"])
    cuts, long_side_x = tile_cuts(m, dim, X, Y, printer, route, rods, rod_hole)
    fittings = air.inlet_fittings(m["inlets"], dim, X, Y)
    plates = air.manifold_plates(m["inlets"], dim, X, Y, m["bolts"], rods, rod_hole, rod_top, cuts)
    first = len(fittings) + len(plates)
    order_of = {name: (order + first, mv) for name, (order, mv) in moves.items()}
    flips = {name: name.startswith("top") for name in pieces}
    solids = dict(pieces)
    for k, (name, solid, mv) in enumerate(fittings):
        order_of[name], flips[name], solids[name] = (k + 1, mv), False, solid
    for k, (name, solid, mv, flip) in enumerate(plates):
        order_of[name], flips[name], solids[name] = (len(fittings) + k + 1, mv), flip, solid
    parts, notes = [], []
    if cuts:
        notes.append(f"the block is {X:.0f} mm long: every piece prints as {len(cuts) + 1} tiles, joined by "
                     f"dovetails at x = " + ", ".join(f"{x:.1f}" for x, _ in cuts) + " mm (glue them)")
    for name, solid in solids.items():
        tiled = cuts and not name.startswith("inlet-fitting")
        tiles = _tiles(solid, cuts, X, Y, dim["H"]) if tiled else [solid]
        for k, tile in enumerate(tiles):
            flip = flips[name]
            # print pose: the top pieces upside down (their flat top face on the bed);
            # the block's x along the bed's long side unless the tiles are too wide
            to_print = so.transform_matrix(rotation_deg_about_x=180.0 if flip else 0.0,
                                           rotation_deg_about_z=0.0 if long_side_x else 90.0)
            placed = so.apply(tile, to_print)
            x0, y0, z0 = placed.bounding_box()[:3]
            to_print[:3, 3] = snap((-x0, -y0, -z0))
            verts, tris = so.arrays(so.apply(tile, to_print))
            back = so.rigid_inverse(to_print)
            order, mv = order_of[name]
            role = ("arrangement-" + name.split("-")[0]) if name in pieces else name.rsplit("-", 1)[0] \
                if name.startswith("inlet-fitting") else "air-manifold"
            parts.append(Part(name=name if len(tiles) == 1 else f"{name}-{k + 1}", role=role, colour=COLOURS.get(name, COLOURS["inlet-fitting"]),
                              vertices=verts, triangles=tris,
                              assembly_transform=tuple(tuple(round(float(v), 9) for v in row) for row in back),
                              removal_order=order, moves=mv, piece=name))
    return parts, notes, tuple((float(x), tuple(float(y) for y in ys)) for x, ys in cuts)


AIR_BORE_SEGMENTS = 16  # an extra air inlet's bore is a 16-gon


def tile_cuts(m, dim, X, Y, printer, route, rods, rod_hole):
    """Where pieces too large for the bed are cut into tiles, and the dovetails across
    each cut: ([(x, (tab y, ...)), ...], whether x runs along the bed's long side).

    Cuts are planes x = const (across the cut axis, so a tile of any piece moves with its
    piece), spread evenly and shifted clear of every vertical hole and rod; each joint
    gets up to two dovetail tabs where a tab and a wall around it meet no channel, hole,
    bolt, key or (six-piece) the staircase. Raises ValueError when the block is wider
    than the bed's long side or no joint can be placed.
    """
    from shapely.geometry import LineString, Point, Polygon
    from shapely.ops import unary_union

    from pipeline.geom import solid as so

    short, long_ = sorted(float(b) for b in printer["bed_mm"][:2])
    if max(X, Y) <= long_ and min(X, Y) <= short:
        return [], X >= Y
    if Y > long_:
        raise ValueError(f"the block is {Y:.0f} mm across the cut axis, more than the bed's {long_:.0f} mm")
    along = long_ if Y <= short else short
    long_side_x = Y <= short
    usable = along - TAB[2] - 2.0
    n = int(math.ceil(X / usable))
    c, wall = dim["c"], dim["wall"]
    keep_out = [LineString(r.points).buffer(c / 2 + wall) for r in route.runs]
    keep_out += [Point(s.q).buffer(c / 2 + wall) for s in route.sections]
    keep_out += [Point(p).buffer(rod_hole + wall) for _, p in rods]
    keep_out += [Point(x, y).buffer(d / 2 + wall) for x, y, d in m["bolts"]]
    keep_out += [Point(k["centre"]).buffer(max(k["size_mm"][:2]) / 2 + 2 * wall) for k in m["keys"]]
    keep_out += [Point(i["point"][:2]).buffer(2 + wall) for i in m["inlets"] if i["kind"] == "air"]
    for cut in (m["cut"], m["cut_outer"]):  # a tab stays within one half
        keep_out.append(LineString([p for x0, x1, y in cut for p in ((x0, y), (x1, y))]).buffer(wall))
    # what a tile cut must not run along (closer than a wall, nearly parallel): the
    # voids of each slab in plan, one region per slab (a groove of one layer is
    # material in the others)
    grooves = _groove_regions(route, dim, rods, rod_hole)
    cores = _bend_cores(route, dim)
    common = [Point(x, y).buffer(d / 2) for x, y, d in m["bolts"]]
    # a tile cut along a step would leave a fin too (the steps are their own region: near
    # a step the nearest edge would otherwise always be the step's)
    stairs = unary_union([LineString([p for x0, x1, y in cut for p in ((x0, y), (x1, y))]).buffer(0.01)
                          for cut in (m["cut"], m["cut_outer"])])
    slots = [Polygon([(k["centre"][0] - w / 2, k["centre"][1] - ln / 2), (k["centre"][0] + w / 2, k["centre"][1] - ln / 2),
                      (k["centre"][0] + w / 2, k["centre"][1] + ln / 2), (k["centre"][0] - w / 2, k["centre"][1] + ln / 2)])
             for k in m["keys"] for w, ln in [(k["size_mm"][0] + 2 * dim["clr"], k["size_mm"][1] + 2 * dim["clr"])]]
    # an air bore rises through the solid ceiling (floor) over its groove, where in plan it
    # hides inside the groove: so the bores are a region of their own too (16-gons)
    air = {layer: [Point(i["point"][:2]).buffer(so.circle_reach(i["diameter_mm"] / 2, AIR_BORE_SEGMENTS))
                   for i in m["inlets"] if i["kind"] == "air" and i.get("layer") == layer]
           for layer in ("top", "bottom")}
    voids = [unary_union([grooves["top"]] + common + slots + air["top"]),
             unary_union([Point(s.q).buffer(c / 2) for s in route.sections] + [Point(p).buffer(rod_hole) for _, p in rods]
                         + common + slots),
             unary_union([grooves["bottom"]] + common + slots + air["bottom"]), stairs,
             unary_union(air["top"] + air["bottom"] + common)]
    blocked = unary_union(keep_out)
    root, tip, depth = TAB
    cuts = []
    for k in range(1, n):
        nominal = k * X / n
        found = None
        prev = cuts[-1][0] if cuts else 0.0
        for shift in sorted(np.arange(-X / (2 * n) + 2, X / (2 * n) - 2, 0.5), key=abs):
            xc = nominal + shift
            if xc - prev > usable or (k == n - 1 and X - xc > usable) or xc - prev < depth + 10:
                continue
            if cut_fault([(xc, 0.0), (xc, Y)], voids, cores, wall) > 0 or \
                    cut_fault([(xc + depth, 0.0), (xc + depth, Y)], voids, cores, wall) > 0:
                continue
            ok = []
            for yc in np.arange(tip / 2 + 2 * wall, Y - tip / 2 - 2 * wall, 0.5):
                tab = Polygon([(xc - 0.01, yc - root / 2), (xc + depth, yc - tip / 2), (xc + depth, yc + tip / 2),
                               (xc - 0.01, yc + root / 2)])
                if not tab.buffer(wall).intersects(blocked):
                    ok.append(float(yc))
            if ok:
                tabs = (ok[0], ok[-1]) if ok[-1] - ok[0] > tip + 2 * wall else (ok[len(ok) // 2],)
                found = (float(xc), tabs)
                break
        if found is None:
            raise ValueError(f"no place to cut the {X:.0f} mm block into tiles near x = {nominal:.0f} mm")
        cuts.append(found)
    return cuts, long_side_x


def _tiles(solid, cuts, X, Y, H):
    """The tiles of one piece: plan strips between the cuts, each with the dovetails
    that stick out of it into the next strip."""
    from shapely.geometry import Polygon, box

    from pipeline.geom import solid as so

    root, tip, depth = TAB
    edges = [-5.0] + [x for x, _ in cuts] + [X + 5.0]
    tabs = [[Polygon([(x - 0.01, y - root / 2), (x + depth, y - tip / 2), (x + depth, y + tip / 2),
                      (x - 0.01, y + root / 2)]) for y in ys] for x, ys in cuts]
    out = []
    for k in range(len(edges) - 1):
        region = box(edges[k], -5.0, edges[k + 1], Y + 5.0)
        if k < len(cuts):
            for t in tabs[k]:
                region = region.union(t)
        if k > 0:
            for t in tabs[k - 1]:
                region = region.difference(t)
        out.append(_drop_slivers(solid ^ so.prism([region], -60.0, H + 60.0)))
    return out


def _removal_notes(parts):
    out = ["Take out the clamp bolts."]
    for p in sorted({p.piece: p for p in parts}.values(), key=lambda p: p.removal_order):
        words = []
        for dx, dy, dz in p.moves:
            if dz:
                words.append(f"{'up' if dz > 0 else 'down'} {abs(dz):.1f} mm")
            if dx:
                words.append(f"{'right (+x)' if dx > 0 else 'left (−x)'} {abs(dx):.1f} mm")
            if dy:
                words.append(f"{'back (+y)' if dy > 0 else 'forward (−y)'} {abs(dy):.1f} mm")
        out.append(f"{p.removal_order}. {p.piece}: " + ", then ".join(words))
    return out


def _stats(route, dim, m):
    from pipeline.geom import channel as ch

    lengths = [ch.path_length(p) for p in route.path3d]
    vertical_bends = 2 * len(route.sections)
    plan_turn = sum(ch.turning_deg(r.points) for r in route.runs)
    min_r = min((ch.min_plan_radius(r.points) for r in route.runs), default=math.inf)
    total = float(sum(lengths))
    turns = vertical_bends + plan_turn / 90.0
    return {"channel_length_mm": [round(x, 3) for x in lengths], "channel_length_total_mm": round(total, 3),
            "vertical_bends": vertical_bends, "plan_turning_deg": round(plan_turn, 3),
            "turns_90_equivalent": round(turns, 3),
            "turns_per_470_mm": round(turns * RIG_MODULE_MM / total, 3) if total else 0.0,
            "rig": {"travel_mm": RIG_LENGTH_MM, "turns_per_470_mm": RIG_TURNS},
            "min_plan_radius_mm": round(min_r, 3) if math.isfinite(min_r) else None,
            "bend_radius_mm": round(dim["R"], 3), "slider_min_radius_mm": round(dim["r_slider"], 3),
            "air_inlets": sum(1 for i in m["inlets"] if i["kind"] == "air")}
