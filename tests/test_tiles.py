"""Tiles in two directions (issue #15): a block wider than the bed both ways prints as
strips cut across x, each strip cut across y, joined by dovetails. Closed forms on a plain
box, then the certificates on a real fixture (tests/knots/overhand-wide.yaml, the
overhand traced 5.6 times larger: a 442 × 297 mm four-piece block on the 250 × 210 mm bed).
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import stage_values
from pipeline.arrangement.tiles import tile_solids
from pipeline.fits import TAB
from pipeline.geom import solid as so

ROOT, TIP, DEPTH = TAB


# ------------------------------------------------------------------ a plain box


def _box_tiles():
    X, Y, H = 400.0, 300.0, 10.0
    cuts = [(200.0, (60.0, 240.0))]
    ycuts = [(0.0, 200.0, 150.0, (100.0,)), (200.0, 400.0, 140.0, (260.0, 330.0))]
    return so.box(0, 0, 0, X, Y, H), tile_solids(so.box(0, 0, 0, X, Y, H), cuts, X, Y, H, ycuts), (X, Y, H)


def test_box_tiles_partition_the_box():
    """Four tiles, strip by strip and along y in a strip; each one volume, their volumes add
    up to the box's (a dovetail moves material from one tile to the next, it makes none),
    and no two overlap."""
    box, tiles, (X, Y, H) = _box_tiles()
    assert len(tiles) == 4
    assert all(len(t.decompose()) == 1 for t in tiles)
    assert sum(t.volume() for t in tiles) == pytest.approx(box.volume(), rel=1e-9)
    for i, a in enumerate(tiles):
        for b in tiles[i + 1:]:
            assert (a ^ b).volume() < 1e-6
    assert so.union(tiles).volume() == pytest.approx(X * Y * H, rel=1e-9)


def test_box_tiles_carry_their_dovetails():
    """Each tile's box in closed form: the dovetails stick out DEPTH mm past its high cut
    (x into the next strip, y into the next tile of its strip) and none past the block."""
    _, tiles, _ = _box_tiles()
    lo_x, lo_y, _, hi_x, hi_y, _ = zip(*(t.bounding_box() for t in tiles))
    # strip 1 (x 0..200): tiles y 0..150 (+ a dovetail each way) and 150..300
    assert hi_x[0] == pytest.approx(200.0 + DEPTH) and hi_y[0] == pytest.approx(150.0 + DEPTH)
    assert hi_x[1] == pytest.approx(200.0 + DEPTH) and lo_y[1] == pytest.approx(150.0) and hi_y[1] == pytest.approx(300)
    # strip 2 (x 200..400): its low tile reaches into the high one, neither past x = 400
    assert lo_x[2] == pytest.approx(200.0) and hi_x[2] == pytest.approx(400.0) and hi_y[2] == pytest.approx(140 + DEPTH)
    assert lo_y[3] == pytest.approx(140.0) and hi_x[3] == pytest.approx(400.0)
    # the dovetail volume each tile gains or loses: the trapezoid past the cut plane (the
    # dovetail starts 0.01 mm behind it, so its width there is a little over ROOT)
    at_cut = ROOT + (TIP - ROOT) * 0.01 / (DEPTH + 0.01)
    tab = (at_cut + TIP) / 2 * DEPTH * 10.0
    cell = [200 * 150, 200 * 150, 200 * 140, 200 * 160]
    vols = [t.volume() for t in tiles]  # of the booleans' meshes: to 1e-7 relative
    # tile 1: its cell, plus an x dovetail (y = 60) and a y dovetail (x = 100)
    assert vols[0] == pytest.approx(cell[0] * 10 + 2 * tab, rel=1e-7)
    # tile 2: its cell, plus the x dovetail at y = 240, less the y dovetail from tile 1
    assert vols[1] == pytest.approx(cell[1] * 10 + tab - tab, rel=1e-7)
    # tile 3: its cell less the x dovetail at y = 60, plus two y dovetails
    assert vols[2] == pytest.approx(cell[2] * 10 - tab + 2 * tab, rel=1e-7)
    # tile 4: its cell less the x dovetail at y = 240 and the two y dovetails
    assert vols[3] == pytest.approx(cell[3] * 10 - 3 * tab, rel=1e-7)


# ------------------------------------------------------------------ a real fixture


@pytest.fixture(scope="module")
def wide(tmp_path_factory):
    spec, v = stage_values(tmp_path_factory.mktemp("wide"), "overhand-wide", "verify", ("arrangement",))
    return spec, v["arrangement"], v["verify"]


def test_wide_block_is_tiled_both_ways_and_every_tile_fits_the_bed(wide):
    spec, arr, _ = wide
    short, long_ = sorted(spec.printer["bed_mm"][:2])
    X, Y, _ = arr.block_mm
    assert X > long_ and Y > long_  # over the bed both ways: one-way strips could not print it
    assert arr.tiles and arr.tiles_y
    rows = {(x0, x1): 0 for x0, x1, _, _ in arr.tiles_y}
    for x0, x1, _, _ in arr.tiles_y:
        rows[(x0, x1)] += 1
    per_piece = sum(n + 1 for n in rows.values())
    assert len(rows) == len(arr.tiles) + 1  # every strip is cut across y
    for piece in {p.piece for p in arr.parts if p.role.startswith("arrangement-")}:
        assert sum(1 for p in arr.parts if p.piece == piece) == per_piece, piece
    for part in arr.parts:
        size = sorted(np.ptp(np.asarray(part.vertices), axis=0)[:2])
        assert size[0] <= short + 1e-6 and size[1] <= long_ + 1e-6, part.name


def test_wide_block_dovetails_keep_clear_of_the_other_joints(wide):
    """A y joint's dovetails lie inside their strip, past the x joint's dovetails; an x
    joint's dovetails keep a wall from every y joint beside it (so each belongs to one tile)."""
    spec, arr, _ = wide
    wall = spec.tolerance.min_wall_mm
    xs = [x for x, _ in arr.tiles]
    for x0, x1, y, ts in arr.tiles_y:
        for t in ts:
            assert t - TIP / 2 >= x0 + (DEPTH if x0 > 0 else 0.0) + wall and t + TIP / 2 <= x1 - wall
    for x, ys in arr.tiles:
        beside = [y for x0, x1, y, _ in arr.tiles_y if x in (x0, x1)]
        assert beside
        for t in ys:
            assert all(t + TIP / 2 + wall < y or t - TIP / 2 - wall > y + DEPTH for y in beside)
    assert xs == sorted(xs)


def test_wide_block_passes_verify_tile_by_tile(wide):
    """Verify (on the bytes as written) passed, and it checked each piece's tiles meet at
    their joints and the pieces, glued from their tiles, separate."""
    _, arr, verification = wide
    names = [c[0] for c in verification.checks]
    pieces = {p.piece for p in arr.parts if p.role.startswith("arrangement-")}
    for piece in pieces:
        assert f"{piece}: gap at a tile joint" in names
    assert any("meets" in n for n in names) and any("sweeps the string" in n for n in names)
    for name, value, limit, unit in verification.checks:
        if name.endswith("gap at a tile joint"):
            assert value <= limit, name


def test_a_tile_in_islands_prints_each_island():
    """Cut both ways, a piece whose cut to the other half meanders can leave a tile and
    come back: each island is a part of its own, the lowest corner first."""
    from pipeline.arrangement.parts import _islands

    u = so.box(0, 0, 0, 100, 20, 5) + so.box(0, 60, 0, 100, 80, 5) + so.box(90, 0, 0, 100, 80, 5)
    cell = so.box(0, 0, -1, 80, 100, 6)  # the tile's cell stops short of the U's bend
    islands = _islands(u ^ cell)
    assert len(islands) == 2
    assert [round(i.bounding_box()[1]) for i in islands] == [0, 60]
    assert sum(i.volume() for i in islands) == pytest.approx(2 * 80 * 20 * 5, rel=1e-9)
    assert len(_islands(u)) == 1
