"""Kelvin model: mass m on a spring k parallel to a damper c (Pawlus et al., section 2).

EOM in the crush coordinate: m ẍ + c ẋ + k x = 0, x(0) = 0, ẋ(0) = v0. The barrier cannot pull: once the contact
force k x + c ẋ returns to zero (separation, t_f) the vehicle flies free (ẍ = 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError, require_positive
from crashdash.models.response import Response


def kelvin_natural_frequency(*, k_n_per_m: float, mass_kg: float) -> float:
    """Undamped natural circular frequency ω = √(k/m) [rad/s].

    Parameters
    ----------
    k_n_per_m : spring stiffness [N/m], > 0
    mass_kg : vehicle mass [kg], > 0
    """
    require_positive(k_n_per_m=k_n_per_m, mass_kg=mass_kg)
    return math.sqrt(k_n_per_m / mass_kg)


def kelvin_damping_ratio(*, k_n_per_m: float, c_ns_per_m: float, mass_kg: float) -> float:
    """Damping ratio ζ = c / (2 m ω) of the Kelvin model [-].

    Parameters
    ----------
    k_n_per_m : spring stiffness [N/m], > 0
    c_ns_per_m : damping coefficient [N·s/m], ≥ 0
    mass_kg : vehicle mass [kg], > 0
    """
    omega = kelvin_natural_frequency(k_n_per_m=k_n_per_m, mass_kg=mass_kg)
    if not math.isfinite(c_ns_per_m) or c_ns_per_m < 0:
        raise CrashDataError(f"c_ns_per_m must be a finite number >= 0, got {c_ns_per_m!r}.")
    return c_ns_per_m / (2.0 * mass_kg * omega)


def kelvin_parameters(*, zeta: float, f_hz: float, mass_kg: float) -> tuple[float, float]:
    """Spring and damper (k, c) from damping ratio and natural frequency: k = 4π²f²m, c = 4πfζm.

    Parameters
    ----------
    zeta : damping ratio [-], ≥ 0
    f_hz : undamped natural frequency [Hz], > 0
    mass_kg : vehicle mass [kg], > 0

    Returns
    -------
    (k_n_per_m, c_ns_per_m) : stiffness [N/m] and damping [N·s/m]
    """
    require_positive(f_hz=f_hz, mass_kg=mass_kg)
    if not math.isfinite(zeta) or zeta < 0:
        raise CrashDataError(f"zeta must be a finite number >= 0, got {zeta!r}.")
    return 4.0 * math.pi**2 * f_hz**2 * mass_kg, 4.0 * math.pi * f_hz * zeta * mass_kg


def kelvin_separation_time(*, zeta: float, omega_rad_s: float) -> float:
    """Separation time t_f [s]: when the contact force k x + c ẋ (i.e. ẍ) first returns to zero.

    Underdamped: t_f = arccos(2ζ² − 1) / (ω√(1−ζ²)) (paper eq. 8; ζ = 0 gives 2 t_m). Critically damped:
    t_f = 2/ω. Overdamped (roots s1 > s2 of s² + 2ζωs + ω²): t_f = 2 ln(s2/s1) / (s1 − s2).

    Parameters
    ----------
    zeta : damping ratio [-], ≥ 0
    omega_rad_s : undamped natural circular frequency [rad/s], > 0
    """
    require_positive(omega_rad_s=omega_rad_s)
    if zeta < 1.0:
        return math.acos(2.0 * zeta**2 - 1.0) / (omega_rad_s * math.sqrt(1.0 - zeta**2))
    if zeta == 1.0:
        return 2.0 / omega_rad_s
    root = math.sqrt(zeta**2 - 1.0)
    s1, s2 = omega_rad_s * (-zeta + root), omega_rad_s * (-zeta - root)
    return 2.0 * math.log(s2 / s1) / (s1 - s2)


def _kelvin_free_response(t: NDArray[np.float64], v0: float, zeta: float, omega: float):
    """x, ẋ, ẍ of m ẍ + c ẋ + k x = 0 with x(0)=0, ẋ(0)=v0, without the separation condition."""
    if zeta < 1.0:
        wd = omega * math.sqrt(1.0 - zeta**2)
        r = math.sqrt(1.0 - zeta**2)
        e = np.exp(-zeta * omega * t)
        s, c = np.sin(wd * t), np.cos(wd * t)
        x = v0 * e * s / wd
        v = v0 * e * (c - zeta / r * s)
        a = v0 * omega * e * (-2.0 * zeta * c + (2.0 * zeta**2 - 1.0) / r * s)
    elif zeta == 1.0:
        e = np.exp(-omega * t)
        x = v0 * t * e
        v = v0 * e * (1.0 - omega * t)
        a = v0 * omega * e * (omega * t - 2.0)
    else:
        root = math.sqrt(zeta**2 - 1.0)
        s1, s2 = omega * (-zeta + root), omega * (-zeta - root)
        amp = v0 / (s1 - s2)
        e1, e2 = np.exp(s1 * t), np.exp(s2 * t)
        x = amp * (e1 - e2)
        v = amp * (s1 * e1 - s2 * e2)
        a = amp * (s1**2 * e1 - s2**2 * e2)
    return x, v, a


def kelvin_response(
    t_s: ArrayLike, *, v0_mps: float, k_n_per_m: float, c_ns_per_m: float, mass_kg: float
) -> Response:
    """Crush, velocity and acceleration of a Kelvin (spring ∥ damper) impact, closed form.

    Parameters
    ----------
    t_s : time since contact [s]; negative times give the pre-contact state (x = v0·t, ẋ = v0, ẍ = 0)
    v0_mps : impact speed [m/s], > 0
    k_n_per_m : spring stiffness [N/m], > 0
    c_ns_per_m : damping coefficient [N·s/m], ≥ 0
    mass_kg : vehicle mass [kg], > 0

    Returns
    -------
    Response
        x, ẋ, ẍ in the crush coordinate; ẍ < 0 while decelerating (SAE sign of the vehicle acceleration).

    Notes
    -----
    Pawlus et al., eqs. (2)–(4) for 0 ≤ ζ < 1; the critically damped and overdamped cases are the standard solutions
    of the same EOM. After separation t_f (eq. 8) the vehicle flies free at its rebound velocity (the barrier cannot
    pull).
    """
    require_positive(v0_mps=v0_mps)
    zeta = kelvin_damping_ratio(k_n_per_m=k_n_per_m, c_ns_per_m=c_ns_per_m, mass_kg=mass_kg)
    omega = math.sqrt(k_n_per_m / mass_kg)
    t = np.asarray(t_s, dtype=np.float64)
    t_f = kelvin_separation_time(zeta=zeta, omega_rad_s=omega)
    tc = np.clip(t, 0.0, t_f)
    x, v, a = _kelvin_free_response(tc, v0_mps, zeta, omega)
    before, after = t < 0.0, t > t_f
    x = np.where(before, v0_mps * t, x)
    v = np.where(before, v0_mps, v)
    a = np.where(before | after, 0.0, a)
    x = np.where(after, x + v * (t - t_f), x)
    return Response(t_s=t, crush_m=x, velocity_mps=v, accel_mps2=a, separation_time_s=t_f)
