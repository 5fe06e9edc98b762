"""Holes for bought parts: one rule for every rod, dowel, bolt, shaft, bearing and screw hole.

An FDM printer makes small round holes undersize: the outline of a hole is a polygon the
slicer shrinks by the squeeze of its perimeter lines, by 0.1–0.3 mm in diameter on common
printers, whatever the hole's size. So every hole that takes a bought part is cut at

    diameter = nominal + fit allowance + ``printer.hole_compensation_mm``

where the fit allowance is 0 for a press fit (rods in carriages and plates, crank pins in
their discs), ``2 × tolerance.clearance_mm`` for a rod or guide that slides through (the
arrangement's rod holes: clearance all round), ``tolerance.clearance_mm`` for a pin that
turns in its coupler, and a clearance hole's own allowance for bolts (3.4 mm for M3).
The hole is a polygon circumscribing that circle (:func:`pipeline.geom.solid.circle`), so
its flats, not its corners, lie on the diameter. The fit-test coupon
(:mod:`pipeline.coupon`) tries the same rule at stepped clearances, so a user can set
``tolerance.clearance_mm`` and ``printer.hole_compensation_mm`` from one small print.
All lengths in mm.
"""

from __future__ import annotations


def compensation(printer) -> float:
    """``printer.hole_compensation_mm`` (mm); 0 with no printer (a drawing, a test's part)."""
    if printer is None:
        return 0.0
    return float(printer["hole_compensation_mm"])


def hole_radius(nominal_d_mm: float, allowance_mm: float, printer) -> float:
    """Radius (mm) to cut a hole for a bought part of diameter ``nominal_d_mm`` with fit
    ``allowance_mm`` (diametral) on ``printer`` (module docstring)."""
    return (float(nominal_d_mm) + float(allowance_mm) + compensation(printer)) / 2.0
