"""The bounded cells of a checked diagram, traced from its crossings.

The cell test (:func:`pipeline.geom.taut.certify.certified_curves`) needs, for curves
whose signed Gauss code has just been checked, the number of bounded cells and the
smallest one's area. Noding the sampled curves again with shapely (``union_all``, then
``polygonize``) found the very crossings the code check had decided; the cells are the
faces of the plane graph those crossings make, so they are traced here instead:

* **edges**: the stretches of each curve between consecutive crossing passes (a curve's
  tails, before its first pass and after its last, bound nothing and are left out, as
  polygonize drops dangles);
* **rotation** at a crossing: its four half-edges counter-clockwise are A forward, B's
  one direction, A backward, B's other, with B forward second when A × B > 0, from the
  passes' own directions (those the handedness check used; a crossing on a sample vertex
  takes its chord through the vertex);
* **faces**: each half-edge's successor is the half-edge clockwise after its twin at the
  crossing it reaches, so every cycle keeps its face on the left; a bounded face is
  traversed counter-clockwise (positive area), a component's outside clockwise;
* **areas**: the shoelace sum of each cycle, from per-curve prefix sums of the samples'
  cross products (about the first sample), plus the partial segments to the
  crossing points, each pass located by :attr:`PlaneCrossings.rows`. O(samples + crossings).

With one connected component this is the arrangement polygonize builds, face for face;
a curve set of C components has k − s + C bounded faces here as there (a component
inside another's face is a hole there, a second face here), so the cell test, which
asks for k − s + 1, fails in both for C > 1.
"""

from __future__ import annotations

import numpy as np


def cell_areas(polylines, pc) -> list:
    """Areas (mm², > 0) of the bounded faces of ``polylines`` (n_i, 2) mm, whose crossings
    are ``pc`` (:class:`pipeline.geom.topology.PlaneCrossings`, every hit a transversal
    ``"cross"``, vertex clusters resolved), in tracing order."""
    pts = [np.asarray(p, dtype=np.float64) for p in polylines]
    if not pts:
        return []
    origin = pts[0][0].copy()   # about a point of the curves: products of their own size
    table, crossings = pc.table, pc.crossings
    ends = {}        # (crossing, side) → its half-edges leaving: {+1: forward, -1: backward}
    direction = {}   # (crossing, side) → the pass's unit direction
    twice_area = []  # per edge, twice its shoelace sum, forward
    for rows, passes, p in zip(pc.rows, pc.passes, pts):
        q = p - origin
        prefix = np.concatenate(([0.0], np.cumsum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1])))
        at = []   # per pass: (crossing, side, its segment's index on the curve, the crossing point)
        for row, (_, _, d) in zip(rows, passes):
            c, side = divmod(row, 2)
            h = crossings[c]
            at.append((c, side, int(table.index[h.j if side else h.i]), h.point))
            direction[(c, side)] = d
        for (ca, sa, ia, xa), (cb, sb, ib, xb) in zip(at[:-1], at[1:]):
            ax, ay = xa[0] - origin[0], xa[1] - origin[1]
            bx, by = xb[0] - origin[0], xb[1] - origin[1]
            if ia == ib:
                a2 = ax * by - bx * ay
            else:
                p1, pb = q[ia + 1], q[ib]
                a2 = (ax * p1[1] - p1[0] * ay) + (prefix[ib] - prefix[ia + 1]) + (pb[0] * by - bx * pb[1])
            e = len(twice_area)
            twice_area.append(float(a2))
            ends.setdefault((ca, sa), {})[1] = 2 * e
            ends.setdefault((cb, sb), {})[-1] = 2 * e + 1
    rotation = {}
    for c in range(len(crossings)):
        da, db = direction[(c, 0)], direction[(c, 1)]
        ea, eb = ends.get((c, 0), {}), ends.get((c, 1), {})
        b_first = 1 if da[0] * db[1] - da[1] * db[0] > 0 else -1
        ring = [ea.get(1), eb.get(b_first), ea.get(-1), eb.get(-b_first)]
        rotation[c] = [h for h in ring if h is not None]
    place = {h: (c, m) for c, ring in rotation.items() for m, h in enumerate(ring)}
    seen = bytearray(2 * len(twice_area))
    areas = []
    for start in range(2 * len(twice_area)):
        if seen[start]:
            continue
        total, h = 0.0, start
        while not seen[h]:
            seen[h] = 1
            e, back = divmod(h, 2)
            total += -twice_area[e] if back else twice_area[e]
            c, m = place[h ^ 1]          # the twin leaves the crossing h reaches
            ring = rotation[c]
            h = ring[(m - 1) % len(ring)]
        if total > 0:
            areas.append(total / 2)
    return areas
