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
accessories (:mod:`pipeline.arrangement.air`: inlet fittings slide off along the string, manifold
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

from pipeline import fits
from pipeline.arrangement.block import STRIP_MM, Block
from pipeline.arrangement.exits import exits
from pipeline.arrangement.parts import printed_parts, removal_notes
from pipeline.arrangement.solids import block_solids, declared_voids
from pipeline.arrangement.stairs import staircase, steps_clear_of_grooves
from pipeline.arrangement.stats import channel_stats
from pipeline.artifacts import Arrangement, BlockFrame, Heights, Rejected, SliderFit
from pipeline.geom.polyline import frozen


def arrangement(diagram, layout, knot, material, fixture, tolerance, printer) -> Arrangement:
    """The arrangement fixture for the layout's loose configuration (module docstring).

    Parameters
    ----------
    diagram : Diagram
    layout : Layout
        Its loose strands, rods, vertical sections and occlusion axis.
    knot : KnotSpec
    material, fixture, printer : Material, Fixture, Printer (pipeline.params)
    tolerance : Tolerance

    Returns
    -------
    Arrangement, or Rejected
        :class:`~pipeline.artifacts.Rejected` when the fixture cannot be built for this
        candidate: the runner then has the layout plan the next (:mod:`pipeline.candidates`).
    """
    if layout.variant == "spool":
        from pipeline.arrangement.spool import spool_plan

        plan = spool_plan(diagram, layout, material, fixture, tolerance)
        return Arrangement(variant="spool", channel_mm=0.0, frame=None, block_mm=(0.0, 0.0, 0.0), heights=None,
                           bend_radius_mm=0.0, slider=None, string_path=(), plan_runs=(), sections=(), cut=(), cut_outer=(),
                           rods=(), rod_radius_mm=float(fixture.rod_diameter_mm) / 2, rod_z_mm=(0.0, 0.0),
                           bolts=(), alignment_keys=(), inlets=(), parts=(), tiles=(), tiles_y=(), voids=(), free_below_mm=0.0,
                           rods_straight_above_mm=0.0,
                           removal_notes=(), stats=None, spool=plan, notes=())
    try:
        return _fixture(diagram, layout, material, fixture, tolerance, printer)
    except ValueError as exc:
        return Rejected("arrangement", layout.variant, float(layout.channel_mm),
                        f"the {layout.variant} fixture ({layout.channel_mm:g} mm channel) cannot be built: {exc}")


# --------------------------------------------------------------------- fixture


def _rot(points, axis_deg):
    a = math.radians(axis_deg)
    ca, sa = math.cos(a), math.sin(a)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([ca * p[:, 0] + sa * p[:, 1], -sa * p[:, 0] + ca * p[:, 1]])


def _fixture(diagram, layout, material, fixture, tolerance, printer) -> Arrangement:
    """The four- or six-piece fixture (module docstring) in five steps: the route and the
    block's plan (1–3, :func:`_route`), the cuts (4, :func:`_cuts`), the solids and parts
    (5). Raises ValueError when it cannot be built."""
    dim = Block.for_layout(layout, material, fixture, tolerance)
    six = layout.variant == "six-piece"
    axis = float(layout.occlusion.axis_deg) if layout.occlusion is not None else 0.0
    rod_r = float(fixture.rod_diameter_mm) / 2
    rod_hole = fits.hole_radius(2 * rod_r, 2 * dim.clr, printer)  # rods slide through: clearance all round
    final, lo, X, Y, rods = _route(diagram, layout, dim, axis, rod_hole, six)
    cut, cut_outer = _cuts(final, dim, rods, rod_hole, X, Y, six)

    # 5. solids
    m_solids = block_solids(final, dim, rods, rod_hole, printer, cut, cut_outer, X, Y, six, fixture, material)
    free_below = dim.drop + 1.0
    rod_z = (-free_below, -free_below + float(fixture.rod_height_mm))
    parts, notes_r, tiles, tiles_y = printed_parts(m_solids, dim, X, Y, six, printer, final, rods, rod_hole, rod_z[1])
    stats = channel_stats(final, dim, m_solids)
    heights = Heights(**{k: round(getattr(dim, k), 6) for k in ("f", "zb", "h1", "h2", "zt", "H")})
    if six and rod_z[1] < dim.H + dim.lift:
        raise ValueError(f"the rods ({fixture.rod_height_mm:g} mm) end below the top halves' lift "
                         f"({dim.H + dim.lift + free_below:.1f} mm above the base needed)")
    return Arrangement(
        variant=layout.variant, channel_mm=dim.c,
        frame=BlockFrame(axis_deg=axis, offset=(float(lo[0]), float(lo[1]))),
        block_mm=(X, Y, float(dim.H)), heights=heights, bend_radius_mm=float(dim.R),
        slider=SliderFit(diameter_mm=dim.slider_d, length_mm=dim.slider_l, min_bend_radius_mm=dim.r_slider),
        string_path=tuple((diagram.strands[k].id, frozen(p)) for k, p in enumerate(final.path3d)),
        plan_runs=tuple((r.strand, r.layer, frozen(r.points)) for r in final.runs),
        sections=tuple({"key": s.key, "strand": s.strand, "q": list(s.q), "t": list(s.t), "from": s.from_layer,
                        "to": s.to_layer} for s in final.sections),
        cut=tuple(cut), cut_outer=tuple(cut_outer), rods=tuple((i, (float(p[0]), float(p[1]))) for i, p in rods), rod_radius_mm=rod_r,
        rod_z_mm=rod_z, bolts=m_solids["bolts"], alignment_keys=m_solids["keys"], inlets=m_solids["inlets"],
        parts=tuple(parts), tiles=tiles, tiles_y=tiles_y, voids=declared_voids(m_solids, dim, X, Y), free_below_mm=float(free_below),
        rods_straight_above_mm=float(dim.lift) if six else 0.0,
        removal_notes=tuple(removal_notes(parts)), stats=stats, spool=None, notes=tuple(notes_r))


def _route(diagram, layout, dim, axis, rod_hole, six):
    """Steps 1–3: the channel's route in the block frame and the block's plan rectangle.

    Returns ``(route, lo, X, Y, rods)``: the :func:`pipeline.geom.channel.build_route`
    result, the block's corner in the rotated layout frame (mm), the block's plan size
    (mm) and the six-piece rods [(id, (x, y))] in the block frame (empty for four pieces).
    """
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    from pipeline.geom import channel as ch
    from pipeline.geom.bends import bend_limited
    from pipeline.geom.grid import snap
    from pipeline.geom.topology import check_signed_code

    c, R, wall = dim.c, dim.R, dim.wall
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
                              bend_radius_mm=R, z_bottom=dim.zb, z_top=dim.zt, extend=extend)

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
    extend = exits(first, strands, lo, X, Y, dim, [p - lo for _, p in rods], rod_hole)
    final = route(lo, extend)
    rods = [(i, p - lo) for i, p in rods]
    # 3. the top view keeps the knot; each crossing's over pass is on the top layer
    fault = ch.top_view_fault(final.path3d, ref, visits, final.layer_z, [st.id for st in diagram.strands])
    if fault:
        raise ValueError(f"the channel's {fault}")
    return final, lo, X, Y, rods


def _cuts(route, dim, rods, rod_hole, X, Y, six):
    """Step 4: the cut y = f(x) through every vertical element, and the six-piece top and
    bottom halves' cut through the rods only (``cut`` again for four pieces):
    (cut, cut_outer), each [(x0, x1, y), ...] in mm (:mod:`pipeline.arrangement.stairs`)."""
    c, wall, clr = dim.c, dim.wall, dim.clr
    # (half-widths as the layout's occlusion plan spaced them; see layout/vertical_elements.py)
    inside = (dim.s / 2 + clr + c / 2) / 2  # a step through a section's hole: string-side clear
    elems = [(s.q[0], s.q[1], (c + wall + clr) / 2, s.key, inside) for s in route.sections]
    elems += [(float(p[0]), float(p[1]), rod_hole + wall, f"rod {i}", None) for i, p in rods]
    cut = staircase(elems, X)
    # The top and bottom pieces (six-piece) hold only the rods among the vertical
    # elements: the string leaves their grooves as they lift or drop, before they slide.
    # So their cut passes through the rods alone, stepping where it runs along no groove.
    rod_elems = [e for e in elems if e[4] is None]
    cut_outer = steps_clear_of_grooves(staircase(rod_elems, X), rod_elems, route, dim, rods, rod_hole, X, Y) \
        if six else cut
    return cut, cut_outer
