"""Preview of the arrangement fixture: plan view and elevation (``previews/arrangement.svg``).

Plan (looking down, assembly frame): the block outline, the channel on the top layer
(blue) and the bottom layer (green), vertical holes (black rings), rods (red), the
staircase cut between the halves (purple, dashed), clamp bolts, alignment ribs,
inlets and air inlets. Below it, the elevation looking along +y: the pieces' height
bands and the string path's x–z profile, so the layers and the vertical sections read
at a glance. Pure: artifact in, SVG bytes out.
"""

from __future__ import annotations

import numpy as np

from pipeline.svg import Frame

LAYER_COLOURS = {"top": "#3567a8", "bottom": "#3b8c4a"}


def arrangement_svg(arr, title: str) -> bytes:
    """The drawing described in the module docstring (mm, y up in the plan)."""
    X, Y, H = arr.block_mm
    gap = 12.0
    base = -gap - H  # the elevation sits below the plan: z maps to base + z
    frame = Frame(((-6.0, base - 6.0), (X + 6.0, Y + 6.0)), margin=max(X, Y) * 0.05)
    size = max(X, Y)
    stroke, font = size / 260.0, size / 55.0
    frame.polyline([(0, 0), (X, 0), (X, Y), (0, Y)], "#333333", stroke * 1.5, closed=True, fill="#f7f4ee")
    c = arr.channel_mm
    for _, layer, pts in arr.plan_runs:
        frame.polyline(pts, LAYER_COLOURS[layer], c, extra=' stroke-opacity="0.3"')
        frame.polyline(pts, LAYER_COLOURS[layer], stroke * 1.2)
    for s in arr.sections:
        frame.circle(s["q"], c / 2, stroke="#111111", width=stroke * 1.5, fill="#ffffff")
    for rid, p in arr.rods:
        frame.circle(p, arr.rod_radius_mm, fill="#c0392b", stroke="#7b241c", width=stroke)
        frame.text((p[0], p[1] + arr.rod_radius_mm + font * 0.6), f"R{rid}", font * 0.7, fill="#7b241c")
    cuts = [(arr.cut, "#7d3c98", 1.6)]
    if arr.cut_outer != arr.cut:
        cuts.insert(0, (arr.cut_outer, "#c39bd3", 2.8))
    for cut, colour, width in cuts:
        steps = [p for x0, x1, y in cut for p in ((max(x0, 0.0), y), (min(x1, X), y))]
        frame.polyline(steps, colour, stroke * width, dash=f"{font * 0.5:.3f} {font * 0.3:.3f}")
    from pipeline.arrangement import TAB

    root, tip, depth = TAB
    for x, ys in arr.tiles:  # tile joints: a glued dovetail joint across the whole block
        frame.polyline([(x, 0), (x, Y)], "#555555", stroke, dash=f"{font * 0.3:.3f} {font * 0.2:.3f}")
        for y in ys:
            frame.polyline([(x, y - root / 2), (x + depth, y - tip / 2), (x + depth, y + tip / 2), (x, y + root / 2)],
                           "#555555", stroke, closed=True, fill="#dddddd")
    for x, y, d in arr.bolts:
        frame.circle((x, y), d / 2, stroke="#555555", width=stroke, fill="#dddddd")
    for key in arr.keys:
        (cx, cy), (w, ln, _) = key["centre"], key["size_mm"]
        frame.polyline([(cx - w / 2, cy - ln / 2), (cx + w / 2, cy - ln / 2), (cx + w / 2, cy + ln / 2),
                        (cx - w / 2, cy + ln / 2)], "#8e6c3a", stroke, closed=True, fill="#e8d5b0")
    for inlet in arr.inlets:
        p = inlet["point"]
        if inlet["kind"] == "air":
            frame.circle(p[:2], inlet["diameter_mm"], stroke="#d35400", width=stroke * 1.2)
        else:
            frame.circle(p[:2], font * 0.35, fill="#d35400")
            frame.text((p[0], p[1] + font * 0.9), f"{inlet['kind']} {inlet['strand'] + 1}", font * 0.7,
                       fill="#a04000")
    # elevation: bands of the pieces and the string's x-z profile
    hts = arr.heights
    bands = [(0.0, hts["h1"], "#d5ecd4", "bottom"), (hts["h1"], hts["h2"], "#f6e3b4", "middle"),
             (hts["h2"], hts["H"], "#d6e4f5", "top")]
    for z0, z1, fill, name in bands:
        frame.polyline([(0, base + z0), (X, base + z0), (X, base + z1), (0, base + z1)], "#777777", stroke * 0.6,
                       closed=True, fill=fill)
        frame.text((-1.0, base + (z0 + z1) / 2), name, font * 0.7, anchor="end", fill="#555555")
    for _, path in arr.string_path:
        p = np.asarray(path)
        frame.polyline(np.column_stack([p[:, 0], base + p[:, 2]]), "#222222", stroke * 1.2)
    st = arr.stats
    caption = (f"{title} — {arr.variant} arrangement fixture, {X:.0f} × {Y:.0f} × {H:.1f} mm, channel {c:g} mm, "
               f"bends R {arr.bend_radius_mm:.1f} mm; channel {st['channel_length_total_mm'] / 10:.1f} cm, "
               f"{st['turns_90_equivalent']:.1f} turns (rig: 150 cm, 12 turns per 47 cm), "
               f"{st['air_inlets']} extra air inlets"
               + (f", printed as {len(arr.tiles) + 1} tiles per piece (dovetail joints dashed)" if arr.tiles else "")
               + ". Plan: top layer blue, bottom green, vertical holes black, rods red, the cut between the "
                 "middle halves purple (between the top and the bottom halves light purple). Below: elevation "
                 "along +y, the string's x–z profile.")
    return frame.render(f"{title}: arrangement", caption, font)
