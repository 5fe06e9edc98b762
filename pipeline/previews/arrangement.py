"""Preview of the arrangement fixture: plan view and elevation (``previews/arrangement.svg``).

Plan (looking down, assembly frame): the block outline with its size dimensioned, the
channel on the top layer (blue) and the bottom layer (green) with its width, vertical
holes and rods with their spacing along x, the staircase cut between the halves, clamp
bolts, alignment keys, tile joints with their dovetails, inlets and air inlets. Below it,
the elevation looking along +y: the pieces' height bands and the string path's x–z
profile, heights exaggerated on a wide block so the layers stay apart. The legend lists
only what is drawn. Pure: artifact in, SVG bytes out.
"""

from __future__ import annotations

import numpy as np

from pipeline.svg import STRAND_COLOURS, Frame
from pipeline.svg_notes import define_strands, dimension

LAYER_COLOURS = {"top": "#3567a8", "bottom": "#3b8c4a"}
EXAGGERATIONS = (1, 2, 3, 4, 5)  # vertical scales the elevation may use
ELEVATION_SHARE = 0.16  # the elevation is at least this share of the block's length tall


def _define(frame) -> None:
    """Every legend entry the plan may use (only the drawn ones are written)."""
    frame.define("top", "channel, top layer", ("band", LAYER_COLOURS["top"]))
    frame.define("bottom", "channel, bottom layer", ("band", LAYER_COLOURS["bottom"]))
    frame.define("hole", "vertical hole", ("disc", "#ffffff", "#111111"))
    frame.define("rod", "rod", ("disc", "#c0392b", "#7b241c"))
    frame.define("cut", "cut between the middle halves", ("line", "#7d3c98", 0.2, True))
    frame.define("cut-outer", "cut between the top and bottom halves", ("line", "#c39bd3", 0.3, True))
    frame.define("tile-joint", "tile joint", ("line", "#555555", 0.12, True))
    frame.define("dovetail", "dovetail (glued)", ("rect", "#dddddd", "#555555"))
    frame.define("bolt", "clamp bolt hole", ("disc", "#dddddd", "#555555"))
    frame.define("key", "alignment key: rib in a slot", ("rect", "#e8d5b0", "#8e6c3a"))
    frame.define("inlet", "string inlet / outlet", ("disc", "#d35400", "#d35400"))
    frame.define("air", "air inlet", ("ring", "#d35400", False))
    frame.define("dimension", "dimension, mm", ("arrow", "#555555"))


def _plan(frame, arr, stroke, font) -> None:
    """The plan's elements (mm, y up)."""
    X, Y, _ = arr.block_mm
    c = arr.channel_mm
    frame.polyline([(0, 0), (X, 0), (X, Y), (0, Y)], "#333333", stroke * 1.5, closed=True, fill="#f7f4ee")
    for _, layer, pts in arr.plan_runs:
        frame.polyline(pts, LAYER_COLOURS[layer], c, extra=' stroke-opacity="0.3"', key=layer)
        frame.polyline(pts, LAYER_COLOURS[layer], stroke * 1.2)
    for s in arr.sections:
        frame.circle(s["q"], c / 2, stroke="#111111", width=stroke * 1.5, fill="#ffffff", key="hole")
        frame.avoid_disc(s["q"], c / 2)
    for _, p in arr.rods:
        frame.circle(p, arr.rod_radius_mm, fill="#c0392b", stroke="#7b241c", width=stroke, key="rod")
        frame.avoid_disc(p, arr.rod_radius_mm)
    cuts = [(arr.cut, "#7d3c98", 1.6, "cut")]
    if arr.cut_outer != arr.cut:
        cuts.insert(0, (arr.cut_outer, "#c39bd3", 2.8, "cut-outer"))
    for cut, colour, width, key in cuts:
        steps = [p for x0, x1, y in cut for p in ((max(x0, 0.0), y), (min(x1, X), y))]
        frame.polyline(steps, colour, stroke * width, dash=f"{font * 0.5:.3f} {font * 0.3:.3f}", key=key)
    from pipeline.fits import TAB

    root, tip, depth = TAB
    for x, ys in arr.tiles:  # tile joints: a glued dovetail joint across the whole block
        frame.polyline([(x, 0), (x, Y)], "#555555", stroke, dash=f"{font * 0.3:.3f} {font * 0.2:.3f}",
                       key="tile-joint")
        for y in ys:
            frame.polyline([(x, y - root / 2), (x + depth, y - tip / 2), (x + depth, y + tip / 2), (x, y + root / 2)],
                           "#555555", stroke, closed=True, fill="#dddddd", key="dovetail")
    for x0, x1, y, ts in arr.tiles_y:  # a strip's joints across y
        frame.polyline([(x0, y), (x1, y)], "#555555", stroke, dash=f"{font * 0.3:.3f} {font * 0.2:.3f}",
                       key="tile-joint")
        for t in ts:
            frame.polyline([(t - root / 2, y), (t - tip / 2, y + depth), (t + tip / 2, y + depth), (t + root / 2, y)],
                           "#555555", stroke, closed=True, fill="#dddddd", key="dovetail")
    for x, y, d in arr.bolts:
        frame.circle((x, y), d / 2, stroke="#555555", width=stroke, fill="#dddddd", key="bolt")
    for key in arr.alignment_keys:
        (cx, cy), (w, ln, _) = key["centre"], key["size_mm"]
        frame.polyline([(cx - w / 2, cy - ln / 2), (cx + w / 2, cy - ln / 2), (cx + w / 2, cy + ln / 2),
                        (cx - w / 2, cy + ln / 2)], "#8e6c3a", stroke, closed=True, fill="#e8d5b0", key="key")
    for inlet in arr.inlets:
        p = inlet["point"]
        if inlet["kind"] == "air":
            frame.circle(p[:2], inlet["diameter_mm"], stroke="#d35400", width=stroke * 1.2, key="air")
        else:
            frame.circle(p[:2], font * 0.35, fill="#d35400", key="inlet")


def _plan_labels(frame, arr, font) -> None:
    """Rod names and inlet names, placed clear of each other (after every obstacle)."""
    for rid, p in arr.rods:
        frame.label(p, f"R{rid}", font * 0.7, fill="#7b241c", clear=arr.rod_radius_mm, halo=True)
    for inlet in arr.inlets:
        if inlet["kind"] != "air":
            frame.label(inlet["point"][:2], f"{inlet['kind']} {inlet['strand'] + 1}", font * 0.7, fill="#a04000",
                        clear=font * 0.4, halo=True)


def _plan_dimensions(frame, arr, font) -> None:
    """Block length and width, the channel's width, and the x spacing of the vertical
    elements (holes and rods) as a chain under the block."""
    X, Y, _ = arr.block_mm
    size = font * 0.7
    dimension(frame, (0, Y), (X, Y), font * 1.6, f"{X:.1f}", size)
    dimension(frame, (X, 0), (X, Y), -font * 1.6, f"{Y:.1f}", size)
    runs = [(len(pts), layer, k, np.asarray(pts, dtype=np.float64)) for k, (_, layer, pts) in enumerate(arr.plan_runs)
            if len(pts) >= 3]
    if runs:  # the longest run (ties: the top layer's, then the later one), never comparing the arrays
        pts = max(runs, key=lambda r: r[:3])[3]
        k = len(pts) // 2
        t = pts[k + 1] - pts[k - 1]
        n = np.array([-t[1], t[0]]) / max(float(np.hypot(*t)), 1e-9)
        c = arr.channel_mm
        dimension(frame, pts[k] - n * c / 2, pts[k] + n * c / 2, 0.0, f"channel {c:g}", size)
    xs = sorted({round(float(s["q"][0]), 3) for s in arr.sections} | {round(float(p[0]), 3) for _, p in arr.rods})
    for a, b in zip(xs, xs[1:]):
        if b - a > 1e-3:
            dimension(frame, (b, 0), (a, 0), font * 1.6, f"{b - a:.1f}", size * 0.85)


def _exaggeration(X: float, H: float) -> int:
    """The smallest vertical scale that makes the elevation ≥ ELEVATION_SHARE of X tall."""
    return next((k for k in EXAGGERATIONS if H * k >= ELEVATION_SHARE * X), EXAGGERATIONS[-1])


def _elevation(frame, arr, base, k, stroke, font) -> None:
    """The elevation along +y at height ``base`` (mm): the piece bands and each strand's
    x–z profile, heights × ``k``; the total height dimensioned in true mm."""
    X = arr.block_mm[0]
    hts = arr.heights
    bands = [(0.0, hts.h1, "#d5ecd4", "bottom"), (hts.h1, hts.h2, "#f6e3b4", "middle"),
             (hts.h2, hts.H, "#d6e4f5", "top")]
    for z0, z1, fill, name in bands:
        frame.polyline([(0, base + z0 * k), (X, base + z0 * k), (X, base + z1 * k), (0, base + z1 * k)], "#777777",
                       stroke * 0.6, closed=True, fill=fill)
        frame.text((-font * 0.4, base + (z0 + z1) / 2 * k), f"{name} {z1 - z0:.1f}", font * 0.6, anchor="end",
                   fill="#555555")
    for j, (_, path) in enumerate(arr.string_path):
        p = np.asarray(path)
        frame.polyline(np.column_stack([p[:, 0], base + p[:, 2] * k]), STRAND_COLOURS[j % len(STRAND_COLOURS)],
                       stroke * 1.2, key=f"strand-{j}")
    dimension(frame, (X, base), (X, base + hts.H * k), -font * 1.6, f"{hts.H:.1f}", font * 0.7)
    title = "elevation along +y" + (f", heights ×{k}" if k > 1 else "")
    frame.text((X / 2, base - font * 1.2), title, font * 0.75, fill="#333333")


def arrangement_svg(arr, title: str) -> bytes:
    """The drawing described in the module docstring (mm, y up in the plan)."""
    X, Y, H = arr.block_mm
    size = max(X, Y)
    stroke, font = size / 260.0, size / 55.0
    k = _exaggeration(X, H)
    gap = font * 5.5  # the chain dimension sits between the plan and the elevation
    base = -gap - H * k
    frame = Frame(((-font * 4.5, base - font * 2.5), (X + font * 3.5, Y + font * 3.0)), margin=size * 0.04)
    _define(frame)
    define_strands(frame, [str(j + 1) for j in range(len(arr.string_path))], "string path, x–z")
    _plan(frame, arr, stroke, font)
    _elevation(frame, arr, base, k, stroke, font)
    _plan_dimensions(frame, arr, font)
    _plan_labels(frame, arr, font)
    st = arr.stats
    air = st.air_inlets
    caption = (f"{title} — {arr.variant} arrangement fixture, {X:.0f} × {Y:.0f} × {H:.1f} mm, channel "
               f"{arr.channel_mm:g} mm, bends R {arr.bend_radius_mm:.1f} mm; channel "
               f"{st.channel_length_total_mm / 10:.1f} cm, {st.turns_90_equivalent:.1f} turns (rig: 150 cm, "
               f"12 turns per 47 cm), {air} extra air inlet{'s' if air != 1 else ''}"
               + (f", printed as {len(arr.tiles) + 1 + len(arr.tiles_y)} tiles per piece"
                  if arr.tiles or arr.tiles_y else "")
               + ". Plan from above; below, the elevation along +y"
               + (f" with heights ×{k}" if k > 1 else "") + ".")
    return frame.render(f"{title}: arrangement", caption, font)
