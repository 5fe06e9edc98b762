"""The vertical elements of the arrangement fixture and their occlusion plan.

DESIGN §5 "one workable scheme for separation": the middle slab holds only straight
vertical holes, and the cut between the middle halves is a wall y = f(x) through the
centre of every vertical element, so the elements need disjoint intervals on one axis
(:mod:`pipeline.geom.occlusion` finds the axis and placement). The elements are:

* a vertical string section on every c-path whose two ends change layer (over at
  one crossing, under at the next), kept a channel plus a wall (divided by the
  crossing's sine) away from both crossings, so it meets neither crossing's channels;
* for the six-piece variant, every rod, standing through the block.

A string section's interval is its hole, a wall and the clearance; a rod's is its
hole (rod + clearance all round + the printer's hole compensation, :mod:`pipeline.fits`)
and a wall on either side. The staircase cut steps inside a
section's hole (between the string and the hole's edge), or midway between two rods,
so each half keeps at least a wall between a step and the next hole.

The candidates (:mod:`pipeline.candidates`: the default channel, a smaller one, the
spool plan) are tried in turn by the layout, which reports the elements' forced block
length (the span of the placed intervals along the axis, at least the sum of their
widths) against the bed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geom.occlusion import Element, lower_bound_block_length, plan_occlusion
from pipeline.geom.polyline import cumulative_length, sub_polyline
from pipeline.geom.topology import plane_crossings

@dataclass(frozen=True)
class Elements:
    sections: tuple  # Element per vertical string section
    section_info: tuple  # (c-path index, from visit, to visit) per section
    rods: tuple  # Element per rod (six-piece)


def vertical_elements(diagram, loose_strands, loose, stationary, rods, channel, wall, clearance,
                      channel_override=None, hole_comp=0.0) -> Elements:
    """Vertical sections (one per layer-changing c-path) and rod elements on the loose layout."""
    channel = channel_override or channel
    sections, info = [], []
    by_label = {c.label: c for c in diagram.crossings}
    # Where each visit lies on the loose strands: their crossings in order along each
    # strand are the code's visits (the loose layout is certified), and the layout's
    # deformations are not uniform, so they are found, not scaled.
    passes = plane_crossings(loose_strands, vertex_gap=0.0, eps=1e-9).passes
    visit_s = [[s_ for s_, _, _ in ps] for ps in passes]
    for idx, cp in enumerate(diagram.cpaths):
        if cp.start == "end" or cp.end == "end" or cp.start[-1] == cp.end[-1]:
            continue
        strand = loose_strands[cp.strand]
        cum = cumulative_length(strand)
        visits = diagram.strands[cp.strand].visits
        path = sub_polyline(strand, cum, visit_s[cp.strand][visits.index(cp.start)],
                            visit_s[cp.strand][visits.index(cp.end)])
        forbidden = []
        for token, end in ((cp.start, path[0]), (cp.end, path[-1])):
            c = by_label[int(token[:-1])]
            reach = (channel + wall) / max(math.sin(math.radians(c.angle_deg)), 0.3) + channel / 2
            forbidden.append((float(end[0]), float(end[1]), float(reach)))
        sections.append(Element(key=f"section {cp.start}/{cp.end}", width_mm=channel + wall + clearance,
                                path=np.ascontiguousarray(path), forbidden=tuple(forbidden)))
        info.append((idx, cp.start, cp.end))
    rod_width = 2 * rods.rod_radius_mm + 2 * clearance + hole_comp + 2 * wall
    rod_elements = tuple(Element(key=f"rod {i}", width_mm=rod_width, path=np.asarray([p], dtype=np.float64))
                         for i, p in sorted(loose.items()))
    return Elements(tuple(sections), tuple(info), rod_elements)


def occlusion_for(elements: Elements, loose_strands, with_rods: bool):
    """The occlusion plan of one variant and its per-section records."""
    allpts = np.vstack([np.asarray(s) for s in loose_strands])
    centre = tuple(map(float, (allpts.min(axis=0) + allpts.max(axis=0)) / 2))
    items = elements.sections + (elements.rods if with_rods else ())
    # max_stretch 8: feasibility is not always monotone in the stretch (forbidden discs
    # cut windows into pieces), and a search capped at 4 missed plans at 2.9
    plan = plan_occlusion(items, centre, max_stretch=8.0)
    block = max(plan.block_length_mm, lower_bound_block_length(items)) if items else 0.0
    by_key = {p.key: p for p in plan.placements}
    records = tuple({"cpath": idx, "from": a, "to": b, "position": list(by_key[e.key].position),
                     "interval": list(by_key[e.key].interval)}
                    for (idx, a, b), e in zip(elements.section_info, elements.sections))
    return plan, records, float(block), len(items)
