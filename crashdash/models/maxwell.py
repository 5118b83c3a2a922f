"""Maxwell model: mass m hitting a spring k in series with a damper c (Pawlus et al., section 3).

Zero-mass method (section 3.2): a massless node between spring and damper carries the same force on both,
f = k x_s = c (ẋ − ẋ_s), and m ẍ = −f. Eliminating x_s gives the third-order EOM (eq. 14)

    x''' + (k/c) x'' + (k/m) x' = 0,    x(0) = 0, ẋ(0) = v0, ẍ(0) = 0 (the spring starts unloaded),

so the velocity v = ẋ is a damped oscillator v'' + 2ζω v' + ω² v = 0 with ω = √(k/m), ζ = k/(2cω), v(0) = v0,
v'(0) = 0. Integrating the EOM once from 0 gives the crush in closed form for every regime:

    x(t) = (2ζω v0 − ẍ(t) − 2ζω ẋ(t)) / ω²,    hence x(∞) = 2ζ v0/ω = m v0/c   (the crush asymptote).

Time of maximum crush (ẋ = 0), ζ < 1: ω√(1−ζ²) t_m = π − arctan(√(1−ζ²)/ζ) = π − arccos ζ. As ζ → 1 (the
"transition damping" c = √(km)/2) t_m → ∞; for ζ ≥ 1 ẋ never reaches zero and the crush creeps towards m v0/c.

Separation (derived here): the barrier cannot pull, so contact ends when the force f = k x_s = −m ẍ returns to zero.
For ζ < 1, ẍ = −(v0 ω/√(1−ζ²)) e^(−ζωt) sin(ω√(1−ζ²) t), which is negative on (0, π/ω_d): t_f = π/(ω√(1−ζ²)),
and then ẋ(t_f) = −v0 e^(−ζπ/√(1−ζ²)), so COR = e^(−ζπ/√(1−ζ²)). For ζ ≥ 1 the force stays positive: no separation.
After separation the vehicle flies free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError, require_nonnegative, require_positive
from crashdash.models.base import ClosedFormModel, ModelProperties
from crashdash.models.response import Response, ZetaLike, contact_response, same_kind, zeta_array
from crashdash.serialize import field_values

MAXWELL_TC_OVER_TM_MAX: float = 2.0 / math.pi
"""Largest t_c/t_m of a Maxwell response (ζ → 0: an undamped spring, like Kelvin at ζ = 0) [-]."""


def maxwell_element_rate(velocity_mps: NDArray[np.float64] | float, spring_force_n: NDArray[np.float64] | float,
                         inverse_damping_m_per_ns: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
    """Rate of the spring deflection s of a Maxwell element: ṡ = ẋ − F_s/c [m/s] (the one statement of its law).

    A spring in series with a damper c, joined by a massless node (the zero-mass method of section 3.2): the node
    carries one force, F_s = c (ẋ − ṡ), so the spring deflects at ṡ = ẋ − F_s/c while the element presses on the mass
    with F_s. For a linear spring F_s = k·s this is the Maxwell model above (eq. 14, :func:`maxwell_response`); the
    model lab's ``series_damping`` effect integrates the same law with its spring characteristic F_s(s) and
    c = τ·k.

    Parameters
    ----------
    velocity_mps : crush rate ẋ of the element's end on the mass [m/s]
    spring_force_n : spring force F_s at the current deflection [N]
    inverse_damping_m_per_ns : 1/c of the series damper [m/(N·s)] (0: a rigid damper, the spring alone)
    """
    return velocity_mps - spring_force_n * inverse_damping_m_per_ns


def maxwell_damping_ratio(*, k_n_per_m: float, c_ns_per_m: float, mass_kg: float) -> float:
    """Damping ratio of the Maxwell model ζ = k/(2cω), ω = √(k/m) [-] (large c → small ζ).

    Parameters
    ----------
    k_n_per_m : spring stiffness [N/m], > 0
    c_ns_per_m : damping coefficient [N·s/m], > 0 (``inf`` = rigid damper, a pure spring, ζ = 0)
    mass_kg : vehicle mass [kg], > 0
    """
    require_positive(k_n_per_m=k_n_per_m, mass_kg=mass_kg)
    if not (isinstance(c_ns_per_m, (int, float)) and c_ns_per_m > 0) or math.isnan(c_ns_per_m):
        raise CrashDataError(f"c_ns_per_m must be a number > 0 for a Maxwell model, got {c_ns_per_m!r}.")
    omega = math.sqrt(k_n_per_m / mass_kg)
    return 0.0 if math.isinf(c_ns_per_m) else k_n_per_m / (2.0 * c_ns_per_m * omega)


def maxwell_transition_damping(*, k_n_per_m: float, mass_kg: float) -> float:
    """Transition damping coefficient c = √(k m)/2 [N·s/m]: ζ = 1, where t_m → ∞ (paper section 3).

    Parameters
    ----------
    k_n_per_m : spring stiffness [N/m], > 0
    mass_kg : vehicle mass [kg], > 0
    """
    require_positive(k_n_per_m=k_n_per_m, mass_kg=mass_kg)
    return math.sqrt(k_n_per_m * mass_kg) / 2.0


def maxwell_parameters(*, zeta: float, f_hz: float, mass_kg: float) -> tuple[float, float]:
    """Maxwell spring and damper from ζ and f: k = m(2πf)², c = k/(2ζω) (ζ = 0 gives c = ∞, a pure spring).

    Parameters
    ----------
    zeta : Maxwell damping ratio ζ = k/(2cω) [-], ≥ 0
    f_hz : undamped natural frequency ω/(2π) [Hz], > 0
    mass_kg : vehicle mass [kg], > 0

    Returns
    -------
    (k_n_per_m, c_ns_per_m) : stiffness [N/m] and damping [N·s/m]
    """
    require_positive(f_hz=f_hz, mass_kg=mass_kg)
    require_nonnegative(zeta=zeta)
    omega = 2.0 * math.pi * f_hz
    k = mass_kg * omega**2
    return k, (math.inf if zeta == 0 else k / (2.0 * zeta * omega))


def _tau_m(z: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.full(z.shape, np.inf)
    u = z < 1.0
    r = np.sqrt(1.0 - z[u] ** 2)
    out[u] = (math.pi - np.arccos(z[u])) / r
    return out


def maxwell_tau_m(zeta: ZetaLike) -> ZetaLike:
    """Normalised time of maximum crush ω t_m = (π − arccos ζ)/√(1−ζ²) for ζ < 1, ∞ for ζ ≥ 1 [-].

    Parameters
    ----------
    zeta : damping ratio(s) ζ = k/(2cω) [-], ≥ 0
    """
    z = zeta_array(zeta)
    out = _tau_m(np.atleast_1d(z)).reshape(z.shape)
    return same_kind(out, zeta)


def maxwell_centroid_ratio(zeta: ZetaLike) -> ZetaLike:
    """Relative centroid location t_c/t_m of a Maxwell response [-]: (2ζ + e^(−ζ τ_m))/τ_m for ζ < 1, 0 for ζ ≥ 1.

    From C = x(t_m) = (v0/ω)(2ζ + e^(−ζτ_m)) (ẋ(t_m) = 0, ẍ(t_m) = −v0 ω e^(−ζτ_m)). Strictly decreasing from 2/π at
    ζ = 0 to 0 as ζ → 1 (checked numerically on a fine grid, see the tests): so a Maxwell model cannot reach
    t_c/t_m above 2/π either.

    Parameters
    ----------
    zeta : damping ratio(s) [-], ≥ 0
    """
    z = np.atleast_1d(zeta_array(zeta))
    tm = _tau_m(z)
    with np.errstate(invalid="ignore", over="ignore"):
        r = np.where(z < 1.0, (2.0 * z + np.exp(-z * np.where(np.isfinite(tm), tm, 0.0))) / tm, 0.0)
    r = r.reshape(np.shape(zeta))
    return same_kind(r, zeta)


def maxwell_restitution(zeta: ZetaLike) -> ZetaLike:
    """Coefficient of restitution e^(−ζπ/√(1−ζ²)) for ζ < 1, 0 for ζ ≥ 1 (never separates) [-].

    Parameters
    ----------
    zeta : damping ratio(s) [-], ≥ 0
    """
    z = np.atleast_1d(zeta_array(zeta))
    out = np.zeros_like(z)
    u = z < 1.0
    out[u] = np.exp(-z[u] * math.pi / np.sqrt(1.0 - z[u] ** 2))
    out = out.reshape(np.shape(zeta))
    return same_kind(out, zeta)


def _maxwell_free(t: NDArray[np.float64], v0: float, zeta: float, omega: float):
    """x, ẋ, ẍ of eq. 14 with x(0)=0, ẋ(0)=v0, ẍ(0)=0, without the separation condition."""
    if zeta < 1.0:
        r = math.sqrt(1.0 - zeta**2)
        wd = omega * r
        e = np.exp(-zeta * omega * t)
        s, c = np.sin(wd * t), np.cos(wd * t)
        v = v0 * e * (c + zeta / r * s)
        a = -v0 * omega / r * e * s
    elif zeta == 1.0:
        e = np.exp(-omega * t)
        v = v0 * e * (1.0 + omega * t)
        a = -v0 * omega**2 * t * e
    else:
        root = math.sqrt(zeta**2 - 1.0)
        s1, s2 = omega * (-zeta + root), omega * (-zeta - root)
        e1, e2 = np.exp(s1 * t), np.exp(s2 * t)
        v = v0 * (s1 * e2 - s2 * e1) / (s1 - s2)
        a = -(omega**2) * v0 * (e1 - e2) / (s1 - s2)
    x = (2.0 * zeta * omega * v0 - a - 2.0 * zeta * omega * v) / omega**2
    return x, v, a


def maxwell_separation_time(*, zeta: float, omega_rad_s: float) -> float:
    """Separation time t_f = π/(ω√(1−ζ²)) for ζ < 1, ``inf`` for ζ ≥ 1 [s] (see the module notes).

    Parameters
    ----------
    zeta : damping ratio [-], ≥ 0
    omega_rad_s : ω = √(k/m) [rad/s], > 0
    """
    require_positive(omega_rad_s=omega_rad_s)
    require_nonnegative(zeta=zeta)
    return math.pi / (omega_rad_s * math.sqrt(1.0 - zeta**2)) if zeta < 1.0 else math.inf


def maxwell_response(
    t_s: ArrayLike, *, v0_mps: float, k_n_per_m: float, c_ns_per_m: float, mass_kg: float
) -> Response:
    """Crush, velocity and acceleration of a Maxwell (spring in series with damper) impact, closed form.

    Parameters
    ----------
    t_s : time since contact [s]; negative times give the pre-contact state
    v0_mps : impact speed [m/s], > 0
    k_n_per_m : spring stiffness [N/m], > 0
    c_ns_per_m : damping coefficient [N·s/m], > 0 (``inf``: a pure spring)
    mass_kg : vehicle mass [kg], > 0

    Returns
    -------
    Response
        ẍ < 0 while decelerating; free flight after t_f (``separation_time_s = inf`` when ζ ≥ 1: no separation).

    Notes
    -----
    Pawlus et al. eq. 14 by the zero-mass method; ζ = k/(2cω); the three regimes ζ < 1, = 1, > 1 in closed form.
    """
    require_positive(v0_mps=v0_mps)
    zeta = maxwell_damping_ratio(k_n_per_m=k_n_per_m, c_ns_per_m=c_ns_per_m, mass_kg=mass_kg)
    omega = math.sqrt(k_n_per_m / mass_kg)
    return contact_response(t_s, v0_mps=v0_mps, separation_time_s=maxwell_separation_time(zeta=zeta, omega_rad_s=omega),
                            free=lambda tc: _maxwell_free(tc, v0_mps, zeta, omega))


@dataclass(frozen=True)
class MaxwellProperties(ModelProperties):
    """Characteristic numbers of a Maxwell impact (:class:`~crashdash.models.base.ModelProperties`, ζ = k/(2cω);
    for ζ ≥ 1: t_m = t_f = ``inf``, C = the asymptote m v0/c, COR = 0, t_c/t_m = 0), and two of its own.

    Attributes
    ----------
    transition_damping_ns_per_m : √(km)/2 [N·s/m], where ζ = 1
    crush_asymptote_m : m v0/c [m], the crush limit of eq. 14 without separation
    """

    transition_damping_ns_per_m: float
    crush_asymptote_m: float


def maxwell_properties(*, v0_mps: float, k_n_per_m: float, c_ns_per_m: float, mass_kg: float) -> MaxwellProperties:
    """ζ, ω, t_m, C, t_f, COR and t_c/t_m of a Maxwell impact in closed form.

    Parameters
    ----------
    v0_mps : impact speed [m/s], > 0
    k_n_per_m : spring stiffness [N/m], > 0
    c_ns_per_m : damping coefficient [N·s/m], > 0
    mass_kg : vehicle mass [kg], > 0
    """
    require_positive(v0_mps=v0_mps)
    zeta = maxwell_damping_ratio(k_n_per_m=k_n_per_m, c_ns_per_m=c_ns_per_m, mass_kg=mass_kg)
    omega = math.sqrt(k_n_per_m / mass_kg)
    tau_m = float(maxwell_tau_m(zeta))
    asym = mass_kg * v0_mps / c_ns_per_m
    crush = v0_mps / omega * (2.0 * zeta + math.exp(-zeta * tau_m)) if zeta < 1.0 else asym
    return MaxwellProperties(
        zeta=zeta,
        omega_rad_s=omega,
        f_hz=omega / (2.0 * math.pi),
        transition_damping_ns_per_m=maxwell_transition_damping(k_n_per_m=k_n_per_m, mass_kg=mass_kg),
        time_of_max_crush_s=tau_m / omega,
        max_crush_m=crush,
        crush_asymptote_m=asym,
        separation_time_s=maxwell_separation_time(zeta=zeta, omega_rad_s=omega),
        restitution=float(maxwell_restitution(zeta)),
        tc_over_tm=float(maxwell_centroid_ratio(zeta)),
    )


@dataclass(frozen=True)
class MaxwellMethod1:
    """Maxwell parameters from (v0, t_m, C, m), the method-1 analogue.

    Attributes
    ----------
    ratio : measured t_c/t_m [-]
    feasible : 0 < ratio ≤ 2/π
    zeta : ζ = k/(2cω) [-] (solved, or the nearest feasible ζ = 0 when the ratio is too large)
    f_hz : ω/(2π) with ω = τ_m(ζ)/t_m [Hz]
    k_n_per_m : m ω² [N/m]
    c_ns_per_m : k/(2ζω) [N·s/m]; ``inf`` at ζ = 0 (rigid damper: a pure spring)
    model_crush_m : C of the resulting model [m]
    crush_error : (model C − measured C)/measured C [-]
    message : plain-language summary
    """

    ratio: float
    feasible: bool
    zeta: float
    f_hz: float
    k_n_per_m: float
    c_ns_per_m: float
    model_crush_m: float
    crush_error: float
    message: str

    def to_dict(self) -> dict:
        """JSON-able dict of every field (``inf`` damping becomes null in CLI JSON)."""
        return field_values(self)


def maxwell_method1(*, v0_mps: float, tm_s: float, crush_m: float, mass_kg: float) -> MaxwellMethod1:
    """Maxwell spring and damper that reproduce the measured t_m and C (inverting t_c/t_m → ζ with brentq).

    Parameters
    ----------
    v0_mps : impact speed [m/s], > 0
    tm_s : time of maximum dynamic crush [s], > 0
    crush_m : maximum dynamic crush [m], > 0
    mass_kg : vehicle mass [kg], > 0

    Notes
    -----
    Feasible range 0 < t_c/t_m ≤ 2/π (t_c/t_m falls strictly from 2/π at ζ = 0 to 0 as ζ → 1, the transition
    damping). Outside it the nearest feasible model (ζ = 0, a pure spring) is returned with ``feasible=False``.
    """
    from scipy.optimize import brentq  # SciPy's optimiser loads when a ratio is inverted, not with the closed forms

    require_positive(v0_mps=v0_mps, tm_s=tm_s, crush_m=crush_m, mass_kg=mass_kg)
    ratio = crush_m / v0_mps / tm_s
    feasible = ratio <= MAXWELL_TC_OVER_TM_MAX * (1.0 + 1e-12)
    if not feasible or ratio >= MAXWELL_TC_OVER_TM_MAX:
        zeta = 0.0
    else:
        hi = 1.0 - 1e-15
        if float(maxwell_centroid_ratio(hi)) > ratio:  # only for absurdly small ratios
            raise CrashDataError(f"t_c/t_m = {ratio:.3g} is too small for a Maxwell model (needs ζ closer to 1 "
                                 "than double precision resolves); check v0, C and t_m.")
        zeta = float(brentq(lambda z: float(maxwell_centroid_ratio(z)) - ratio, 0.0, hi, xtol=1e-15, rtol=1e-14))
    tau_m = float(maxwell_tau_m(zeta))
    omega = tau_m / tm_s
    k = mass_kg * omega**2
    c = math.inf if zeta == 0.0 else k / (2.0 * zeta * omega)
    model_crush = v0_mps / omega * (2.0 * zeta + math.exp(-zeta * tau_m))
    err = (model_crush - crush_m) / crush_m
    if feasible:
        msg = (f"t_c/t_m = {ratio:.3f} lies in the Maxwell range (0, 2/π]: ζ = {zeta:.4g}, f = {omega / 2 / math.pi:.3f}"
               " Hz reproduce t_m and C.")
    else:
        msg = (f"t_c/t_m = {ratio:.3f} is above 2/π = {MAXWELL_TC_OVER_TM_MAX:.3f}, the most a Maxwell model can give "
               "(a pure spring): the pulse is more back-loaded than a spring-damper in series can produce, or v0, C "
               f"and t_m are inconsistent. Nearest feasible: ζ = 0 (pure spring), C = {model_crush:.3f} m "
               f"({err * 100:+.1f} %).")
    return MaxwellMethod1(ratio=ratio, feasible=bool(feasible), zeta=zeta, f_hz=omega / (2.0 * math.pi),
                          k_n_per_m=k, c_ns_per_m=c, model_crush_m=model_crush, crush_error=err, message=msg)


MAXWELL = ClosedFormModel(
    name="maxwell",
    label="Maxwell",
    zeta_definition="ζ = k/(2cω)",
    parameters=maxwell_parameters,
    response=maxwell_response,
    properties=maxwell_properties,
    tau_m=maxwell_tau_m,
    method1=maxwell_method1,
    fit_zeta_range=(0.02, 3.0),
    onset_is_ramp=True,
)
"""The Maxwell model (spring in series with a damper) as a :class:`~crashdash.models.base.ClosedFormModel`."""
