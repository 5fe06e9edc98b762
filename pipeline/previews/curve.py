"""``previews/curve.svg``: the taut string's exact pieces and wrap angles (the curve
stage's drawing)."""

from __future__ import annotations

import numpy as np

from pipeline.svg import STRAND_COLOURS
from pipeline.svg_notes import define_strands, frame_around


def curve_svg(curve, rods, title: str) -> bytes:
    """The taut string's exact pieces: segments (strand colour) and arcs (orange),
    with each contact's wrap angle (placed clear of the others), over the loose curve (grey)."""
    frame, size = frame_around(rods.strands, rods.disc_radius_mm, 0.06)
    stroke = size / 200.0
    font = size / 50.0
    frame.define("loose", "loose curve", ("line", "#cccccc", 0.2, None))
    define_strands(frame, [chr(ord("a") + k) for k in range(len(curve.paths))], "taut segment")
    frame.define("arc", "wrap around a rod", ("line", "#d9822b", 0.3, None))
    frame.define("rod", "rod", ("disc", "#444444", "#444444"))
    frame.define("wrap", "wrap angle, degrees", ("text", "#8a4d12", "90°"))
    for strand in rods.strands:
        frame.polyline(strand, "#cccccc", stroke, key="loose")
    for rod in rods.rods:
        frame.circle(rod.centre, rods.rod_radius_mm, fill="#444444", key="rod")
        frame.avoid_disc(rod.centre, rods.rod_radius_mm)
    for k, path in enumerate(curve.paths):
        colour = STRAND_COLOURS[k % len(STRAND_COLOURS)]
        for piece in path.pieces:
            if hasattr(piece, "sweep"):
                t = piece.start_angle + np.linspace(0.0, piece.sweep, 48)
                pts = np.asarray(piece.centre) + piece.radius * np.stack([np.cos(t), np.sin(t)], axis=1)
                frame.polyline(pts, "#d9822b", stroke * 1.8, key="arc")
            else:
                frame.polyline([piece.start, piece.end], colour, stroke * 1.4, key=f"strand-{k}")
    for c in curve.contacts:
        frame.label(rods.rods[c.rod].centre, f"{c.wrap_deg:.0f}°", font * 0.7, fill="#8a4d12",
                    clear=rods.disc_radius_mm, key="wrap", leader="#c9a27a", halo=True)
    lengths = ", ".join(f"{a:.0f} → {b:.0f} mm" for a, b in zip(curve.input_length_mm, curve.rope_length_mm))
    caption = (f"{title} — taut string: {len(curve.contacts)} contacts on {len(rods.rods)} rods, "
               f"rope length {lengths}")
    return frame.render(f"{title}: curve", caption, font)
