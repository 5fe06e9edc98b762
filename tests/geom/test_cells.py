"""The cells traced from the checked crossings (pipeline.geom.cells) on closed forms and
against shapely's noding and polygonize on random walks."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.geom.cells import cell_areas
from pipeline.geom.planar import bounded_faces
from pipeline.geom.topology import CODE_TOL_MM, plane_crossings, resolve_vertex_crossings


def _cells(curves):
    curves = [np.asarray(c, dtype=np.float64) for c in curves]
    pc = resolve_vertex_crossings(plane_crossings(curves, vertex_gap=CODE_TOL_MM, eps=CODE_TOL_MM), curves,
                                  CODE_TOL_MM)
    assert not pc.degenerate
    return sorted(cell_areas(curves, pc))


def test_one_loop_is_its_square():
    # up the y axis, round the square [0, 10]², back along the x axis: one crossing at the origin
    assert _cells([[(0, -1), (0, 10), (10, 10), (10, 0), (-1, 0)]]) == pytest.approx([100.0], abs=1e-12)


def test_a_crossing_on_both_curves_vertices_is_one_cell():
    loop = [(0, -1), (0, 0), (0, 10), (10, 10), (10, 0), (0, 0), (-1, 0)]
    assert _cells([loop]) == pytest.approx([100.0], abs=1e-12)


def test_two_loops_along_one_strand():
    strand = [(0, -1), (0, 10), (10, 10), (10, 0), (-1, 0),            # the square, 100 mm²
              (-1, -20), (20, -20), (20, -25), (15, -25), (15, -15)]   # then a 5 × 5 loop
    assert _cells([strand]) == pytest.approx([25.0, 100.0], abs=1e-12)


def test_a_lens_between_two_strands():
    # y = 0 and a V through (0, −5): one triangle of base 5 and height 5 between the two crossings
    assert _cells([[(-10, 0), (10, 0)], [(-5, 5), (0, -5), (5, 5)]]) == pytest.approx([12.5], abs=1e-12)


def test_nested_components_count_as_polygonize_counts():
    """A loop inside another's cell: two cells (k − s + C), as polygonize finds (there the
    outer one has a hole), so a cell test asking for k − s + 1 fails in both."""
    outer = [(0, -1), (0, 30), (30, 30), (30, 0), (-1, 0)]
    inner = [(10, 9), (10, 20), (20, 20), (20, 10), (9, 10)]
    assert _cells([outer, inner]) == pytest.approx([100.0, 900.0], abs=1e-12)
    assert len(bounded_faces([np.asarray(outer, float), np.asarray(inner, float)])) == 2


@pytest.mark.parametrize("seed", range(40))
def test_random_walks_have_polygonizes_cells(seed):
    rng = np.random.default_rng(seed)
    curves = []
    for _ in range(int(rng.integers(1, 4))):
        walk = np.cumsum(rng.normal(0, 10, (int(rng.integers(3, 40)), 2)), axis=0) + rng.uniform(-20, 20, 2)
        curves.append(np.round(walk) if seed % 3 == 0 else walk)   # on a lattice: vertex crossings
    pc = resolve_vertex_crossings(plane_crossings(curves, vertex_gap=CODE_TOL_MM, eps=CODE_TOL_MM), curves,
                                  CODE_TOL_MM)
    if pc.degenerate:
        pytest.skip("a touching walk: the code check rejects it before any cell is counted")
    ours = sorted(cell_areas(curves, pc))
    theirs = sorted(f.area for f in bounded_faces(curves))
    assert len(ours) == len(theirs)
    assert np.allclose(ours, theirs, rtol=1e-9, atol=1e-9)
