"""The arrangement's parts: the pieces (and their tiles) and air accessories in print pose,
with their assembly transforms, removal order and moves (mm), and the removal in words."""

from __future__ import annotations

from pipeline.arrangement import air
from pipeline.arrangement.solids import piece_solids
from pipeline.arrangement.tiles import tile_cuts, tile_solids
from pipeline.artifacts import Part

COLOURS = {"inlet-fitting": "#9a9a9a", "air-manifold-top": "#b0b0b0", "air-manifold-bottom": "#b0b0b0",
           "top": "#4f7cac", "middle-front": "#e0a030", "middle-back": "#c8553d", "bottom": "#5a9e6f",
           "top-front": "#4f7cac", "top-back": "#7fa7d0", "bottom-front": "#5a9e6f", "bottom-back": "#8cc09b"}


def removal_moves(pieces, dim, X, Y, cut, six, cut_outer=None) -> dict:
    """name → (order, moves): the removal sequence of the module docstring; each half
    slides until it is clear of the block's footprint (1 mm beyond)."""
    ys = [y for _, _, y in cut]
    df, db = max(ys) + 1.0, Y - min(ys) + 1.0
    yo = [y for _, _, y in (cut_outer or cut)]
    dfo, dbo = max(yo) + 1.0, Y - min(yo) + 1.0
    lift, drop = dim.lift, dim.drop
    if six:
        plan = [("top-front", [(0, 0, lift), (0, -dfo, 0)]), ("top-back", [(0, 0, lift), (0, dbo, 0)]),
                ("middle-front", [(0, -df, 0)]), ("middle-back", [(0, db, 0)]),
                ("bottom-front", [(0, 0, -drop), (0, -dfo, 0)]), ("bottom-back", [(0, 0, -drop), (0, dbo, 0)])]
    else:
        plan = [("top", [(0, 0, lift)]), ("middle-front", [(0, -df, 0)]), ("middle-back", [(0, db, 0)]),
                ("bottom", [(0, 0, -drop)])]
    return {name: (i + 1, tuple(tuple(float(v) for v in mv) for mv in moves)) for i, (name, moves) in enumerate(plan)}


def printed_parts(m, dim, X, Y, six, printer, route, rods, rod_hole, rod_top):
    """Parts in print pose with their assembly transforms and removal moves; a piece
    larger than the bed prints as tiles (see :func:`tile_cuts`). The air accessories
    (:mod:`pipeline.arrangement.air`) come off first."""
    from pipeline.geom import solid as so
    from pipeline.geom.grid import snap

    pieces = piece_solids(m, dim, X, Y, six)
    moves = removal_moves(pieces, dim, X, Y, m["cut"], six, m["cut_outer"])
    cuts, ycuts, long_side_x = tile_cuts(m, dim, X, Y, printer, route, rods, rod_hole)
    fittings = air.inlet_fittings(m["inlets"], dim, X, Y)
    plates = air.manifold_plates(m["inlets"], dim, X, Y, m["bolts"], rods, rod_hole, rod_top, cuts, ycuts)
    first = len(fittings) + len(plates)
    order_of = {name: (order + first, mv) for name, (order, mv) in moves.items()}
    flips = {name: name.startswith("top") for name in pieces}
    solids = dict(pieces)
    for k, (name, solid, mv) in enumerate(fittings):
        order_of[name], flips[name], solids[name] = (k + 1, mv), False, solid
    for k, (name, solid, mv, flip) in enumerate(plates):
        order_of[name], flips[name], solids[name] = (len(fittings) + k + 1, mv), flip, solid
    parts, notes = [], []
    if cuts and not ycuts:
        notes.append(f"the block is {X:.0f} mm long: every piece prints as {len(cuts) + 1} tiles, joined by "
                     f"dovetails at x = " + ", ".join(f"{x:.1f}" for x, _ in cuts) + " mm (glue them)")
    elif ycuts:
        notes.append(f"the block is {X:.0f} × {Y:.0f} mm: every piece prints as {len(cuts) + 1 + len(ycuts)} tiles, "
                     f"strips joined by dovetails at x = " + (", ".join(f"{x:.1f}" for x, _ in cuts) or "none")
                     + " mm, each strip's tiles at y = "
                     + "; ".join(f"{y:.1f}" for _, _, y, _ in ycuts) + " mm (glue them)")
    for name, solid in solids.items():
        tiled = (cuts or ycuts) and not name.startswith("inlet-fitting")
        tiles = tile_solids(solid, cuts, X, Y, dim.H, ycuts) if tiled else [solid]
        # cut both ways, a piece that does not reach a tile has none there, and one that
        # leaves it and comes back (its cut to the other half meanders) has an island
        # each time: each island prints as a tile of its own, glued to its neighbours
        tiles = [island for t in tiles if not t.is_empty() for island in _islands(t)]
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
    return (parts, notes, tuple((float(x), tuple(float(y) for y in ys)) for x, ys in cuts),
            tuple((float(x0), float(x1), float(y), tuple(float(t) for t in ts)) for x0, x1, y, ts in ycuts))


def _islands(tile) -> list:
    """A tile's connected volumes, lowest corner first (one, unless the tile is cut both ways)."""
    parts = tile.decompose()
    if len(parts) < 2:
        return [tile]
    return sorted(parts, key=lambda p: tuple(round(float(v), 6) for v in p.bounding_box()))


def removal_notes(parts):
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
