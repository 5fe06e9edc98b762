"""Verify's **separation** checks (DESIGN §5): removing the pieces in order by their moves
never makes a piece meet the string, a rod or a piece still in place. Against the string
and the rods the sweep is exact: in a moving piece's frame every string capsule and rod
cylinder moves by −v, sweeping hull(K ∪ (K − v)), and one boolean against the resting
piece covers the move. Piece against piece is sampled every quarter string diameter,
cropped to where their swept boxes meet. Six-piece: pieces stay above the base plane at
``free_below_mm`` under the block.

Speed (issue #11) without changing an answer: where an axis-parallel move's whole sweep
(the piece and the prisms its front faces sweep) overlaps the other piece by far less
than ``VOLUME_EPS_MM3``, so does every sample (:func:`_sweep_certified`), and the samples
are skipped.

Takes the arrangement (``parts`` with ``removal_order`` and ``moves``: translations in
mm; ``rods``, ``rod_z_mm``), piece name → solid in the assembly frame and the string
and rods as convex bodies; gives check rows (mm³, mm) and :func:`min_axis_gap` (mm).
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.verify.measure import SLIVER_MM, VOLUME_EPS_MM3, bodies_near, hull_overlap, mean_thickness


def separation(arr, pieces, capsules, rods, string_d: float, checks) -> None:
    """The separation checks (module docstring) of ``pieces`` (piece name → solid) removed
    in ``arr``'s order against the string's ``capsules``, the ``rods`` (point sets) and
    each other, sampled every ``string_d`` / 4 mm; recorded in ``checks``
    (:class:`~pipeline.verify.measure.Checks`)."""
    from pipeline.geom import solid as so

    record = checks.record
    order = sorted({p.piece: p for p in arr.parts}.values(), key=lambda p: p.removal_order)
    remaining = dict(pieces)
    base = arr.rod_z_mm[0] if arr.rods else -math.inf
    step = string_d / 4
    for part in order:
        moving = remaining.pop(part.piece)
        for k, mv in enumerate(part.moves):
            mv = np.asarray(mv, dtype=np.float64)
            back = -mv
            what = f"removal {part.removal_order}.{k + 1} ({part.piece})"
            hit = hull_overlap(moving, bodies_near(capsules, moving.bounding_box(), back), back)
            record(f"{what}: sweeps the string", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
            if rods:
                hit = hull_overlap(moving, rods, back)
                record(f"{what}: sweeps a rod", hit, VOLUME_EPS_MM3, "mm³", hit <= VOLUME_EPS_MM3)
                low = moving.bounding_box()[2] + min(0.0, float(mv[2]))
                record(f"{what}: height over the base plane", low - base, 0.0, "mm", low >= base - 1e-9)
            for other_name in sorted(remaining):
                hit = sampled_collision(moving, remaining[other_name], mv, step)
                record(f"{what}: meets {other_name}", hit, SLIVER_MM, "mm", hit <= SLIVER_MM)
            moving = so.translate(moving, mv)


def sampled_collision(moving, other, move, step: float) -> float:
    """Largest overlap (mean thickness, mm; see SLIVER_MM) of ``moving`` translated along
    ``move`` (sampled every ``step`` mm, both ends included) with ``other``, cropped to
    where they can meet."""
    from pipeline.geom import solid as so

    a0 = np.array(moving.bounding_box())
    lo = np.minimum(a0[:3], a0[:3] + move)
    hi = np.maximum(a0[3:], a0[3:] + move)
    b = np.array(other.bounding_box())
    clo, chi = np.maximum(lo, b[:3]) - 0.01, np.minimum(hi, b[3:]) + 0.01
    if np.any(chi <= clo + 0.02):
        return 0.0
    other_c = other ^ so.box(*clo, *chi)
    if other_c.is_empty():
        return 0.0
    # the part of the moving piece that ever enters the crop box
    mlo, mhi = np.minimum(clo, clo - move), np.maximum(chi, chi - move)
    moving_c = moving ^ so.box(*mlo, *mhi)
    if moving_c.is_empty():
        return 0.0
    n = max(1, int(math.ceil(float(np.linalg.norm(move)) / step)))
    if _sweep_certified(moving_c, other_c, move, n):
        return 0.0
    worst = 0.0
    for i in range(n + 1):
        worst = max(worst, mean_thickness(so.translate(moving_c, move * (i / n)) ^ other_c))
        if worst > SLIVER_MM:
            break
    return worst


def _sweep_certified(moving_c, other_c, move, samples: int) -> bool:
    """Whether the whole move is certainly clear (:func:`pipeline.geom.clearance.sweep_clear`:
    every sample then overlaps by far less than VOLUME_EPS_MM3, so each sample's
    thickness is 0.0 and so is the loop's answer). Tried where it is cheaper than the
    samples: no more prisms than samples (a prism costs about what a sample does)."""
    from pipeline.geom import clearance
    from pipeline.geom.grid import snap

    w = snap(move)
    if not clearance.axis_parallel(w):
        return False
    faces = clearance.front_faces(moving_c, w, other_c.bounding_box())
    if len(faces) > samples:
        return False
    return clearance.sweep_clear(moving_c, other_c, move, faces)


def min_axis_gap(arr) -> float:
    """Smallest distance along the cut axis (x) between two vertical elements' centres
    less their half-widths — the separation the staircase has to work with (mm)."""
    xs = sorted([s["q"][0] for s in arr.sections] + [p[0] for _, p in arr.rods])
    if len(xs) < 2:
        return 0.0
    return float(min(b - a for a, b in zip(xs, xs[1:])))
