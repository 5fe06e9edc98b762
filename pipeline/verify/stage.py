"""Stage ``verify``: the checks of DESIGN §5 on the arrangement fixture; nothing is
written unless they pass.

Every check works from the artifact's output data — the parts as meshes in print
pose with their ``assembly_transform``, the string path, the rods, the declared voids
and the removal moves — so it certifies what is written, not how it was made:

* **printable** (:mod:`pipeline.verify.printable`) — each part's mesh (the fit-test
  coupon's too) is closed and consistently oriented, one connected volume, positive
  volume, resting flat and inside the print bed; no two triangles intersect; walls
  between opposing faces are at least the minimum, measured exactly;
* **assembled** (:mod:`pipeline.verify.assembled`) — pieces do not overlap pairwise;
  block − pieces = declared voids (channel, holes, clearances), and no piece fills a
  declared void;
* **the string's place** (:mod:`pipeline.verify.string_in_place`) — the string (a tube
  of its diameter around the path) and the rods lie in no piece; the path's top view
  has the input's signed Gauss code with every over pass on the top layer; channels on
  one layer keep a channel and a wall apart, rods keep clear of them; the written
  centreline turns no tighter than the bend radius in plan, nor than the leading
  slider's radius in 3D;
* **separation** (:mod:`pipeline.verify.separation`) — removing the pieces in order by
  their moves never makes a piece meet the string, a rod or a piece still in place.

The spool variant has its own checks (:mod:`pipeline.verify.spool`), a drive its
re-check on the bytes (:mod:`pipeline.verify.drive`), and the 3MF plates theirs
(:func:`pipeline.plates.check_plates`).

Speed (issue #11) without changing an answer: a boolean is skipped only where an exact
certificate (:mod:`pipeline.geom.clearance`) shows its result is 0.0 — a piece whose
triangles keep a positive distance from every string or rod hull, with no hull inside
it (winding number) nor it inside a hull, is disjoint from their union; and where an
axis-parallel move's whole sweep (the piece and the prisms its front faces sweep)
overlaps the other piece by far less than ``VOLUME_EPS_MM3``, so does every sample.
Otherwise the boolean runs as before, so every recorded number is the boolean's own.

A failed check of the arrangement makes the stage return a
:class:`~pipeline.artifacts.Rejected` naming it (the runner then has the layout plan the
next candidate, :mod:`pipeline.candidates`); a failed drive, coupon or plate check is a
:class:`~pipeline.errors.KnotError` (no other candidate would do better).
"""

from __future__ import annotations

from pipeline.artifacts import Rejected, Verification
from pipeline.verify.assembled import assembled
from pipeline.verify.measure import Checks, rod_bodies, rounded, string_capsules
from pipeline.verify.printable import coupon_checks, printable_parts
from pipeline.verify.separation import min_axis_gap, separation
from pipeline.verify.spool import verify_spool
from pipeline.verify.string_in_place import string_in_place


def verify(arrangement, export, diagram, material, tolerance, printer, drive=None,
           plates=True) -> Verification | Rejected:
    """Run every check (module docstring) on an arrangement and its encoded parts.

    Parameters
    ----------
    arrangement : Arrangement
        Poses, moves, string path, rods and declared voids.
    export : Encoded
        The STL bytes as they will be written: every mesh check reads them back
        (vertices merged by identical float32 coordinates, as a slicer does).
    diagram : Diagram
    material : Material (pipeline.params)
    tolerance : Tolerance
    printer : Printer (pipeline.params)
    drive : Drive, optional
        Its mechanism and parts (:func:`pipeline.verify.drive.verify_drive`).
    plates : bool
        Also check the 3MF plates (:func:`pipeline.plates.check_plates`).

    Returns
    -------
    Verification, or Rejected
        Every check as (name, value, limit, unit) — the arrangement's, then the
        drive's, the coupon's and the plates' — with the thinnest wall and the least
        gap between vertical elements along x (mm); or the
        :class:`~pipeline.artifacts.Rejected` that names the first check that fails.
    """
    arr = arrangement
    if drive is not None or plates:
        from dataclasses import replace

        from pipeline.plates import check_plates

        rows = ()
        if drive is not None and drive.mechanism != "none":
            from pipeline.verify.drive import verify_drive

            rows = tuple(verify_drive(drive, export, printer, tolerance))
        done = verify(arrangement, export, diagram, material, tolerance, printer, plates=False)
        if isinstance(done, Rejected):
            return done
        rows += tuple(coupon_checks(export, tolerance, printer))
        return replace(done, checks=tuple(done.checks) + rows + tuple(check_plates(export, printer)))
    if arr.variant == "spool":
        return verify_spool(arr, export, diagram, material)

    s = float(material.string_diameter_mm)
    checks = Checks(_stop)
    try:
        placed = printable_parts(arr, export, tolerance.min_wall_mm, printer, checks)
        pieces = assembled(arr, placed, checks)
        capsules, rods = string_capsules(arr, s), rod_bodies(arr)
        string_in_place(arr, pieces, capsules, rods, export, diagram, tolerance, checks)
        separation(arr, pieces, capsules, rods, s, checks)
    except _Failed as exc:  # the first failed check ends the checks of this candidate
        return Rejected("verify", arr.variant, float(arr.channel_mm), f"the {arr.variant} fixture fails verify: {exc}")
    thinnest = min(c[1] for c in checks.rows if c[0].endswith("thinnest wall"))
    return Verification(variant=arr.variant, checks=tuple(checks.rows), min_wall_mm=rounded(thinnest),
                        min_axis_gap_mm=rounded(min_axis_gap(arr)))


class _Failed(Exception):
    """A failed check (its row's text): ends the checks, caught in :func:`verify`."""


def _stop(what):
    raise _Failed(what)
