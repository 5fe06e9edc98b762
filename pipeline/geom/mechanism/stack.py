"""The drive's sizes and heights (mm), from the fixture's and tolerance's parameters:
what every part of a mechanism is measured with (:mod:`pipeline.geom.mechanism.check`,
:mod:`pipeline.drive.parts`)."""

from __future__ import annotations

from dataclasses import dataclass

from pipeline import fits

ARM_MM = 30.0  # a linkage slider's arm under the plate: rod to coupler pin, outward along the track


@dataclass(frozen=True)
class Stack:
    """Sizes and heights of the drive's parts (mm); z = 0 is the base plate's top.

    Layers count down from 0 under the collars; a coupler (or the cam plate) in layer k
    occupies [top(k) − link, top(k)].
    """

    rod_r: float
    carriage_r: float
    carriage_h: float
    plate_t: float
    collar_h: float
    link_t: float
    link_w: float
    pin_r: float
    arm_mm: float
    gap: float
    disc_t: float
    clearance: float
    wall: float
    hole_comp: float = 0.0  # printer.hole_compensation_mm: added to every bought part's hole (pipeline.fits)

    @property
    def pitch(self) -> float:
        return self.link_t + self.gap

    def layer_top(self, k: int) -> float:
        return -self.plate_t - self.collar_h - self.gap - k * self.pitch

    def disc_top(self, layers: int) -> float:
        return self.layer_top(max(layers, 1) - 1) - self.link_t - self.gap

    # A stacked linkage (one slider per shaft) gives each slider a level of its own: its
    # coupler on top, its crank disc under it; the shafts of higher levels pass down
    # through the lower ones and the arm pins of lower levels pass through the higher.
    @property
    def level_pitch(self) -> float:
        return self.link_t + self.disc_t + 2 * self.gap

    def level_top(self, k: int) -> float:
        return -self.plate_t - self.collar_h - self.gap - k * self.level_pitch

    def level_disc_top(self, k: int) -> float:
        return self.level_top(k) - self.link_t - self.gap


def stack_of(fixture, tolerance, printer=None) -> Stack:
    rod_d = float(fixture.rod_diameter_mm)
    return Stack(rod_r=rod_d / 2, carriage_r=float(fixture.slider_carriage_mm) / 2,
                 carriage_h=float(fixture.slider_height_mm), plate_t=float(fixture.base_thickness_mm),
                 collar_h=4.0, link_t=5.0, link_w=rod_d + 4 * tolerance.min_wall_mm + 2 * tolerance.clearance_mm,
                 pin_r=float(fixture.crank_pin_diameter_mm) / 2, arm_mm=ARM_MM, gap=1.0, disc_t=6.0,
                 clearance=tolerance.clearance_mm, wall=tolerance.min_wall_mm, hole_comp=fits.compensation(printer))
