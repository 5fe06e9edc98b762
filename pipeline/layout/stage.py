"""Stage ``layout``: where every rod stands when the string is arranged (loose) and
when it is tight, the tracks between, and the checked tightening motion.

Thesis §4.2.1 (Fig 4.14), §4.2.2, §4.3.3 (ReduceRopeLength), §4.4; DESIGN §2 "Loose
and tight". The steps interact, so they run in one loop here; each has its module:

1. **Tight** (:mod:`pipeline.layout.tight`). By default the traced geometry at the rods stage's scale (the knot as
   photographed, scaled up just enough that every rod fits); with
   ``fixture.tight: reduce``, ReduceRopeLength: each moving rod slides along the line
   to its unit's centre and stops k·d + rod radius + clearance from it (k = crossings
   of that line with the drawing), backed off (bisection) until the taut string keeps
   the knot. Then the distance constraints (:mod:`pipeline.layout.constraints`).
2. **Loose** (:mod:`pipeline.layout.loose`). The tight layout scaled about one centre per
   atomic knot unit by the smallest λ ≥ 1 at which every rod stands in its cell with
   clearance and strand pieces that do not cross are a channel plus a wall apart.
   Stationary rods stand in both configurations, so they are not scaled.
3. **Occlusion removal** (:mod:`pipeline.geom.occlusion`): every vertical element
   needs its own interval on one axis; the loose layout is stretched along the axis
   when the elements do not fit. Stretching moves the loose layout only.
4. **Tracks** (:mod:`pipeline.layout.finish`): one straight slot per moving rod, loose → tight, crossing no other and
   clear of every other rod; slider carriages that would touch at the tight end back
   off along their track (bisection), the rope length given up reported.
5. **Motion** (:mod:`pipeline.layout.motion`): every sampled step keeps the signed Gauss
   code and never lengthens the rope; groups, pull schedule, tension.
"""

from __future__ import annotations

from dataclasses import replace

from pipeline.artifacts import Layout
from pipeline.compound import host_labels
from pipeline.errors import KnotError
from pipeline.layout.constraints import NORMAL_MOVE, NORMAL_MOVE_THEN_FREE
from pipeline.layout.finish import Setting, finish
from pipeline.layout.loose import LooseSetup
from pipeline.layout.units import centred_on_rods, rod_units, unit_scalings
from pipeline.layout.tight import WorkingFrame, certifier, tight_layout


def layout(diagram, rods, knot, material, fixture, tolerance, printer, candidates, rejected=()) -> Layout:
    """Loose and tight configurations, tracks, order, pull schedule (module docstring).

    Parameters
    ----------
    diagram : Diagram
    rods : RodSet
    knot : KnotSpec
        Its length constraints.
    material, fixture, printer : Material, Fixture, Printer (pipeline.params)
    tolerance : Tolerance
    candidates : tuple of Candidate
        The fixture candidates in the order they are tried (:mod:`pipeline.candidates`).
    rejected : tuple of (variant, channel mm, reason)
        Candidates a later stage (arrangement, verify) returned a
        :class:`~pipeline.artifacts.Rejected` for: skipped here, their reason recorded.

    Returns
    -------
    Layout

    Raises
    ------
    KnotError
        An unreachable constraint, or no loose layout within the print bed.
    """
    string_d = material.string_diameter_mm
    wall, clearance = tolerance.min_wall_mm, tolerance.clearance_mm
    frame = WorkingFrame(rods)
    certify = certifier(diagram, rods, string_d)
    tight = tight_layout(diagram, rods, knot, fixture, frame, certify, string_d, clearance)  # 1.
    if host_labels(diagram):
        # A compound knot with a host (the Ruyi): the rods that met a unit's lengths do not
        # stand still, since the whole knot scales about one centre (pipeline.layout.loose)
        # and carrying them back that far crushes the string between them (3334 sample pairs
        # 0.2 mm apart at λ 5.84); the units tighten in turn instead, the deepest first
        # (thesis §4.4: contact pairs farther from the open ends first), and a unit's rods,
        # once tight, hold its lengths.
        tight = replace(tight, stationary=set(), constraints=[
            c[:5] + (NORMAL_MOVE_THEN_FREE if c[5] == NORMAL_MOVE else c[5],) for c in tight.constraints])

    # 2. loose, 3. occlusion removal: each arrangement candidate in turn
    units = unit_scalings(diagram, rods, frame, tight.strands)
    rod_unit = rod_units(diagram, rods, units)
    units = centred_on_rods(units, rod_unit, tight.rods)
    passive = fixture.tightening == "none"  # pulling the ends tightens it: no rods, no drive
    carriage = 0.0 if passive else float(fixture.slider_carriage_mm) + clearance
    setup = LooseSetup(diagram, rods, frame, units, rod_unit, tight.rods, tight.stationary, tight.strands, carriage,
                       certify, wall, clearance, string_d, printer, fixture)
    chosen, table, laid = _lay(setup, candidates, rejected)

    # Nothing may fit one plate: then the most compact layout is kept and said so; tiling
    # the parts or one module per knot unit is the arrangement stage's call (DESIGN §5, §2).
    # A candidate whose tracks or motion fail gives way to the next (4. tracks, 5. motion).
    setting = Setting(diagram, rods, material, fixture, tolerance, certify, tight, units, rod_unit, passive)
    order = [chosen] if chosen is not None else sorted(laid, key=lambda r: r.area_mm2)
    for n, chosen in enumerate(order):
        try:
            return finish(setting, chosen, dict(tight.rods), list(tight.strands), table)
        except KnotError as exc:
            if n == len(order) - 1:
                raise
            table = [c if (c[0], c[1]) != (chosen.variant, chosen.channel) else
                     (c[0], c[1], c[2], False, f"{c[4]}; its tracks or motion fail: {exc.what}")
                     for c in table]


def _lay(setup, candidates, rejected):
    """The loose layout of each candidate's arrangement, in the candidates' order, until
    one fits the bed: (the first that fits or None, every candidate's
    ``(variant, channel mm, block mm or None, fits or None, note)``, the laid ones)."""
    chosen, table, laid = None, [], []
    turned_down = {(v, float(c)): why for v, c, why in rejected}
    for variant, chan in (c.arrangement for c in candidates):
        if (variant, float(chan)) in turned_down:
            table.append((variant, chan, None, False, turned_down[(variant, float(chan))]))
            continue
        if chosen is not None:
            table.append((variant, chan, None, None, "not needed: an earlier candidate fits"))
            continue
        try:
            result = setup.loose_for(variant, chan)
        except KnotError as exc:
            table.append((variant, chan, None, False, exc.what))
            continue
        table.append((variant, chan, result.block_mm, result.fits, result.note))
        laid.append(result)
        if result.fits:
            chosen = result
    if chosen is None and not laid:
        raise KnotError("no arrangement variant works for this knot: " + "; ".join(
            f"{v} {c:g} mm: {note}" for v, c, _, _, note in table), where="fixture.arrangement",
            fix="use thinner rods, a smaller channel_mm, or trace the knot with rounder cells")
    return chosen, table, laid
