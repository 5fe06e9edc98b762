"""``previews/rods.svg``: the rods in their cells, shared, doubled and stationary ones marked
(the rods stage's drawing)."""

from __future__ import annotations


from pipeline.svg import STRAND_COLOURS
from pipeline.svg_notes import define_strands, frame_around

SHARED, DOUBLED, STATIONARY, PLAIN = "#c0392b", "#d9822b", "#2e6b30", "#333333"


def rod_colour(rod, shared, doubled) -> str:
    """A rod's colour and legend key share this order: shared, doubled copy, stationary, plain."""
    return (SHARED if rod.id in shared else DOUBLED if rod.cell in doubled
            else STATIONARY if rod.stationary else PLAIN)


def _rods_caption(title, diagram, rodset, shared, doubled) -> str:
    """What :func:`rods_svg` draws, counted from the same data."""
    rods = rodset.rods
    copies = [r for r in rods if r.cell in doubled and r.id not in shared]
    single = [r for r in rods if r.cell not in doubled and r.id not in shared]
    parts = [f"{len(diagram.cells)} cells, {len(rods)} rods: {len(single)} single (dark)"]
    if copies:
        split = ", ".join(f"C{cell} into {n}" for cell, n in rodset.doubled)
        parts.append(f"{len(copies)} copies of split rods (orange; {split}), one pass each")
    if shared:
        parts.append(f"{len(shared)} still shared by several passes (red)")
    if rodset.removed:
        parts.append(f"{len(rodset.removed)} cells emptied (dashed: the rod removed)")
    still = sum(r.stationary for r in rods)
    if still:
        parts.append(f"{still} stationary (green ring)")
    return f"{title} — " + ", ".join(parts) + f"; the taut string around them; scale {rodset.scale:.2f}"


def rods_svg(rodset, diagram, title: str) -> bytes:
    """Rods kept (filled), removed (dashed), doubled copies (orange), the traced
    string (grey) and the taut string among the kept rods (blue), in the working frame."""
    frame, size = frame_around(list(rodset.strands) + [rodset.placed], rodset.disc_radius_mm, 0.06)
    stroke = size / 200.0
    font = size / 45.0
    doubled = {cell for cell, _ in rodset.doubled}
    shared = set(rodset.shared)
    frame.define("traced", "traced string", ("line", "#bbbbbb", 0.2, None))
    define_strands(frame, [chr(ord("a") + k) for k in range(len(rodset.taut))], "taut string")
    for key, colour, text in (("rod-plain", PLAIN, "rod"), ("rod-doubled", DOUBLED, "copy of a split rod"),
                              ("rod-shared", SHARED, "rod shared by passes"),
                              ("rod-stationary", STATIONARY, "stationary rod")):
        frame.define(key, text, ("disc", colour, colour))
    frame.define("disc", "the disc the string keeps out of", ("ring", PLAIN, True))
    frame.define("removed", "removed rod", ("ring", "#999999", True))
    for strand in rodset.strands:
        frame.polyline(strand, "#bbbbbb", stroke, key="traced")
    removed = set(rodset.removed)
    for cell, centre in zip(diagram.cells, rodset.placed):
        if cell.index in removed:
            frame.circle(centre, rodset.rod_radius_mm, stroke="#999999", width=stroke, dash=f"{stroke * 2:.3f}",
                         key="removed")
    for k, path in enumerate(rodset.taut):
        frame.polyline(path.sample(0.5), STRAND_COLOURS[k % len(STRAND_COLOURS)], stroke * 1.6, key=f"strand-{k}")
    keys = {SHARED: "rod-shared", DOUBLED: "rod-doubled", STATIONARY: "rod-stationary", PLAIN: "rod-plain"}
    for rod in rodset.rods:
        colour = rod_colour(rod, shared, doubled)
        frame.circle(rod.centre, rodset.disc_radius_mm, stroke=colour, width=stroke * 0.4, dash=f"{stroke:.3f}",
                     key="disc")
        frame.circle(rod.centre, rodset.rod_radius_mm, fill=colour, key=keys[colour])
        if rod.stationary:
            frame.circle(rod.centre, rodset.rod_radius_mm * 1.25, stroke=STATIONARY, width=stroke * 1.2)
        frame.text(rod.centre, str(rod.id), font * 0.7, fill="#ffffff")
    caption = _rods_caption(title, diagram, rodset, shared, doubled)
    return frame.render(f"{title}: rods", caption, font * 0.9)
