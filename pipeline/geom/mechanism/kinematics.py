"""Closed-form kinematics of the drive's mechanisms (thesis §4.3.4), in mm and degrees.

Every moving slider runs on a straight track from its tight position ``T`` outward
along the unit vector ``u`` to its loose position ``T + S·u`` (``S`` the stroke): its
place is one number, ``s`` (mm from tight). The one motor turns the input through
``θ`` ∈ [0, Θ] degrees; ``s(θ)`` runs from ``S`` down to 0.

**Crank–slider.** A crank of radius ``r`` on the shaft at ``O`` carries a pin
``C(ψ) = O + r(cos ψ, sin ψ)``; a coupler of length ``l`` joins it to the slider's
pin ``X = T + s·u``. From ``|X − C| = l``::

    s = −b + √(b² − c),   b = u·(T − C),   c = |T − C|² − l²

(the root that is 0 at the dead centre and grows from it). The slider ends at the
*folded* dead centre, where crank and coupler lie on one line with the pin at
``l − r`` from ``O``: there ``ds/dψ = 0``, so the end position does not depend on how
exactly the motor stops, and a small overrun ``δ`` (rad) moves it back by only about
``r·δ²·(1 − r/l)/2`` (second order; ``(1 + r/l)`` at the extended dead centre;
:func:`overrun_mm`). Past it the slider reverses:
a crank–slider cannot dwell, so it serves one tightening group.

**Cam.** A plate turning with the input carries a slot; the slider's pin rides in it.
The slot is the pin's path seen from the plate, ``R(−θ)·(X(θ) − O)``; its profile
``s(θ) = S·(1 − f(θ/Θᵢ))`` for θ < Θᵢ, then 0 (a dwell: the slider holds still
while later groups finish). ``f`` is cycloidal motion, ``f(x) = x − sin(2πx)/2π``,
whose velocity is zero at both ends, so the slot runs smoothly into its dwell arc.

**Pressure angle.** The angle between the force the driver can apply to the pin and
the track: for the crank–slider the coupler's direction, for the cam the slot's
normal. Beyond about 50° friction in the track locks the slider (DESIGN §5).
"""

from __future__ import annotations

import math

import numpy as np


def crank_pin(shaft, r: float, psi_rad):
    """Crank pin positions (…, 2) for crank angles ``psi_rad``."""
    psi = np.asarray(psi_rad, dtype=np.float64)
    return np.stack([shaft[0] + r * np.cos(psi), shaft[1] + r * np.sin(psi)], axis=-1)


def slider_s(tight, u, pin, l: float):
    """Slider offsets ``s`` (mm from tight) for crank pins ``pin`` (…, 2), coupler ``l``;
    NaN where the coupler cannot reach the track."""
    d = np.asarray(tight, dtype=np.float64) - np.asarray(pin, dtype=np.float64)
    b = d[..., 0] * u[0] + d[..., 1] * u[1]
    c = d[..., 0] ** 2 + d[..., 1] ** 2 - l * l
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        return np.where(disc >= 0.0, -b + np.sqrt(np.maximum(disc, 0.0)), np.nan)


def dead_centre_angle(shaft, tight) -> float:
    """Crank angle (rad) of the folded dead centre: the crank points from the slider's
    tight pin through the shaft and beyond."""
    return math.atan2(shaft[1] - tight[1], shaft[0] - tight[0])


def overrun_mm(r: float, l: float, overrun_deg: float, folded: bool = True) -> float:
    """How far a crank–slider at its dead centre moves back when the crank overruns by
    ``overrun_deg`` (in-line case, second order): r·δ²·(1 ∓ r/l)/2, minus at the folded
    dead centre (the drive's end), plus at the extended one."""
    d = math.radians(overrun_deg)
    return r * d * d * (1.0 - r / l if folded else 1.0 + r / l) / 2.0


def cycloidal(x):
    """Cycloidal motion f(x) = x − sin(2πx)/(2π) on [0, 1], clipped outside: 0 → 0, 1 → 1,
    zero velocity at both ends."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    return x - np.sin(2.0 * math.pi * x) / (2.0 * math.pi)


def cam_s(stroke: float, finish_deg: float, theta_deg):
    """Cam profile: s(θ) = S·(1 − f(θ/Θᵢ)), 0 from Θᵢ on (the dwell)."""
    return stroke * (1.0 - cycloidal(np.asarray(theta_deg, dtype=np.float64) / finish_deg))


RAMP = 0.25  # share of a ramped window spent speeding up (and as much slowing down)


def ramped(x, beta: float = RAMP):
    """Modified constant velocity on [0, 1], clipped outside: cosine ramps over ``beta``
    at each end, a constant speed ``1/(1 − beta)`` between; 0 → 0, 1 → 1, zero velocity
    at both ends, its peak speed ``1/(1 − beta)`` times the mean (cycloidal: 2×)."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    v = 1.0 / (1.0 - beta)

    def ramp(y):  # distance covered in the first ramp, y ∈ [0, beta]
        return v * (y / 2.0 - beta / (2.0 * math.pi) * np.sin(math.pi * y / beta))

    return np.where(x < beta, ramp(np.minimum(x, beta)),
                    np.where(x > 1.0 - beta, 1.0 - ramp(np.minimum(1.0 - x, beta)), v * (beta / 2.0 + x - beta)))


def ramped_s(stroke: float, finish_deg: float, theta_deg):
    """A sliding cam's profile: s(θ) = S·(1 − ramped(θ/Θᵢ)), 0 from Θᵢ on (the dwell)."""
    return stroke * (1.0 - ramped(np.asarray(theta_deg, dtype=np.float64) / finish_deg))


def cam_slot_direction(tight, u, shaft, s, ds_dtheta_rad):
    """World-frame tangent (…, 2) of a cam slot where the pin is at ``s`` moving at
    ``ds/dθ`` (mm per rad): the pin's velocity minus the plate's, ω × (X − O), ω = 1."""
    s = np.asarray(s, dtype=np.float64)
    x = np.asarray(tight)[None, :] + s[:, None] * np.asarray(u)[None, :]
    rel = x - np.asarray(shaft)[None, :]
    plate = np.stack([-rel[:, 1], rel[:, 0]], axis=1)  # ẑ × (X − O)
    return np.asarray(ds_dtheta_rad)[:, None] * np.asarray(u)[None, :] - plate


def pressure_angle_deg(force_dir, u):
    """Angle (degrees, 0–90) between a force direction (…, 2) and the track ``u``."""
    f = np.asarray(force_dir, dtype=np.float64)
    n = np.hypot(f[..., 0], f[..., 1])
    cos = np.abs(f[..., 0] * u[0] + f[..., 1] * u[1]) / np.where(n > 0, n, 1.0)
    return np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))


def normal_of(tangent):
    """The left normal (…, 2) of tangent vectors."""
    t = np.asarray(tangent, dtype=np.float64)
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)
