"""Verify's **assembled** checks (DESIGN §5), on the parts read back and moved into the
assembly frame: parts do not overlap pairwise; the tiles of one piece meet at their
joints; block − pieces = declared voids (channel, holes, clearances), and no piece
fills a declared void.

Takes the arrangement (``block_mm``: x, y, z in mm; ``parts``; ``voids``) and part
name → solid in the assembly frame (:func:`pipeline.verify.printable.printable_parts`);
gives check rows and piece name → solid (its tiles glued into one: removal takes the
piece).
"""

from __future__ import annotations

import numpy as np

from pipeline.verify.measure import SLIVER_MM, mean_thickness


def assembled(arr, placed, checks) -> dict:
    """The assembled checks (module docstring) of the parts ``placed`` (part name → solid
    in the assembly frame), recorded in ``checks``
    (:class:`~pipeline.verify.measure.Checks`). Returns piece name → solid, mm."""
    from pipeline.geom import solid as so

    record = checks.record
    # Parts come back from float32 print-pose vertices, so faces in contact may overlap by
    # ~1e-5 mm; slivers of coplanar faces stay far below any real feature's 1 mm³.
    X, Y, H = arr.block_mm
    worst, names_p = 0.0, sorted(placed)
    boxes = {n: np.asarray(placed[n].bounding_box()) for n in names_p}
    for i, a in enumerate(names_p):
        for b in names_p[i + 1:]:
            if _boxes_overlap(boxes[a], boxes[b], SLIVER_MM):  # else their overlap is at most a sliver
                worst = max(worst, mean_thickness(placed[a] ^ placed[b]))
    record("overlap of two parts, mean thickness", worst, SLIVER_MM, "mm", worst <= SLIVER_MM)
    by_piece = {}
    for part in arr.parts:
        by_piece.setdefault(part.piece, []).append(placed[part.name])
    pieces = {name: so.union(tiles) for name, tiles in by_piece.items()}
    # the block is the fixture's pieces; the air accessories sit outside it
    block_pieces = sorted({p.piece for p in arr.parts if p.role.startswith("arrangement-")})
    for name, tiles in by_piece.items():  # its tiles meet at their joints (a chain)
        if len(tiles) > 1:
            far = max(min(a.min_gap(b, 1.0) for j, b in enumerate(tiles) if j != i) for i, a in enumerate(tiles))
            record(f"{name}: gap at a tile joint", far, 0.01, "mm", far <= 0.01)
    block = so.box(0, 0, 0, X, Y, H)
    together = so.union([pieces[n] for n in block_pieces])
    declared = so.union([so.from_arrays(v, t) for _, v, t in arr.voids]) ^ block
    gap = mean_thickness((block - together) - declared)
    record("block not filled by pieces or declared voids, mean thickness", gap, SLIVER_MM, "mm", gap <= SLIVER_MM)
    filled = mean_thickness(together ^ declared)
    record("declared voids filled by a piece, mean thickness", filled, SLIVER_MM, "mm", filled <= SLIVER_MM)
    return pieces


def _boxes_overlap(a, b, by: float) -> bool:
    """Whether boxes (x0, y0, z0, x1, y1, z1) overlap by more than ``by`` mm on every axis:
    solids whose boxes do not can share no volume thicker than that."""
    return bool(np.all(np.minimum(a[3:], b[3:]) - np.maximum(a[:3], b[:3]) > by))
