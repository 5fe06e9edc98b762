"""The fixture candidates of a knot, in the order a build tries them: a root artifact.

DESIGN §2 ``auto``; thesis §4.1 (four pieces), §4.3.1 (six pieces around rods), §4.4
(the spool plan when no fixture fits). A candidate is an arrangement × drive pair:

* the arrangement: a variant (``four-piece``, ``six-piece`` or ``spool``) and its
  channel (mm; 0 for the spool plan): the default channel, then a smaller one down to
  max(``MIN_CHANNEL_MM``, string diameter + ``SLIDER_MARGIN_MM``), then, for
  ``fixture.arrangement: auto`` only, the spool plan;
* the drive: the mechanisms the drive stage tries on it, in order (``fixture.drive``:
  ``auto`` is passive sliders, then the one-motor linkage, then the cam plate;
  ``fixture.tightening: tilted`` is the tilted rods).

The runner hands the list to the stages as the root ``candidates`` (with ``rejected``:
the candidates a later stage returned a :class:`~pipeline.artifacts.Rejected` for).
The layout plans the first candidate that is not turned down and fits the bed; the
drive tries its candidate's mechanisms. Plain Python, no numpy: the runner builds it
for every build, a cached one too.
"""

from __future__ import annotations

from dataclasses import dataclass

MIN_CHANNEL_MM = 4.0  # the thesis' Carrick fixture (it filled 81 % of the time)
SLIDER_MARGIN_MM = 1.0  # the leading slider must be this much wider than the string
AUTO_DRIVES = ("passive", "linkage", "cam")  # cheapest first: no motor, one crank, a cam plate


@dataclass(frozen=True)
class Candidate:
    """One fixture candidate (module docstring).

    Attributes
    ----------
    variant : str
        ``four-piece``, ``six-piece`` or ``spool``.
    channel_mm : float
        The arrangement channel's size (mm); 0.0 for the spool plan.
    drives : tuple of str
        The drive mechanisms to try, in order: ``passive``, ``linkage``, ``cam``,
        ``tilted``.
    """

    variant: str
    channel_mm: float
    drives: tuple

    @property
    def arrangement(self) -> tuple:
        """``(variant, channel_mm)``: what a rejection and the layout's table name."""
        return (self.variant, self.channel_mm)


def variant_of(fixture) -> str:
    """The fixture variant planned for ``fixture.arrangement`` (``auto``: four pieces when
    the ends are pulled, ``tightening: none``; six pieces, closed around rods, otherwise)."""
    arrangement = fixture.arrangement
    if arrangement in ("four-piece", "six-piece", "spool"):
        return arrangement
    return "four-piece" if fixture.tightening == "none" else "six-piece"


def drives_of(fixture) -> tuple:
    """The drive mechanisms to try for ``fixture`` (``drive``, ``tightening``), in order."""
    if fixture.tightening == "tilted":
        return ("tilted",)
    return AUTO_DRIVES if fixture.drive == "auto" else (fixture.drive,)


def candidates(fixture, material) -> tuple:
    """Every :class:`Candidate` of ``fixture`` (``arrangement``, ``channel_mm``, ``drive``,
    ``tightening``) for ``material.string_diameter_mm``, in the order a build tries them."""
    drives = drives_of(fixture)
    if fixture.arrangement == "spool":
        return (Candidate("spool", 0.0, drives),)
    pieces = variant_of(fixture)
    default = float(fixture.channel_mm)
    smallest = max(MIN_CHANNEL_MM, float(material.string_diameter_mm) + SLIDER_MARGIN_MM)
    out = [Candidate(pieces, default, drives)]
    if smallest < default - 1e-9:
        out.append(Candidate(pieces, smallest, drives))
    if fixture.arrangement not in ("four-piece", "six-piece"):  # an explicit variant keeps to its own
        out.append(Candidate("spool", 0.0, drives))
    return tuple(out)
