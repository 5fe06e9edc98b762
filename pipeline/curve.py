"""Stage ``curve``: the taut string among the rods, with its certificates (thesis §4.2).

The solver itself is :func:`pipeline.geom.taut.taut_path` (exact tangent segments
and arcs, the shortest curve of the input's homotopy class among the rod discs);
:func:`pipeline.geom.taut.strings.taut_strings` applies it to every strand and is what
the ``rods``, ``layout`` and ``drive`` stages call. This stage computes the final curves from the rod set on
its own — it does not trust the rods stage's copy — and certifies them: the
signed Gauss code is the input's (:mod:`pipeline.geom.taut.certify`), every contact
wraps a positive angle, every curve is no longer than the one it came from.
"""

from __future__ import annotations

import math

from pipeline.artifacts import Curve, RodContact, TautCrossing
from pipeline.errors import KnotError
from pipeline.geom.polyline import polyline_length
from pipeline.geom.taut.strings import taut_strings
from pipeline.geom.taut.certify import cell_test


def curve(rods, diagram, material) -> Curve:
    """The certified taut string among the final rods.

    Parameters
    ----------
    rods : RodSet
    diagram : Diagram
    material : Material (pipeline.params)
        ``string_diameter_mm`` (a cell smaller than d² has collapsed).

    Returns
    -------
    Curve

    Raises
    ------
    KnotError
        When the taut string does not keep the knot (a rods-stage bug or an
        unworkable drawing).
    """
    centres = [rod.centre for rod in rods.rods]
    paths = taut_strings(rods.strands, centres, rods.disc_radius_mm)
    found = cell_test(diagram, material.string_diameter_mm)(paths)
    if found is None:
        raise KnotError("the taut string among the rods does not keep the knot's crossings and cells",
                        where="strands", fix="trace the knot with rounder cells, or report this drawing as a bug")
    curves, check = found
    contacts = []
    for k, path in enumerate(paths):
        for c in path.contacts:
            contacts.append(RodContact(rod=rods.rods[c.disc].id, strand=k, pass_index=c.pass_index, side=c.side,
                                       wrap_deg=math.degrees(c.wrap), s_start_mm=c.s_start, s_end_mm=c.s_end))
    hand = {c.label: c.handedness for c in diagram.crossings}  # the taut curve's, by the certificate
    crossings = tuple(TautCrossing(label, tuple(map(float, check.positions[label])), hand[label])
                      for label in sorted(check.positions))
    return Curve(paths=tuple(paths), rope_length_mm=tuple(p.length for p in paths),
                 input_length_mm=tuple(polyline_length(s) for s in rods.strands), contacts=tuple(contacts),
                 crossings=crossings, code_preserved=True)
