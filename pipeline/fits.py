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

The sizes of the printed joints and fittings that more than one stage reads live here
too, so that no stage imports another's: the rod holes' polygon (``ROD_HOLE_SEGMENTS``),
the tile joints' dovetail (``TAB``) and the alignment rib (``RIB``), which the arrangement
cuts and the coupon tries; and the air manifold plate (``PLATE``), which the arrangement
builds and the sheet's bill of materials sizes the clamp bolts through.
All lengths in mm.
"""

from __future__ import annotations

# Rod holes are spaced from the rod circle (the layout plans with rod + clearance), so their
# polygon is fine: a 128-gon reaches 0.03 % past its circle, 1 µm on a 3.3 mm hole.
ROD_HOLE_SEGMENTS = 128
TAB = (6.0, 9.0, 5.0)  # dovetail of the tile joints: root width, tip width, depth (mm)
RIB = (3.0, 12.0, 1.5)  # width (x), length (y), height (z) of an alignment rib, mm
# the air manifold plate (pipeline.arrangement.air): thickness, the grooves on its face
# that meets the block, and the socket for a 4 mm air tube (mm)
PLATE = {"thickness": 6.0, "groove_w": 3.0, "groove_d": 3.0, "socket_d": 4.1, "socket_len": 10.0}


def compensation(printer) -> float:
    """``printer.hole_compensation_mm`` (mm); 0 with no printer (a drawing, a test's part)."""
    if printer is None:
        return 0.0
    return float(printer.hole_compensation_mm)


def hole_radius(nominal_d_mm: float, allowance_mm: float, printer) -> float:
    """Radius (mm) to cut a hole for a bought part of diameter ``nominal_d_mm`` with fit
    ``allowance_mm`` (diametral) on ``printer`` (module docstring)."""
    return (float(nominal_d_mm) + float(allowance_mm) + compensation(printer)) / 2.0
