"""The spool threading plan: numbered steps for laying the string with a spool
around the rods at their loose positions (thesis §4.3.1; DESIGN §2 "spool").

When no arrangement fixture is printed, a robot arm (the thesis' two-magnet gripper,
Fig 4.21) or a person lays the string from a spool along the loose curve
(:attr:`pipeline.artifacts.Layout.loose_strands`), around the rods standing at their
loose positions; the end weights then pull it taut into
:attr:`~pipeline.artifacts.Layout.loose_paths`. "The entire procedure of arrangement is
just to follow the knot diagram around the tightening fixture and make all
under-crossings." This module writes that procedure down:

1. **Crossings** of the loose curve, labelled by the input's Gauss code
   (:func:`pipeline.geom.topology.check_signed_code`; the loose layout keeps the code).
2. **Rods** passed: the contacts of the loose taut string, in order, each with its side
   and wrap angle. A contact lies between two crossing visits of the taut string; its
   place on the loose curve is the point of the same stretch (between the same two
   visits) nearest the rod with the rod on the contact's side, taken in order.
3. **Steps** per strand, strands in diagram order, each strand from its first point:
   ``start`` (the end's weight eyelet), ``rod``, ``over``/``under`` at every crossing
   visit in Gauss-code order, ``end``.
4. **Re-grasps.** A visit needs the spool passed under string already on the table
   exactly when it is an under-visit whose over-pass was laid earlier in the threading
   order; an under-visit laid first lies flat and its over-pass is laid on top later,
   and an over-visit never needs one. So each crossing costs one re-grasp or none:
   one iff its second visit in threading order is the under one. (Threading a strand
   from its other end swaps first and second visits of its self-crossings, so the two
   directions together need exactly its number of self-crossings;
   :attr:`SpoolPlan.regrasps_reversed` reports the other direction.)
5. **IncreaseCellSizes** (thesis §4.3.3), as a check: at a re-grasp the spool is put
   down on the near side of the laid pass, pushed under it and picked up on the far
   side. Near side: one of the two cells flanking the stretch of the under-pass that
   ends at the crossing; far side: one of the two flanking the stretch that starts
   there; the roomier of each pair is used (outside the knot: no limit). The cells are
   the bounded faces of the loose curve; the room in a cell is its largest disc clear
   of the string (centreline offset by the string radius) and of every rod; the
   clearance is that disc's radius minus the spool's. The final cells are used, which
   is conservative: at the time of a re-grasp the string not yet laid bounds nothing.
   A required cell with less than :attr:`pipeline.params.Tolerance.clearance_mm` of
   clearance raises :class:`~pipeline.errors.KnotError`.

Cost: one signed-code check of the loose curve and one of the taut string (O((n + m)
log n) each), a polygonize of the loose curve, one inscribed-circle search per cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.arrangement.spool_geometry import (OUTSIDE, cell_room, curve_length, loose_cells, loose_crossings,
                                                 rod_passes, taut_visit_s)
from pipeline.errors import KnotError

STEP_KINDS = ("start", "rod", "over", "under", "end")


@dataclass(frozen=True)
class SpoolStep:
    """One numbered step of the threading plan.

    Attributes
    ----------
    index : int
        1-based, global across strands (strands in diagram order).
    strand : str
        The strand's id.
    kind : str
        One of :data:`STEP_KINDS`: ``start`` (leave the end's weight eyelet), ``rod``
        (pass a rod), ``over`` / ``under`` (a crossing visit, this pass over or under),
        ``end`` (reach the other end's eyelet).
    label : int
        Crossing label for ``over``/``under``; 0 otherwise.
    rod : int
        Rod id for ``rod``; -1 otherwise.
    position : (2,) float, mm
        Where on the loose curve the step happens (working frame).
    s_mm : float
        Arc length along the strand's loose curve, mm.
    side : str
        ``rod``: ``left`` or ``right`` — the rod's side of the string, looking along
        the direction of laying (left: the string wraps it counter-clockwise); else "".
    wrap_deg : float
        ``rod``: the angle the string wraps once pulled taut, degrees; else 0.
    regrasp : bool
        An under-visit whose over-pass is already laid: the spool is passed under it.
    partner : int
        Crossing visits: the index of the step at the crossing's other visit; else 0.
    cells : tuple of int
        Re-grasps: (cell the spool is put down in, cell it is picked up in), diagram cell
        numbers (:attr:`pipeline.artifacts.Cell.index`), :data:`OUTSIDE` for outside the
        knot; () otherwise.
    text : str
        The instruction in plain English.
    """

    index: int
    strand: str
    kind: str
    label: int
    rod: int
    position: tuple
    s_mm: float
    side: str
    wrap_deg: float
    regrasp: bool
    partner: int
    cells: tuple
    text: str


@dataclass(frozen=True)
class CellClearance:
    """Room for the spool in one cell of the loose curve.

    Attributes
    ----------
    cell : int
        Diagram cell number (:attr:`pipeline.artifacts.Cell.index`).
    clearance_mm : float
        Radius of the largest disc in the cell clear of the string surface and the rods,
        minus the spool's radius, mm (negative: the spool does not fit).
    centre : (2,) float, mm
        Centre of that disc: where the spool goes down or comes up.
    rods : tuple of int
        Ids of the rods standing in the cell.
    required_by : tuple of int
        Indices of the re-grasp steps whose spool passes through this cell.
    """

    cell: int
    clearance_mm: float
    centre: tuple
    rods: tuple
    required_by: tuple


@dataclass(frozen=True)
class SpoolPlan:
    """The threading plan for the spool variant (module docstring).

    Attributes
    ----------
    spool_diameter_mm, rod_radius_mm, string_diameter_mm : float
    strands : tuple of str
        Strand ids, in threading order.
    steps : tuple of SpoolStep
    regrasps : int
        Steps with ``regrasp`` set.
    regrasps_reversed : int
        Re-grasps needed if every strand were laid from its other end instead.
    cells : tuple of CellClearance
        Every bounded cell of the loose curve, by cell number.
    min_clearance_mm : float
        Smallest clearance over the cells the re-grasps pass through (inf when none).
    min_clearance_cell : int
        That cell (0 when no re-grasp passes a bounded cell).
    route_length_mm : float
        String laid along the loose curve, all strands, mm.
    strand_lengths_mm : tuple of float
        Per strand, mm.
    taut_length_mm : float
        The same string once the weights pull it taut around the loose rods, mm
        (:attr:`pipeline.artifacts.Layout.loose_length_mm`).
    """

    spool_diameter_mm: float
    rod_radius_mm: float
    string_diameter_mm: float
    strands: tuple
    steps: tuple
    regrasps: int
    regrasps_reversed: int
    cells: tuple
    min_clearance_mm: float
    min_clearance_cell: int
    route_length_mm: float
    strand_lengths_mm: tuple
    taut_length_mm: float

    def rods_of(self, strand: str) -> tuple:
        """Rod ids passed by one strand, in laying order."""
        return tuple(s.rod for s in self.steps if s.strand == strand and s.kind == "rod")


def spool_plan(diagram, layout, material, fixture, tolerance) -> SpoolPlan:
    """The spool threading plan for a loose layout (module docstring).

    Parameters
    ----------
    diagram : Diagram
        Its strands' Gauss codes (visit order, over/under) and cells (numbering).
    layout : Layout
        ``loose_strands`` ((n, 2) float, mm: the route), ``rods`` (``loose`` positions, mm)
        and ``loose_paths`` (the taut string there: which rods, which side, wrap).
    material : Material (pipeline.params)
        ``string_diameter_mm``.
    fixture : Fixture (pipeline.params)
        ``rod_diameter_mm``, ``spool_diameter_mm`` (default 20 mm).
    tolerance : Tolerance
        ``clearance_mm``: the least gap between the spool and the string or a rod.

    Returns
    -------
    SpoolPlan

    Raises
    ------
    KnotError
        When the spool does not fit a cell a re-grasp must pass through
        (``where="fixture.spool_diameter_mm"``), or the spool diameter is not a
        positive size.
    """
    spool_d = float(fixture.spool_diameter_mm)
    if not (math.isfinite(spool_d) and spool_d > 0):
        raise KnotError(f"spool diameter {spool_d!r} mm is not a positive size", where="fixture.spool_diameter_mm",
                        fix="give the spool's outer diameter in mm, e.g. 20")
    rod_r = float(fixture.rod_diameter_mm) / 2
    string_d = float(material.string_diameter_mm)
    strands = [np.asarray(s, dtype=np.float64) for s in layout.loose_strands]
    reference = diagram.signed_code()
    loose_s, positions = loose_crossings(strands, reference)
    taut_s = taut_visit_s(diagram, layout.loose_paths, string_d)
    rod_ids = [r.id for r in layout.rods]
    centres = {r.id: np.asarray(r.loose, dtype=np.float64) for r in layout.rods}

    faces, cell_numbers, edge_cell = loose_cells(diagram, strands, loose_s)
    room = cell_room(faces, cell_numbers, centres, rod_r, string_d / 2, spool_d / 2)

    events = _events(diagram, layout, strands, loose_s, positions, taut_s, rod_ids, centres)
    partner, regrasp, through, required = _regrasps(events, room, edge_cell)

    ids = [s.id for s in diagram.strands]
    steps = []
    for n, (k, kind, p) in enumerate(events):
        steps.append(_step(n, ids[k], kind, p, partner.get(n), n in regrasp, through.get(n, ()), spool_d))
    cells = tuple(CellClearance(cell=c, clearance_mm=float(room[c][0]), centre=tuple(map(float, room[c][1])),
                                rods=tuple(room[c][2]), required_by=tuple(required.get(c, ())))
                  for c in sorted(room) if c != OUTSIDE)
    tight_spots = sorted((room[c][0], c) for c in required)
    min_clear, min_cell = tight_spots[0] if tight_spots else (math.inf, 0)
    if min_cell and min_clear < tolerance.clearance_mm:
        label = events[required[min_cell][0] - 1][2]["label"]
        largest = spool_d + 2 * (min_clear - tolerance.clearance_mm)
        raise KnotError(
            f"the {spool_d:g} mm spool does not pass cell {min_cell} for the re-grasp at crossing {label}: "
            f"{min_clear:.2f} mm of clearance to the string and rods, {tolerance.clearance_mm:g} mm needed",
            where="fixture.spool_diameter_mm",
            fix=(f"use a spool of at most {max(largest, 0.0):.1f} mm diameter" if largest > 0 else
                 "use a smaller spool") + ", or enlarge the cells the re-grasps pass (IncreaseCellSizes)")
    lengths = tuple(float(curve_length(s)) for s in strands)
    return SpoolPlan(
        spool_diameter_mm=spool_d, rod_radius_mm=rod_r, string_diameter_mm=string_d, strands=tuple(ids),
        steps=tuple(steps), regrasps=len(regrasp), regrasps_reversed=_regrasps_reversed(diagram),
        cells=cells, min_clearance_mm=float(min_clear), min_clearance_cell=int(min_cell),
        route_length_mm=float(sum(lengths)), strand_lengths_mm=lengths,
        taut_length_mm=float(sum(p.length for p in layout.loose_paths)))


def _events(diagram, layout, strands, loose_s, positions, taut_s, rod_ids, centres) -> list:
    """Steps 2–3 of the module docstring: per strand, merged stretch by stretch, its start,
    the rods passed between visits j−1 and j, then visit j, and its end:
    [(strand k, kind, payload dict), ...] with points in mm and ``s`` the arc length."""
    events = []  # (strand k, kind, payload)
    for k, strand in enumerate(diagram.strands):
        passes = rod_passes(strands[k], loose_s[k], taut_s[k], layout.loose_paths[k], rod_ids, centres)
        events.append((k, "start", {"point": strands[k][0], "s": 0.0}))
        for j in range(len(strand.visits) + 1):
            for p in passes[j]:
                events.append((k, "rod", p))
            if j < len(strand.visits):
                token = strand.visits[j]
                label = int(token[:-1])
                events.append((k, "over" if token.endswith("+") else "under",
                               {"label": label, "visit": j, "point": np.asarray(positions[label]),
                                "s": loose_s[k][j]}))
        events.append((k, "end", {"point": strands[k][-1], "s": float(curve_length(strands[k]))}))
    return events


def _regrasps(events, room, edge_cell):
    """Steps 4–5 of the module docstring: (partner, regrasp, through, required): each
    crossing visit's partner step, the steps that need a re-grasp, the (near, far) cells
    each passes and, per cell, the (1-based) steps that need it."""
    # Crossing visits: partner steps, and which visit comes second in threading order.
    by_label: dict = {}
    for n, (k, kind, p) in enumerate(events):
        if kind in ("over", "under"):
            by_label.setdefault(p["label"], []).append(n)
    partner = {}
    for label in sorted(by_label):
        a, b = by_label[label]
        partner[a], partner[b] = b, a
    regrasp = {n for n, (_, kind, _) in enumerate(events) if kind == "under" and partner[n] < n}

    # Cells the re-grasps pass through: the roomier flank before and after the crossing.
    def roomier(cells):
        return max(cells, key=lambda c: (room[c][0], -c))

    required: dict = {}
    through = {}
    for n in sorted(regrasp):
        k, _, p = events[n]
        j = p["visit"]
        down = roomier(sorted({edge_cell[(k, j, side)] for side in (1, -1)}))
        up = roomier(sorted({edge_cell[(k, j + 1, side)] for side in (1, -1)}))
        through[n] = (down, up)
        for c in (down, up):
            if c != OUTSIDE:
                required.setdefault(c, []).append(n + 1)
    return partner, regrasp, through, required


def _regrasps_reversed(diagram) -> int:
    """Re-grasps if every strand were laid from its other end (strands in the same order):
    the second visit of a crossing is then the later strand's, or on one strand the
    earlier visit; a re-grasp when that visit is an under-visit."""
    visits: dict = {}
    for k, strand in enumerate(diagram.strands):
        n = len(strand.visits)
        for j, token in enumerate(strand.visits):
            visits.setdefault(int(token[:-1]), []).append(((k, n - 1 - j), token.endswith("-")))
    return sum(max(pair)[1] for _, pair in sorted(visits.items()))


def _where(cell: int) -> str:
    return "outside the knot" if cell == OUTSIDE else f"in cell {cell}"


def _step(n, strand_id, kind, p, partner, regrasp, cells, spool_d) -> SpoolStep:
    """One step with its instruction text (positions in the text to 0.1 mm)."""
    x, y = (float(v) for v in p["point"])
    at = f"({x:.1f}, {y:.1f}) mm"
    label, rod, side, wrap = 0, -1, "", 0.0
    other = partner + 1 if partner is not None else 0
    if kind == "start":
        text = (f"Strand {strand_id}: pass the end through its weight eyelet at {at} and hang the weight; "
                f"wind the rest on the {spool_d:g} mm spool and lay the string from here.")
    elif kind == "end":
        text = f"Strand {strand_id}: finish at the eyelet at {at}; pass the end through it and hang its weight."
    elif kind == "rod":
        rod, side, wrap = p["rod"], p["side"], float(p["wrap_deg"])
        turns = f"{wrap:.0f}°" if wrap < 360 else f"{int(wrap // 360)} full turn(s) + {wrap % 360:.0f}°"
        text = f"Pass rod {rod} on the {side}: the string wraps it {p['turn']}, {turns} once taut."
    else:
        label = p["label"]
        if kind == "over" and other < n + 1:
            text = f"Crossing {label}: lay the string over the pass laid at step {other}."
        elif kind == "over":
            text = f"Crossing {label}: lay the string flat; the later pass (step {other}) goes under it."
        elif not regrasp:
            text = f"Crossing {label}: lay the string flat; the later pass (step {other}) is laid over it."
        else:
            down, up = cells
            text = (f"Crossing {label}, re-grasp: put the spool down {_where(down)}, pass it under the string "
                    f"laid at step {other} and pick it up {_where(up)}.")
    return SpoolStep(index=n + 1, strand=strand_id, kind=kind, label=label, rod=rod,
                     position=(x, y), s_mm=float(p["s"]), side=side, wrap_deg=wrap, regrasp=regrasp,
                     partner=other, cells=tuple(cells), text=text)
