"""The declared grid: where geometry becomes independent of the CPU (DESIGN §5).

numpy dispatches SIMD kernels for ``sin``, ``exp``, ``hypot``, … per CPU, glibc picks
FMA variants of its ``libm`` functions, and OpenBLAS a kernel per core type, so
the last bit of many float64 values differs between machines. Iterative solvers
(Brent, bisection, the taut solver, the occlusion search) then carry a last-bit
difference up to their own tolerance. Measured with ``tests/noise.py`` (one-ulp
noise on 30 % of every numpy and ``math`` transcendental result, three knots, two
seeds), the largest change of any value before it is snapped is
``NOISE_DELTA_MM`` ≈ 7e-11 mm (the occlusion plan's vertical-section positions).

Every number that reaches a boolean or a writer is first rounded to a multiple of
``GRID_MM`` = 2⁻¹⁰ mm (≈ 0.98 µm): 1.4 × 10⁷ × δ, and far below what a printer
resolves (a 0.4 mm nozzle, 0.05 mm steps). A value moves to a different grid point
only if it lies within δ of a rounding boundary, with probability 2δ / grid
≈ 1.4 × 10⁻⁷ per value; a figure-eight build snaps about 2 × 10⁴ such values, so
about 3 × 10⁻³ builds in the worst case (most values carry δ ≈ 1e-14, far less).

Grid multiples below 2¹⁴ mm are exact in float32 (24-bit significand), so snapped
coordinates pass through STL unchanged, and sums and differences of grid values are
exact in float64: a prism's height z1 − z0 or a translated point stays on the grid.
Rotation matrices are snapped too, on the dimensionless ``ROTATION_GRID``.
"""

from __future__ import annotations

import numpy as np

GRID_MM = 2.0 ** -10
ROTATION_GRID = 2.0 ** -30
NOISE_DELTA_MM = 7e-11  # measured; see the module docstring and tests/test_same_bytes.py


def snap(values) -> np.ndarray:
    """``values`` (any shape, mm) rounded to the nearest multiple of :data:`GRID_MM`
    (ties to even), as float64. Dividing and multiplying by a power of two is exact,
    so the only rounding is ``rint``'s."""
    v = np.asarray(values, dtype=np.float64)
    return np.rint(v / GRID_MM) * GRID_MM + 0.0  # + 0.0: no negative zero


def snap_float(value) -> float:
    """One value (mm) on the grid, as a Python float."""
    return float(np.rint(float(value) / GRID_MM) * GRID_MM) + 0.0


def least_on_grid(values, *tiebreaks) -> int:
    """Index of the least of ``values`` (mm), compared on the grid; ties go to the least
    of each ``tiebreaks`` array in turn (compared on the grid too), then to the lowest
    index. Picks among grid points (a leg's place, a column's) meet exact ties, e.g. two
    points equally far from a corner; a plain argmin would let the CPU's last bit choose."""
    keys = [np.arange(len(values))] + [snap(t) for t in reversed(tiebreaks)] + [snap(values)]
    return int(np.lexsort(keys)[0])


def at_least(values, limit) -> np.ndarray:
    """``values >= limit`` (mm), decided on the grid: the distance between two grid points
    (a leg's spot and a column's) can be a limit exactly, and a plain comparison would let
    the CPU's last bit decide."""
    return snap(values) >= snap_float(limit)


def snap_region(region):
    """A shapely region with every vertex on :data:`GRID_MM`. Regions built in one frame
    and turned into another carry last-bit noise into GEOS, whose booleans then keep or
    drop a sliver between edges meant to coincide; snapped first, coinciding edges
    coincide exactly. (``shapely.set_precision`` is not used: it attaches its grid to the
    geometry, and later buffers by less than a grid step come back empty.)"""
    import shapely

    return shapely.transform(region, snap)


def snap_rotation(matrix) -> np.ndarray:
    """A rotation (or any dimensionless) matrix's entries on :data:`ROTATION_GRID`."""
    m = np.asarray(matrix, dtype=np.float64)
    return np.rint(m / ROTATION_GRID) * ROTATION_GRID + 0.0


def steps(length_mm: float, step_mm: float) -> int:
    """How many pieces of at most ``step_mm`` cover ``length_mm`` — decided on snapped
    values, so a length within noise of a multiple of the step cannot flip the count."""
    n = np.ceil(snap_float(length_mm) / float(step_mm))
    return max(1, int(n))
