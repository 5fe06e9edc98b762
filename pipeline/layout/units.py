"""The knot units the loose layout (:mod:`pipeline.layout.loose`) scales about: one centre
for a knot with fewer than two atomic units, or with a host (:func:`one_centre`); else one
per atomic unit, the string between units interpolating
(:func:`pipeline.geom.deform.displacements`); and which unit each rod goes with.
"""

from __future__ import annotations

import numpy as np

from pipeline.compound import host_labels
from pipeline.geom.deform import UnitScaling
from pipeline.geom.polyline import cumulative_length

UNIT_REACH = 0.3  # share of each neighbouring bridge that scales with a knot unit


def one_centre(tight, tight_strands):
    """(scalings, rod → unit): the whole knot about the centre of its ``tight`` rods (id →
    (2,) mm), one scaling per strand, every rod in unit 0."""
    centre = tuple(np.mean([tight[i] for i in tight], axis=0))
    return [UnitScaling(k, -1.0, 1e9, centre, 1.0) for k in range(len(tight_strands))], {i: 0 for i in tight}


def unit_scalings(diagram, rods, frame, tight_strands):
    """One scaling centre per atomic knot unit (factor set later); one for the whole
    knot when it has fewer than two atomic units."""
    atomic = [u for u in diagram.units if u.atomic]
    if len(atomic) < 2:
        centre = frame(np.mean([c.position for c in diagram.crossings], axis=0))
        return [UnitScaling(k, -1.0, float(cumulative_length(s)[-1]) + 1.0, tuple(centre), 1.0)
                for k, s in enumerate(tight_strands)]
    out = []
    for u in atomic:
        labels = set(u.labels)
        centre = frame(np.mean([c.position for c in diagram.crossings if c.label in labels], axis=0))
        strand = diagram.strands[u.strand]
        # The tight strand may have been stretched along bridges: place the unit by
        # the fraction of the strand's length at which it lies on the trace.
        length = float(cumulative_length(tight_strands[u.strand])[-1])
        s0 = strand.visit_s[u.first] / strand.length_mm * length
        s1 = strand.visit_s[u.last] / strand.length_mm * length
        out.append(UnitScaling(u.strand, s0, s1, tuple(centre), 1.0))
    # A unit's span reaches a share of the way along the bridges beside it, so the string
    # leaving a unit scales with the unit's rods; the middle of a bridge interpolates.
    widened = []
    for n, u in enumerate(out):
        before = out[n - 1].s1 if n and out[n - 1].strand == u.strand else None
        after = out[n + 1].s0 if n + 1 < len(out) and out[n + 1].strand == u.strand else None
        s0 = u.s0 - UNIT_REACH * (u.s0 - before) if before is not None else -1.0
        s1 = u.s1 + UNIT_REACH * (after - u.s1) if after is not None else u.s1 + 1e6
        widened.append(UnitScaling(u.strand, s0, s1, u.centre, u.factor))
    return widened


def centred_on_rods(units, rod_unit, tight):
    """Compound knots: each unit scales about the centroid of its rods' tight positions
    (which the constraints may have moved with the unit)."""
    if len(units) < 2:
        return units
    out = []
    for n, u in enumerate(units):
        pts = [tight[i] for i, m in rod_unit.items() if m == n]
        centre = tuple(np.mean(pts, axis=0)) if pts else u.centre
        out.append(UnitScaling(u.strand, u.s0, u.s1, centre, u.factor))
    return out


def rod_units(diagram, rods, units) -> dict:
    """rod id → index into ``units`` (the unit holding all its cell's crossings; else 0, or
    len(atomic) for a compound knot's host, which :func:`tightening_groups` orders last)."""
    atomic = [u for u in diagram.units if u.atomic]
    if len(units) == 1 or len(atomic) < 2:
        return {r.id: 0 for r in rods.rods}
    other = len(atomic) if host_labels(diagram) else 0
    out = {}
    for r in rods.rods:
        cell = diagram.cells[r.cell - 1]
        for n, u in enumerate(atomic):
            if set(cell.crossings) <= set(u.labels):
                out[r.id] = n
                break
        else:
            out[r.id] = other
    return out
