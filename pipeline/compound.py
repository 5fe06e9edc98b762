"""Compound knots: the units a knot is made of, as the stages that scale, pin and order
them need (thesis §6.1 units, §4.4 the Ruyi knot)."""

from __future__ import annotations


def host_labels(diagram) -> set:
    """Labels of the crossings of a compound knot that lie in no atomic unit: the *host*,
    the unit the atomic ones are set into (the Ruyi's unit 4, whose bows hold units 1–3);
    empty for a knot with fewer than two atomic units or one made of its units alone (a
    chain, the sounding line)."""
    atomic = [u for u in diagram.units if u.atomic]
    if len(atomic) < 2:
        return set()
    inner = set().union(*(set(u.labels) for u in atomic))
    return {c.label for c in diagram.crossings} - inner
