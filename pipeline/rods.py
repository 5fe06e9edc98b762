"""Stage ``rods``: where the tightening rods stand (thesis §4.3.3 RodPlacement, Theorem 3).

1. **Scale.** The rod diameter is hardware (``fixture.rod_diameter_mm``). A rod fits a
   cell when the cell's largest inscribed circle (distance to the string centreline)
   is at least the *disc radius* r = rod radius + string radius + clearance. The
   working frame is the diagram scaled about its bounding-box centre by
   max(1, min_scale), min_scale = max over cells of r / r_inscribed (the tight
   configuration is the trace at its real size or scaled up just enough, DESIGN §2).
2. **Placement.** One rod at the centre of every cell's inscribed circle.
3. **Removal.** Rods the taut string does not touch go first: the taut curve stays
   locally shortest without them, so it is unchanged. Then each touched rod, in
   order of increasing total wrap (ties by cell), is removed when the taut curve
   without it still passes the *cell test*: it has the input's signed Gauss code
   (:func:`pipeline.geom.topology.check_signed_code`) and exactly k − s + 1 bounded
   cells, none smaller in area than a string cross-section (d², a cell that small has
   collapsed onto the string). Beyond the loose string's stacking order, a trial's cell
   test flips only the shared rods whose passes the removal moved (or that certified
   flipped): the others lie as they certified, so flipping them cannot mend the code
   (:func:`pipeline.geom.taut.certify.certified_curves`, ``flips``). A chain of 20
   overhands' 42 failing trials tried 124 orders instead of 1572 (rods stage 34.7 →
   14.3 s, the same rods). A trial's taut solve starts from the current paths' contacts
   on the rods that stay (:func:`_warm_anchors`), accepted on the solver's own
   certificate and so the cold solve's floats (11.8 → 7.2 s).
4. **Doubling (Theorem 3).** A rod touched by two or more passes of the string is
   split into one copy per pass, each moved from the rod's centre towards the midpoint
   of its contact arc by the same distance d. Copies whose arc midpoints are Δ apart in
   angle end 2·d·sin(Δ/2) apart; d is chosen so every pair is at least two disc radii
   plus a clearance apart — disjoint discs, so each pass keeps clearance from the
   other copy, and the rods themselves 2·rod radius + string + 3·clearance apart. The
   string is re-solved and the step repeated until no rod carries two passes.
   A copy that would come nearer the traced string than a quarter disc radius, or cut
   another rod, does not fit at this scale: that rod stays shared (``RodSet.shared``), for the
   layout stage to split where its loose layout gives room. (Growing the scale until
   every split fits was tried: it doubled the figure-eight's size and still left
   passes stacked on one side of a rod, which cross on it and cannot be split.)

Every certificate is re-checked on the final set. Cost: O(n) taut solves for n
cells (each solve: see :mod:`pipeline.geom.taut.path`), memoised per rod subset.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.taut.strings import taut_strings
from pipeline.artifacts import LengthConstraint, Rod, RodSet, StationaryConstraint
from pipeline.errors import KnotError
from pipeline.geom.polyline import frozen, polyline_distance, polyline_length
from pipeline.geom.stack_order import PlanStrands
from pipeline.geom.taut.certify import OrderMemo, cell_test

SCALE_MARGIN = 1e-3  # discs strictly inside the inscribed circles
SCALE_STEP = 1.05  # growth when doubled copies do not fit
MAX_DOUBLING_ROUNDS = 8
MAX_SCALE_GROWTH = 4.0  # beyond this the drawing, not the scale, is the problem
# Fixtures larger than the bed print as tiles glued at dovetails, in both directions
# (pipeline.arrangement.tiles, pipeline.drive.parts): a knot may span this many beds a side.
MAX_BEDS_A_SIDE = 4
COPY_TRACE_GAP = 0.25  # a copy keeps this many disc radii from the trace


def rods(diagram, knot, material, fixture, tolerance, printer) -> RodSet:
    """Place, thin out and double the rods (see the module docstring).

    Parameters
    ----------
    diagram : Diagram
    knot : KnotSpec
        Its constraints say which rods are stationary.
    material, fixture, printer : Material, Fixture, Printer (pipeline.params)
        ``string_diameter_mm``; ``rod_diameter_mm``; ``bed_mm``.
    tolerance : Tolerance

    Returns
    -------
    RodSet

    Raises
    ------
    KnotError
        When no scale within MAX_BEDS_A_SIDE beds a side gives every cell its rod.
    """
    rod_r = fixture.rod_diameter_mm / 2.0
    string_d = material.string_diameter_mm
    disc_r = rod_r + string_d / 2.0 + tolerance.clearance_mm
    if not diagram.cells:
        raise KnotError("the drawing has no closed cell to hold a rod", where="strands",
                        fix="a knot needs at least one cell: check that the strands really wind round each other")
    min_scale = max(disc_r / cell.inscribed_radius_mm for cell in diagram.cells)
    allpts = np.vstack([s.points for s in diagram.strands])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    centre = (lo + hi) / 2.0
    scale = max(1.0, min_scale) * (1.0 + SCALE_MARGIN)
    while True:
        _check_bed(hi - lo, scale, disc_r, printer, min_scale)
        if scale > MAX_SCALE_GROWTH * max(1.0, min_scale):
            raise KnotError(f"no rod layout up to scale {scale:.2f} keeps the knot: the taut string changes its "
                            f"crossings or collapses a cell", where="strands",
                            fix="trace the knot with clearly separated strands and rounder, more even cells")
        design = _Design(diagram, centre, scale, rod_r, disc_r, string_d, tolerance.clearance_mm)
        if design.run():
            break
        scale *= SCALE_STEP
    stationary = _stationary_rods(design, diagram, knot)
    final = tuple(Rod(id=i, centre=tuple(map(float, design.centres[i])), cell=design.cells[i],
                      origin=design.origins[i], stationary=i in stationary,
                      contacts=tuple(design.contacts_of(i)))
                  for i in range(len(design.centres)))
    copies = {}
    for rod in final:
        copies[rod.cell] = copies.get(rod.cell, 0) + 1
    return RodSet(scale=float(scale), min_scale=float(min_scale), scale_centre=tuple(map(float, centre)),
                  rod_radius_mm=rod_r, disc_radius_mm=disc_r, strands=tuple(frozen(s) for s in design.strands),
                  placed=tuple(tuple(map(float, c)) for c in design.placed), removed=tuple(design.removed),
                  doubled=tuple((cell, n) for cell, n in sorted(copies.items()) if n > 1),
                  shared=tuple(rod.id for rod in final if len(rod.contacts) > 1), rods=final, taut=tuple(design.paths),
                  traced_length_mm=tuple(polyline_length(s) for s in design.strands),
                  taut_length_mm=tuple(p.length for p in design.paths), solves=design.solves)


def _check_bed(extent, scale, disc_r, printer, min_scale):
    """Refuse a knot whose rods at ``scale`` span more than :data:`MAX_BEDS_A_SIDE` beds
    on a side (mm): beyond that a fixture would be more glue joint than part."""
    bed = sorted(printer.bed_mm[:2])
    size = sorted((extent * scale + 2 * disc_r).tolist())
    if size[0] > MAX_BEDS_A_SIDE * bed[0] or size[1] > MAX_BEDS_A_SIDE * bed[1]:
        raise KnotError(f"at scale {scale:.2f} (every cell needs {min_scale:.2f} to hold a rod) the knot is "
                        f"{size[1]:.0f} × {size[0]:.0f} mm, larger than {MAX_BEDS_A_SIDE} × {MAX_BEDS_A_SIDE} tiles "
                        f"of the {bed[1]:.0f} × {bed[0]:.0f} mm bed",
                        where="fixture.rod_diameter_mm",
                        fix="use thinner rods (fixture.rod_diameter_mm), a larger bed (printer.bed_mm), "
                            "or trace the knot with rounder, more even cells")


def _warm_anchors(ids, paths, new_ids) -> list:
    """Per strand, the anchors (:func:`pipeline.geom.taut.strings.path_anchors`) of ``paths``
    among rods ``ids`` on the rods of ``new_ids`` (re-indexed to them), those on rods gone
    left out: a warm start for the taut solve among ``new_ids``. The solver accepts it only
    on its own certificate (converged fix-ups, the input's homotopy word), which gives the
    cold solve's floats; else it solves cold (:func:`pipeline.geom.taut.discs.warm_start`)."""
    from pipeline.geom.taut.strings import path_anchors

    index = {rod: n for n, rod in enumerate(new_ids)}
    return [tuple((index[ids[d]], side, sweep) for d, side, sweep in path_anchors(p) if ids[d] in index)
            for p in paths]


def _pass_arcs(ids, paths) -> dict:
    """rod id → its passes' arcs, (strand, centre, radius, start angle, sweep), in the order
    of :func:`pipeline.geom.stack_order.passes_by_disc`."""
    from pipeline.geom.stack_order import passes_by_disc

    def arc(k, n):
        a = paths[k].pieces[n]
        return (k, a.centre, a.radius, a.start_angle, a.sweep)

    return {ids[d]: [arc(k, n) for k, n in lst] for d, lst in passes_by_disc(paths).items()}


def _changed_rods(ids, paths, memo, t_ids, t_paths):
    """The discs of a removal trial (``t_ids``, ``t_paths``) whose single flips its cell test
    tries (:func:`pipeline.geom.taut.certify.certified_curves`' ``flips``): those whose
    passes differ from the configuration that certified (``ids``, ``paths``, its order in
    ``memo``) or that certified in other than the loose string's order; None (all) where
    that configuration's search did not use the loose string's order."""
    if memo.order is None or memo.hint is None:
        return None
    before, after = _pass_arcs(ids, paths), _pass_arcs(t_ids, t_paths)
    flipped = {ids[d] for d in memo.order if memo.order[d] != memo.hint.get(d)}
    return {d for d, rod in enumerate(t_ids) if after.get(rod) != before.get(rod) or rod in flipped}


class _Design:
    """One attempt at a given scale; ``run()`` is False when the scale is too small."""

    def __init__(self, diagram, centre, scale, rod_r, disc_r, string_d, clearance):
        self.diagram = diagram
        self.cell_test, self.verdict = cell_test(diagram, string_d), cell_test(diagram, string_d, straight=True)
        self.rod_r, self.disc_r, self.clearance = rod_r, disc_r, clearance
        self.centre, self.scale = centre, scale
        self.strands = PlanStrands((s.points - centre) * scale + centre for s in diagram.strands)
        self.placed = [(np.asarray(c.inscribed_centre) - centre) * scale + centre for c in diagram.cells]
        self.centres = list(self.placed)
        self.cells = [c.index for c in diagram.cells]
        self.origins = list(self.cells)
        self.removed, self.doubled = [], []
        self.solves = 0
        self._memo: dict = {}
        self.paths = []

    # -- solving
    def solve(self, ids, near=None) -> list:
        """Taut paths of all strands among rods ``ids`` (contacts' discs re-indexed to rod ids);
        ``near``: (ids, paths) of a configuration with these rods and others, whose contacts on
        rods still there seed the solve (a removal trial: :func:`_warm_anchors`)."""
        ids = tuple(sorted(ids))
        if ids not in self._memo:
            seeds = None if near is None else _warm_anchors(near[0], near[1], ids)
            self._memo[ids] = (ids, taut_strings(self.strands, [self.centres[i] for i in ids], self.disc_r,
                                                 anchors=seeds))
            self.solves += len(self.strands)
        return self._memo[ids]

    def holds(self, paths, memo=None, flips=None) -> bool:  # the verdict alone: segments sampled at their ends
        return self.verdict(paths, self.strands, memo=memo, flips=flips) is not None

    def certified(self, paths, memo=None, flips=None):
        """Certified sampled curves and their CodeCheck, or None (:func:`cell_test`, with its
        ``memo`` and ``flips``)."""
        return self.cell_test(paths, self.strands, memo=memo, flips=flips)

    def contacts(self, ids, paths) -> dict:
        """rod id → [(strand, contact), ...]."""
        out = {i: [] for i in ids}
        for k, path in enumerate(paths):
            for c in path.contacts:
                out[ids[c.disc]].append((k, c))
        return out

    def shared_count(self, ids, paths) -> int:
        return sum(len(lst) > 1 for lst in self.contacts(ids, paths).values())

    def contacts_of(self, rod_id):
        ids, paths = self._final
        return [(k, c.pass_index, float(c.wrap)) for k, c in self.contacts(ids, paths)[rod_id]]

    # -- the procedure
    def run(self) -> bool:
        active = list(range(len(self.centres)))
        if not self.holds(self.solve(active)[1]):
            return False
        active = self.double(active)
        ids, paths = self.solve(active)
        touched = self.contacts(ids, paths)
        self.removed = [self.cells[i] for i in ids if not touched[i]]
        active = [i for i in active if touched[i]]
        ids, paths = self.solve(active)
        wraps = {i: sum(c.wrap for _, c in lst) for i, lst in self.contacts(ids, paths).items()}
        memo = OrderMemo()
        self.holds(paths, memo)   # the order the current rods certify in, for the trials' flips
        for rod in sorted(active, key=lambda i: (wraps[i], self.cells[i], i)):
            trial = [i for i in active if i != rod]
            t_ids, t_paths = self.solve(trial, near=(ids, paths))
            # Keep a rod whose removal would pile a second pass onto another rod: that
            # would undo a split that doubling made.
            t_memo = OrderMemo()
            if self.shared_count(t_ids, t_paths) <= self.shared_count(ids, paths) and self.holds(
                    t_paths, t_memo, _changed_rods(ids, paths, memo, t_ids, t_paths)):
                active, ids, paths, memo = trial, t_ids, t_paths, t_memo
                self.removed.append(self.cells[rod])
        active = self.double(active)
        active = self.restore_lone_copies(active)
        # A cell whose every copy went is "removed"; one that keeps a copy is not.
        kept_cells = {self.cells[i] for i in active}
        self.removed = sorted({c for c in self.removed if c not in kept_cells})
        self.keep_only(active)
        self._final = self.solve(list(range(len(self.centres))))
        self.paths = self._final[1]
        return True

    def double(self, active):
        """Split rods touched by several passes (Theorem 3) until none is, where the
        copies fit and the split configuration passes the cell test; a rod that cannot
        be split at this scale stays shared (reported in ``RodSet.shared``)."""
        refused = set()
        for _ in range(MAX_DOUBLING_ROUNDS):
            ids, paths = self.solve(active)
            multi = {i: lst for i, lst in self.contacts(ids, paths).items() if len(lst) > 1 and i not in refused}
            if not multi:
                break
            for rod, lst in sorted(multi.items()):
                copies = self.split(rod, lst, paths, active)
                trial = [i for i in active if i != rod] + (copies or [])
                if copies is None or not self.holds(self.solve(trial)[1]):
                    refused.add(rod)
                    continue
                active = trial
                self.doubled.append((self.cells[rod], len(copies)))
                break  # re-solve before the next split: contacts have moved
        return active

    def restore_lone_copies(self, active):
        """A cell left with one copy of a split rod gets its rod back at the cell's
        inscribed centre (its clearance from the trace), where the cell test allows."""
        for i in sorted(active):
            cell = self.cells[i]
            if sum(self.cells[j] == cell for j in active) != 1:
                continue
            home = self.placed[cell - 1]
            if np.allclose(self.centres[i], home):
                continue
            others = [np.asarray(self.centres[j]) for j in active if j != i]
            if any(np.hypot(*(home - q)) < 2 * self.disc_r for q in others):
                continue
            self.centres.append(np.asarray(home))
            self.cells.append(cell)
            self.origins.append(self.origins[i])
            trial = [j for j in active if j != i] + [len(self.centres) - 1]
            ids, paths = self.solve(trial)
            if self.shared_count(ids, paths) <= self.shared_count(*self.solve(active)) and self.holds(paths):
                active = trial
        return active

    def split(self, rod, contacts, paths, active):
        """New rod ids for one copy per pass (Theorem 3), or None when they do not fit.

        A copy must stay inside its cell, at least ``COPY_TRACE_GAP`` disc radii from
        the traced string (so the trace still fixes which side of it each pass goes:
        the taut solve is homotopy relative to the rod centres), and clear of every
        other rod's disc. (The loose layout must then place such a copy clear of the
        channel itself: a plain scaling of the tight layout does not.)
        """
        import shapely

        mids = []
        for k, c in contacts:
            arc = paths[k].pieces[c.piece]
            if abs(arc.sweep) >= 2 * math.pi:
                return None  # one pass wraps the whole rod: it cannot be shared out
            mids.append(arc.start_angle + arc.sweep / 2.0)
        need = 2 * self.disc_r + self.clearance
        d = need / 2.0
        for a in range(len(mids)):
            for b in range(a + 1, len(mids)):
                delta = abs(math.remainder(mids[a] - mids[b], 2 * math.pi))
                if delta < 1e-3:
                    return None
                d = max(d, need / (2 * math.sin(delta / 2)))
        base = np.asarray(self.centres[rod])
        new = [base + d * np.array([math.cos(m), math.sin(m)]) for m in mids]
        cell = shapely.Polygon(self.cell_polygon(self.cells[rod]))
        others = [np.asarray(self.centres[i]) for i in active if i != rod]
        for p in new:
            if not cell.contains(shapely.Point(p)):
                return None
            if any(np.hypot(*(p - q)) < 2 * self.disc_r for q in others):
                return None
            if min(polyline_distance(s, p) for s in self.strands) < COPY_TRACE_GAP * self.disc_r:
                return None
        copies = []
        for p in new:
            self.centres.append(p)
            self.cells.append(self.cells[rod])
            self.origins.append(self.origins[rod])
            copies.append(len(self.centres) - 1)
        return copies

    def cell_polygon(self, index):
        cell = self.diagram.cells[index - 1]
        return (np.asarray(cell.boundary) - self.centre) * self.scale + self.centre

    def keep_only(self, ids):
        """Renumber so the final rods are 0..n-1 in a stable order."""
        order = sorted(ids, key=lambda i: (self.cells[i], i))
        self.centres = [self.centres[i] for i in order]
        self.cells = [self.cells[i] for i in order]
        self.origins = [self.origins[i] for i in order]
        self._memo.clear()


def _stationary_rods(design, diagram, knot) -> set:
    """Rods whose contact lies wholly between the two visits of a length constraint (a
    bow's rods, not the ones it only brushes at its base), and rods in the
    cells around crossings the file names stationary."""
    ids, paths = design._final
    _, check = design.certified(paths)
    out = set()
    contacts = design.contacts(ids, paths)
    atomic = [u for u in diagram.units if u.atomic]
    for con in knot.constraints:
        if isinstance(con, LengthConstraint):
            if len(atomic) > 1 and not _inside_one_unit(diagram, atomic, con):
                continue  # a spacing between knot units: the layout moves whole units for it
            k, s0, s1 = _stretch(diagram, check, con)
            for rod, lst in contacts.items():
                if any(kk == k and c.s_start >= s0 and c.s_end <= s1 for kk, c in lst):  # wholly inside
                    out.add(rod)
        elif isinstance(con, StationaryConstraint):
            cells = {c.index for c in diagram.cells if set(c.crossings) & set(con.labels)}
            out.update(i for i in ids if design.cells[i] in cells)
    return out


def _inside_one_unit(diagram, atomic, con) -> bool:
    for u in atomic:
        visits = diagram.strands[u.strand].visits[u.first:u.last + 1]
        if con.from_visit in visits and con.to_visit in visits:
            return True
    return False


def _stretch(diagram, check, con):
    for k, strand in enumerate(diagram.strands):
        if con.from_visit in strand.visits and con.to_visit in strand.visits:
            s = [check.visit_s[k][strand.visits.index(v)] for v in (con.from_visit, con.to_visit)]
            return k, min(s), max(s)
    raise KnotError(f"constraint {con.from_visit} → {con.to_visit} joins two different strands",
                    where=f"constraints[{con.index}]", fix="a length along the string needs both visits on one strand")
