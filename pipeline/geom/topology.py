"""The topology certificate: the signed Gauss code of a set of planar curves.

Every later configuration of the string (taut curves, loose and tight layouts,
every step of the tightening motion, the top view of the 3D path) must have the
input's signed Gauss code — the same crossings in the same order along every
strand, up to relabelling, with the same handedness (DESIGN §5). Over/under is
not visible in a plane curve; it is carried over from the input code, so what a
plane curve can get wrong is the order of crossings and their handedness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geom import planar
from pipeline.geom.polyline import cumulative_length


@dataclass(frozen=True)
class PlaneCrossings:
    """Crossings of plane polylines.

    Attributes
    ----------
    table : planar.SegmentTable
    hits : list of planar.Hit
        Every decided pair (including degenerate kinds).
    passes : list of list of (s, crossing index, direction (2,))
        Per polyline, its passes through crossings sorted by arc length s (mm).
    """

    table: planar.SegmentTable
    hits: list
    passes: list

    @property
    def crossings(self) -> list:
        return [h for h in self.hits if h.kind == "cross"]

    @property
    def degenerate(self) -> list:
        return [h for h in self.hits if h.kind != "cross"]


def plane_crossings(polylines, *, vertex_gap: float, eps: float) -> PlaneCrossings:
    """All crossings of the polylines, with each strand's passes in order.

    Cost: O((n + m) log n) for n segments and m candidate pairs (STRtree).
    """
    table = planar.segment_table(polylines)
    hits = planar.decide_pairs(table, planar.candidate_pairs(table), vertex_gap=vertex_gap, eps=eps)
    cums = [cumulative_length(p) for p in polylines]
    passes = [[] for _ in polylines]
    for c, h in enumerate(h for h in hits if h.kind == "cross"):
        for seg, t in ((h.i, h.t), (h.j, h.u)):
            k, i = int(table.strand[seg]), int(table.index[seg])
            s = cums[k][i] + t * (cums[k][i + 1] - cums[k][i])
            d = table.ends[seg] - table.starts[seg]
            passes[k].append((float(s), c, d / np.hypot(*d)))
    for lst in passes:
        lst.sort(key=lambda e: e[0])
    return PlaneCrossings(table, hits, passes)


@dataclass(frozen=True)
class CodeCheck:
    """Result of :func:`check_signed_code`: ``ok`` and, if not, the first reason.

    ``visit_s`` holds, per strand, the arc length (mm) of each visit along the
    checked curve (when ``ok``), so later stages can find stretches between visits.
    ``positions`` maps each label to its crossing point (mm).
    """

    ok: bool
    reason: str = ""
    crossings: int = 0
    visit_s: tuple = ()
    positions: dict = None


def check_signed_code(polylines, reference, *, vertex_gap: float = 1e-9, eps: float = 1e-9) -> CodeCheck:
    """Do these curves have the reference's signed Gauss code (up to relabelling)?

    Parameters
    ----------
    polylines : list of (n_i, 2) float, mm
        The curves, one per strand, oriented like the reference strands.
    reference : tuple of tuple of (label, over, handedness)
        Per strand, as :meth:`pipeline.artifacts.Diagram.signed_code` gives.

    Returns
    -------
    CodeCheck
    """
    pc = plane_crossings(polylines, vertex_gap=vertex_gap, eps=eps)
    if pc.degenerate:
        h = pc.degenerate[0]
        return CodeCheck(False, f"degenerate contact ({h.kind}) at ({h.point[0]:.3f}, {h.point[1]:.3f}) mm")
    found = sum(len(p) for p in pc.passes) // 2
    wanted = sum(len(r) for r in reference) // 2
    if found != wanted:
        return CodeCheck(False, f"{found} crossings instead of {wanted}", found)
    label_of, crossing_of = {}, {}
    over_dir, under_dir = {}, {}
    for k, (ps, ref) in enumerate(zip(pc.passes, reference)):
        if len(ps) != len(ref):
            return CodeCheck(False, f"strand {k} passes {len(ps)} crossings instead of {len(ref)}", found)
        for n, ((s, c, d), (label, over, _)) in enumerate(zip(ps, ref)):
            if label_of.get(c, label) != label or crossing_of.get(label, c) != c:
                return CodeCheck(False, f"strand {k}, visit {n + 1}: crossing order differs from the code", found)
            label_of[c], crossing_of[label] = label, c
            (over_dir if over else under_dir)[label] = d
    hand_ref = {label: hand for ref in reference for (label, _, hand) in ref}
    for label, hand in hand_ref.items():
        do, du = over_dir[label], under_dir[label]
        got = 1 if do[0] * du[1] - do[1] * du[0] > 0 else -1
        if got != hand:
            return CodeCheck(False, f"crossing {label} changed handedness", found)
    crossings = pc.crossings
    positions = {label: tuple(crossings[c].point) for label, c in crossing_of.items()}
    visit_s = tuple(tuple(s for s, _, _ in ps) for ps in pc.passes)
    return CodeCheck(True, "", found, visit_s, positions)
