"""Air supply of the arrangement fixture: inlet fittings and manifold plates.

The thesis pushed the string through the channel with pressurised air behind a slider
(§4.1); the Carrick bend needed extra air inlets along its runs fed by manifold plates
(Fig 4.2). Both are printed accessories that come off before the fixture's pieces:

* **inlet fitting**, one per strand, pressed against the block face at the channel's
  inlet: a straight bore on the channel axis that the string's tail passes through
  (string + 1 mm), and a hose barb on top for a 6/4 mm air tube whose 3 mm bore joins
  the string bore; it slides off along the string;
* **manifold plate** over the top face (and, four-piece only, under the bottom face) when
  the channel has extra air inlets: grooves on the face that meets the block join every
  inlet hole to a header that ends in a 4 mm tube socket at the block's x = 0 face. Clamp
  bolts (and in a six-piece fixture the rods) pass through it; it lifts (or drops) off.

In a six-piece fixture the rods stand through the space below the block too, so the
channel gets extra air inlets only from the top (the arrangement stage places them so).
All lengths in mm, assembly frame.
"""

from __future__ import annotations

import numpy as np

from pipeline.arrangement.block import DELTA
from pipeline.fits import PLATE, ROD_HOLE_SEGMENTS, TAB

AIR_BORE_SEGMENTS = 16  # an extra air inlet's bore is a 16-gon
FITTING = {"depth": 12.0, "width": 16.0, "height": 16.0, "barb_od": 6.2, "barb_len": 8.0, "air_bore": 3.0}
FACE_NORMALS = {"x=0": (-1.0, 0.0), "y=0": (0.0, -1.0)}


def face_normal(face: str, X: float, Y: float):
    if face in FACE_NORMALS:
        return np.array(FACE_NORMALS[face])
    return np.array([1.0, 0.0]) if face.startswith("x=") else np.array([0.0, 1.0])


def inlets_and_bores(route, dim, material, fixture, X, Y, cut=None, layers=("top", "bottom")):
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

    c, s, R, wall = dim.c, dim.s, dim.R, dim.wall
    d_air = min(2.0, 0.6 * min(s, dim.slider_d))
    spacing = float(fixture.air_inlet_spacing_mm)
    mode = fixture.air_inlets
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
                solids["top"].append(so.prism([so.circle(xy, d_air / 2, AIR_BORE_SEGMENTS)], dim.zt,
                                              dim.H + DELTA))
            else:
                solids["bottom"].append(so.prism([so.circle(xy, d_air / 2, AIR_BORE_SEGMENTS)], -DELTA, dim.zb))
            out.append({"strand": k, "kind": "air", "point": [float(xy[0]), float(xy[1])], "layer": layer,
                        "diameter_mm": d_air})
    return out, solids


def inlet_fittings(inlets, dim, X, Y):
    """(name, solid, moves) per strand inlet; see the module docstring."""
    from pipeline.geom import solid as so

    f, s = FITTING, dim.s
    out = []
    for inlet in (i for i in inlets if i["kind"] == "inlet"):
        n = face_normal(inlet["face"], X, Y)
        t = np.array([-n[1], n[0]])
        p = np.asarray(inlet["point"], dtype=np.float64)
        d = np.asarray(inlet.get("direction", n), dtype=np.float64)
        # local frame: u along n (out of the face), v along the face, z up; the string bore
        # follows the channel's own direction out of the face, v = u·tan θ
        tan = float(np.clip((d @ t) / max(d @ n, 1e-6), -4.0, 4.0))
        depth = f["depth"]
        width = f["width"] + 2 * depth * abs(tan)
        v_mid = depth / 2 * tan
        body = so.box(0.0, -width / 2 + depth * tan / 2, -f["height"] / 2, depth, width / 2 + depth * tan / 2,
                      f["height"] / 2)
        barb = so.prism([so.circle((depth / 2, v_mid), f["barb_od"] / 2)], f["height"] / 2 - 0.5,
                        f["height"] / 2 + f["barb_len"])
        bore_len = depth * np.hypot(1.0, tan) + 2.0
        string_bore = so.prism([so.circle((0.0, 0.0), (s + 1.0) / 2)], -depth - width, bore_len)  # oblique: start well back
        # about y by +90° (its axis onto +x), then about z by the bore's angle
        about_y = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0]])
        about_z = np.zeros((3, 4))
        about_z[:, :3] = so.rotation_z(float(np.degrees(np.arctan(tan))))
        string_bore = so.apply(so.apply(string_bore, about_y), about_z)
        air_bore = so.prism([so.circle((depth / 2, v_mid), f["air_bore"] / 2)], 0.0,
                            f["height"] / 2 + f["barb_len"] + 1.0)
        local = ((body + barb) - string_bore) - air_bore
        m = np.array([[n[0], t[0], 0.0, p[0]], [n[1], t[1], 0.0, p[1]], [0.0, 0.0, 1.0, p[2]]])
        solid = so.apply(local, m)
        move = (float(20.0 * n[0]), float(20.0 * n[1]), 0.0)
        out.append((f"inlet-fitting-{inlet['strand'] + 1}", solid, (move,)))
    return out


def manifold_plates(inlets, dim, X, Y, bolts, rods, rod_hole, rod_top, tiles, tiles_y=()):
    """(name, solid, moves, flip) per plate; the header keeps clear of tile dovetails
    and of the y joints (``tiles_y``: (x0, x1, y, tab xs)), and a spur of the y joints'
    dovetails."""
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    from pipeline.geom import solid as so

    p, H = PLATE, dim.H
    out = []
    for layer in ("top", "bottom"):
        points = [np.asarray(i["point"][:2]) for i in inlets if i["kind"] == "air" and i.get("layer") == layer]
        if not points:
            continue
        keep = p["groove_w"] / 2 + dim.wall
        obstacles = [(np.asarray(q), rod_hole + keep) for _, q in rods]
        obstacles += [(np.array([x, y]), d / 2 + keep) for x, y, d in bolts]
        y_h = _header_y(points, Y, tiles, bolts, obstacles, tiles_y)
        lines = [LineString([(-2.0, y_h), (max(q[0] for q in points), y_h)])]
        # a spur runs along y: it keeps a wall from every tile joint and its dovetails,
        # and crosses a y joint clear of its dovetails
        joints = [(float(x), float(x) + TAB[2]) for x, _ in tiles]
        joints += [(t - TAB[1] / 2, t + TAB[1] / 2) for _, _, _, ts in tiles_y for t in ts]
        runs = []  # (x, y0, y1): the spurs so far, along y; another keeps a groove and a wall from each
        for q in points:
            spur = _spur(q, y_h, obstacles, joints, keep, runs, p["groove_w"] + dim.wall)
            if spur is None:
                raise ValueError(f"no way for a manifold groove from the air inlet at ({q[0]:.1f}, {q[1]:.1f}) mm "
                                 f"to the header past the rods and bolts")
            lines.append(spur)
            end = spur.coords[-1]
            if abs(end[1] - y_h) < 1e-9:  # it runs to the header (not into another spur)
                runs.append((float(end[0]), float(min(end[1], spur.coords[-2][1])),
                             float(max(end[1], spur.coords[-2][1]))))
        grooves = unary_union([ln.buffer(p["groove_w"] / 2) for ln in lines])
        t, g = p["thickness"], p["groove_d"]
        if layer == "top":
            z0, z1, gz0, gz1, zs = H, H + t, H - 1.0, H + g, H + g / 2
        else:
            z0, z1, gz0, gz1, zs = -t, 0.0, -g, 1.0, -g / 2
        plate = so.box(0.0, 0.0, z0, X, Y, z1) - so.prism([grooves], gz0, gz1)
        socket = so.prism([so.circle((0.0, 0.0), p["socket_d"] / 2)], -1.0, p["socket_len"])
        about_y = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, y_h], [-1.0, 0.0, 0.0, zs]])
        socket = so.apply(socket, about_y)
        holes = [so.prism([so.circle((x, y), d / 2)], z0 - 1, z1 + 1) for x, y, d in bolts]
        holes += [so.prism([so.circle(q, rod_hole, ROD_HOLE_SEGMENTS)], z0 - 1, z1 + 1) for _, q in rods]
        plate = (plate - socket) - so.union(holes)
        if layer == "top":
            lift = (rod_top - H + 1.0) if rods else 10.0
            moves = ((0.0, 0.0, float(lift)),)
        else:
            moves = ((0.0, 0.0, -10.0),)
        out.append((f"air-manifold-{layer}", plate, moves, layer == "top"))
    return out


def _spur(q, y_h, obstacles, joints=(), keep=0.0, runs=(), apart=0.0):
    """A groove from an air inlet to the header: straight across, or with a jog along x
    first, keeping clear of every hole in ``obstacles`` ((centre, clearance) pairs); its
    run along y keeps ``keep`` (mm, half a groove and a wall) from every tile joint's band
    ``joints`` ((x0, x1): the cut plane and its dovetails), where a wall would be thin,
    and ``apart`` (mm, a groove and a wall) from the earlier spurs' ``runs`` ((x, y0, y1))
    beside it. An inlet beside an earlier spur's run joins it along x instead."""
    from shapely.geometry import LineString, Point

    for x, y0, y1 in runs:  # beside an earlier spur: a stub along x into it
        if 1e-9 < abs(q[0] - x) < apart and y0 <= q[1] <= y1:
            stub = LineString([(q[0], q[1]), (x, q[1])])
            if all(stub.distance(Point(c)) >= r for c, r in obstacles):
                return stub
    for dx in (0.0, 6.0, -6.0, 12.0, -12.0, 18.0, -18.0, 24.0, -24.0):
        pts = [(q[0], q[1])] + ([(q[0] + dx, q[1])] if dx else []) + [(q[0] + dx, y_h)]
        if len(pts) == 2 and abs(pts[0][1] - pts[1][1]) < 1e-9:
            return LineString([pts[0], (pts[0][0] + 0.01, pts[0][1])])
        xs = q[0] + dx
        if any(x0 - keep < xs < x1 + keep for x0, x1 in joints):
            continue
        lo, hi = min(q[1], y_h), max(q[1], y_h)
        if any(1e-9 < abs(xs - x) < apart and lo < y1 and y0 < hi for x, y0, y1 in runs):
            continue
        line = LineString(pts)
        if all(line.distance(Point(c)) >= r for c, r in obstacles):
            return line
    return None


def _header_y(points, Y, tiles, bolts, obstacles, tiles_y=()) -> float:
    """A y for the header: clear of the dovetails at every tile joint, of the y joints
    with theirs, of the bolts and the holes it runs past, as near the inlets' middle as
    that allows."""
    want = float(np.median([q[1] for q in points]))
    blocked = []
    for _, ys in tiles:
        blocked += [(y - 9.0, y + 9.0) for y in ys]
    blocked += [(y - 6.0, y + TAB[2] + 6.0) for _, _, y, _ in tiles_y]
    blocked += [(y - 6.0, y + 6.0) for _, y, _ in bolts]
    blocked += [(c[1] - r, c[1] + r) for c, r in obstacles]
    for dy in np.arange(0.0, Y / 2, 0.5):
        for y in (want + dy, want - dy):
            if 6.0 < y < Y - 6.0 and not any(a < y < b for a, b in blocked):
                return float(y)
    return want
