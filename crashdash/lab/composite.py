"""Composite models (Kelvin base + effects): simulation, like-with-like comparison and bounded least-squares fits.

Simulation
----------
The vehicle (body) mass ``m`` moves in the crush coordinate x (ẋ(0) = v0); the barrier pushes with the contact force
``F = F_s + c·ẋ`` and cannot pull (once F returns to zero after contact the vehicle flies free, for good). ``F_s`` is
the spring force:

- Kelvin: ``F_s = g(s) = k·s`` with the spring deflection ``s = x``;
- ``nonlinear_stiffness``: ``g(s) = k·s·(1 + β·|s|ⁿ)``;
- ``plastic_unloading``: below the largest deflection reached so far, s_max, the spring unloads along the line through
  (s_max, g(s_max)) with slope ``r·g'(s_max)``: ``F_s = min(g(s), g(s_max) + r·g'(s_max)·(s − s_max))``;
- ``series_damping``: a damper c_s = τ·k in series with the spring: s is the spring's own deflection,
  ``ṡ = ẋ − F_s/c_s`` (Maxwell branch);
- ``second_mass``: a fraction μ of the test mass is an engine on mounts (k_m = (2π f_m)²·m₂, damping ratio
  :data:`~crashdash.lab.effects.ENGINE_MOUNT_DAMPING_RATIO`); after travelling ``gap_m`` it strikes the barrier and stops
  (perfectly plastic, the barrier cannot pull it back); the sensor is on the body;
- ``sensor_offset``: a constant ``bias_mps2`` is added to the modelled measurement from contact on.

Kelvin alone (and with a sensor offset) uses the closed form :func:`crashdash.models.kelvin.kelvin_response`; every
other composite is integrated with classical fixed-step RK4 on a uniform grid (1 kHz for CFC 60), vectorised over a
batch of parameter sets so a finite-difference Jacobian costs one batched run. The time loop, not the batch
width, sets the cost of a run, so a fit runs each residual together with its Jacobian rows and fits its starts side
by side, one run per round for all of them; the CFC filter of a batch is one matrix product (:func:`filter_matrix`).

Comparison
----------
The measurement is CFC-filtered, so the modelled acceleration goes through the same
:func:`crashdash.filters.cfc_filter` (same class) before the residual is taken. The residual is compared over the
*lab window* [0, t_f + max(0.3·t_f, 30 ms)] (t_f: measured separation; the record end when there is none), which
includes some free flight after separation where a sensor offset or a late bump shows. ``nrmse`` is reported with the
Core II definition: RMS(model − measured) / max|measured| over [contact, measured separation].
"""

from __future__ import annotations

import functools
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from crashdash.errors import CrashDataError, require_positive
from crashdash.filters import cfc_filter, cfc_frequency_response
from crashdash.lab.effects import (
    ENGINE_MOUNT_DAMPING_RATIO,
    Parameter,
    model_name,
    model_parameters,
    parse_model,
)
from crashdash.models.fit import nrmse
from crashdash.models.kelvin import kelvin_response
from crashdash.models.occupant import OccupantSeverity, equivalent_square_wave, occupant_severity
from crashdash.pulse import ProcessedPulse, pulse_metrics

MIN_SIM_RATE_HZ: float = 1000.0
"""Lowest simulation grid rate [Hz]; the grid is also at least 12 × the CFC class (CFC 60 → 1 kHz, ten times the
filter's −3 dB frequency; CFC 180 → 2.16 kHz)."""
INTEGRATION_STEP_S: float = 1.0e-3
"""Largest RK4 step [s]: on a finer lab grid (CFC 180 and up) the model is integrated at a multiple of the grid step
close to this and interpolated; the fastest dynamics in the library (a 60 Hz engine mount) give ω·h < 0.4."""
PRE_CONTACT_S: float = 0.020
"""Pre-contact zeros put in front of a modelled pulse before it is filtered [s] (the filter's reach backwards)."""
NOISE_GUARD_S: float = 0.002
"""Pre-trigger samples this close to the detected contact are left out of the noise estimate (detector lag) [s]."""
MAX_FILTER_MATRIX_SAMPLES: int = 1000
"""Longest modelled measurement [samples] filtered as one matrix product (:func:`filter_matrix`); longer ones, and
the first rows on a new grid (until as many rows as the matrix costs filter calls have been filtered), go through
:func:`crashdash.filters.cfc_filter` row by row."""


FIT_TOLERANCE: float = 1e-5
"""Relative tolerance of the least-squares fits (ftol and xtol)."""

ProgressCallback = Callable[[str, float], None]


# ----------------------------------------------------------------------------------------------------------------------
# Simulation


def simulate_batch(
    effects: Sequence[str],
    params: Mapping[str, NDArray[np.float64]],
    *,
    dt_s: float,
    n_steps: int,
    v0_mps: float,
    mass_kg: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Integrate a batch of composite models on the grid t_j = j·dt (j = 0 … n_steps), contact at t = 0.

    Parameters
    ----------
    effects : effect names (see :mod:`crashdash.lab.effects`); ``sensor_offset`` and ``contact_shift_s`` are not
        applied here (they act on the modelled measurement, see :func:`model_measurement`)
    params : parameter name → array of shape (B,) [SI units as in the names]
    dt_s : time step [s], > 0
    n_steps : number of steps, ≥ 1
    v0_mps : impact speed [m/s], > 0
    mass_kg : test mass [kg], > 0 (body plus engine when ``second_mass`` is present)

    Returns
    -------
    (x, v, a, touching) : crush [m], velocity [m/s] and acceleration [m/s²] of the body (the sensor), and whether the
        front is still in contact with the barrier; each of shape (B, n_steps + 1); a < 0 while decelerating
    """
    require_positive(dt_s=dt_s, v0_mps=v0_mps, mass_kg=mass_kg)
    fx = set(parse_model(list(effects)))
    k = np.asarray(params["k_n_per_m"], dtype=np.float64)
    c = np.asarray(params["c_ns_per_m"], dtype=np.float64)
    b = k.size
    nonlin, plastic = "nonlinear_stiffness" in fx, "plastic_unloading" in fx
    series, engine = "series_damping" in fx, "second_mass" in fx
    # each effect's parameters are read only when the effect is present; otherwise they hold a neutral value
    beta = params["beta_per_m_n"] if nonlin else 0.0
    expo = params["exponent_n"] if nonlin else 1.0
    ratio = params["unloading_ratio"] if plastic else 1.0
    inv_cs = 1.0 / (params["relaxation_time_s"] * k) if series else 0.0
    if engine:
        mu = params["mass_fraction"]
        m1 = (1.0 - mu) * mass_kg
        m2 = mu * mass_kg
        km = (2.0 * math.pi * params["mount_hz"]) ** 2 * m2
        cm = 2.0 * ENGINE_MOUNT_DAMPING_RATIO * np.sqrt(km * m2)
        gap = params["gap_m"]
    else:
        m1 = np.full(b, float(mass_kg))
    inv_m1 = 1.0 / m1

    def spring(s: NDArray[np.float64]) -> NDArray[np.float64]:
        if nonlin:
            return k * s * (1.0 + beta * np.abs(s) ** expo)
        return k * s

    def spring_slope(s: NDArray[np.float64]) -> NDArray[np.float64]:
        if nonlin:
            return k * (1.0 + beta * (expo + 1.0) * np.abs(s) ** expo)
        return k

    n = int(n_steps) + 1
    i_s = 2  # state index of the series-damper spring deflection (read only with series_damping)
    i_x2 = 2 + int(series)  # state index of the engine position, velocity after it (read only with second_mass)
    n_state = 2 + int(series) + 2 * int(engine)
    state = np.zeros((n_state, b))
    state[1] = v0_mps
    if engine:
        state[i_x2 + 1] = v0_mps
    out = np.empty((3, n, b))  # x, v, a
    touching = np.empty((n, b), dtype=bool)
    s_max = np.zeros(b)
    g_max = np.zeros(b)
    slope_unload = spring_slope(np.zeros(b)) * ratio
    # −1/m₁ while the front touches the barrier, 0 once it flies free (for good): the body's acceleration per unit
    # contact force, so the contact switch costs no extra operation per stage
    gain = -inv_m1 * np.ones(b)

    def spring_force(st: NDArray[np.float64]) -> NDArray[np.float64]:
        sd = st[i_s] if series else st[0]
        fs = spring(sd)
        if plastic:
            fs = np.minimum(fs, g_max + slope_unload * (sd - s_max))
        return fs

    def deriv(st: NDArray[np.float64], fs: NDArray[np.float64] | None = None,
              force: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        # fs, force: the spring force and spring + damper force at st when already known
        d = np.empty_like(st)
        v = st[1]
        if fs is None or force is None:
            fs = spring_force(st)
            force = fs + c * v
        a1 = np.maximum(force, 0.0) * gain
        d[0] = v
        if series:
            d[i_s] = v - fs * inv_cs
        if engine:
            x2, v2 = st[i_x2], st[i_x2 + 1]
            fm = km * (x2 - st[0]) + cm * (v2 - v)  # force of the engine on the body, forward positive
            a1 = a1 + fm * inv_m1
            a2 = -fm / m2
            stopped = (x2 >= gap) & (v2 <= 0.0)
            d[i_x2] = v2
            d[i_x2 + 1] = np.where(stopped, np.minimum(a2, 0.0), a2)
        d[1] = a1
        return d

    h = float(dt_s)
    for j in range(n):
        fs = spring_force(state)
        force = fs + c * state[1]
        if j > 0:
            # separation: the barrier cannot pull; once the contact force is gone the body flies free for good
            gain = gain * (force > 0.0)
        if not engine and not gain.any():  # all flying free: a = 0, v constant from here on
            rest = np.arange(n - j) * h
            out[0, j:] = state[0][None, :] + state[1][None, :] * rest[:, None]
            out[1, j:] = state[1][None, :]
            out[2, j:] = 0.0
            touching[j:] = False
            break
        k1 = deriv(state, fs, force)
        out[0, j], out[1, j], out[2, j] = state[0], state[1], k1[1]
        touching[j] = gain != 0.0
        if j == n - 1:
            break
        k2 = deriv(state + (0.5 * h) * k1)
        k3 = deriv(state + (0.5 * h) * k2)
        k4 = deriv(state + h * k3)
        state = state + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        if engine:
            x2, v2 = state[i_x2], state[i_x2 + 1]
            hit = x2 >= gap
            if hit.any():
                state[i_x2] = np.where(hit & (v2 > 0.0), gap, x2)
                state[i_x2 + 1] = np.where(hit, np.minimum(v2, 0.0), v2)
        if plastic:
            sd = state[i_s] if series else state[0]
            grow = sd > s_max
            if grow.any():
                s_max = np.where(grow, sd, s_max)
                g_max = np.where(grow, spring(sd), g_max)
                slope_unload = np.where(grow, spring_slope(sd) * ratio, slope_unload)
    return out[0].T.copy(), out[1].T.copy(), out[2].T.copy(), touching.T.copy()


def _kelvin_closed(params: Mapping[str, NDArray[np.float64]], t: NDArray[np.float64], v0: float,
                   mass: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    k, c = params["k_n_per_m"], params["c_ns_per_m"]
    out = [kelvin_response(t, v0_mps=v0, k_n_per_m=float(ki), c_ns_per_m=float(ci), mass_kg=mass)
           for ki, ci in zip(k, c, strict=True)]
    return (np.array([r.crush_m for r in out]), np.array([r.velocity_mps for r in out]),
            np.array([r.accel_mps2 for r in out]), np.array([t <= r.separation_time_s for r in out]))


def _uses_ode(effects: Sequence[str]) -> bool:
    return bool(set(effects) - {"sensor_offset"})


def _read(values: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows of ``values`` (sampled at j·dt, j ≥ 0) read at fractional indices ``u`` ≥ 0 (linear interpolation; held
    at the last sample beyond the end)."""
    bsz, n = values.shape
    j = np.floor(u).astype(np.int64)
    f = u - j
    jc = np.clip(j, 0, n - 2)
    rows = np.arange(bsz)[:, None]
    out = values[rows, jc] * (1.0 - f) + values[rows, jc + 1] * f
    return np.where(j >= n - 1, values[rows, n - 1], out)


@dataclass(frozen=True)
class ModelHistory:
    """A composite model's histories on a uniform grid from contact (times t_s ≥ 0).

    Attributes
    ----------
    t_s : time since the detected contact [s]
    crush_m, velocity_mps : physical crush [m] and velocity [m/s] of the body
    accel_mps2 : physical body acceleration [m/s²] (unfiltered, no sensor offset)
    touching : whether the front is in contact with the barrier
    measured_model_mps2 : what the sensor would read after the same processing as the measurement: sensor offset
        added, CFC-filtered [m/s²]
    """

    t_s: NDArray[np.float64]
    crush_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    touching: NDArray[np.bool_]
    measured_model_mps2: NDArray[np.float64]


def model_measurement(
    effects: Sequence[str],
    params: Mapping[str, NDArray[np.float64]],
    *,
    dt_s: float,
    n_out: int,
    v0_mps: float,
    mass_kg: float,
    cfc: int | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Batched histories on t_i = i·dt (i = 0 … n_out − 1) from the detected contact, shifted by each contact shift.

    Parameters
    ----------
    effects : effect names
    params : parameter name → array (B,) [SI]
    dt_s : grid step [s]
    n_out : number of output samples
    v0_mps : impact speed [m/s]
    mass_kg : test mass [kg]
    cfc : CFC class applied to the modelled measurement (``None``: no filter)

    Returns
    -------
    (x, v, a, a_meas, touching) : each (B, n_out): crush [m], velocity [m/s], physical acceleration [m/s²], the
        modelled measurement (offset added, filtered) [m/s²] and whether the front touches the barrier
    """
    shift = np.asarray(params["contact_shift_s"], dtype=np.float64)
    bsz = shift.size
    shift_steps = shift / dt_s
    n_sim = n_out + int(math.ceil(np.max(np.abs(shift_steps)))) + 2
    if _uses_ode(effects):
        # integrate with a step of about INTEGRATION_STEP_S (an integer multiple of the grid step), read back on the grid
        stride = max(1, int(INTEGRATION_STEP_S / dt_s + 1e-9))
        n_coarse = int(math.ceil((n_sim - 1) / stride)) + 1
        x, v, a, touch = simulate_batch(effects, params, dt_s=dt_s * stride, n_steps=n_coarse - 1, v0_mps=v0_mps,
                                        mass_kg=mass_kg)
    else:
        stride = 1
        x, v, a, touch = _kelvin_closed(params, np.arange(n_sim, dtype=np.float64) * dt_s, v0_mps, mass_kg)
    u = np.arange(n_out)[None, :] - shift_steps[:, None]  # model time in grid steps; < 0 before the model's contact
    before = u < 0.0
    up = np.maximum(u, 0.0) / stride
    xo = np.where(before, v0_mps * u * dt_s, _read(x, up))
    vo = np.where(before, v0_mps, _read(v, up))
    a_after = _read(a, up)
    ao = np.where(before, 0.0, a_after)
    to = np.where(before, True, _read(touch.astype(np.float64), up) > 0.5)
    # The contact is a step. A point sample at the first grid point after it would place the step half a sample
    # early (a 0.5 ms lead at 1 kHz, several per cent of the peak after CFC 60), so the grid cell that contains the
    # contact instant gets the fraction of the cell after contact (cell-average sampling of the step).
    after = np.clip(u + 0.5, 0.0, 1.0)
    meas = a_after * after
    if "sensor_offset" in effects:
        meas = meas + after * np.asarray(params["bias_mps2"])[:, None]
    if cfc is not None:
        n_pre = int(round(PRE_CONTACT_S / dt_s))
        key = (n_pre, int(n_out), 1.0 / dt_s, float(cfc))
        # One path per grid, whatever ran before in this process, so a result never depends on history: grids up to
        # MAX_FILTER_MATRIX_SAMPLES filter through the matrix (built once from n_out filter calls, kept), longer ones
        # row by row.
        if n_out <= MAX_FILTER_MATRIX_SAMPLES:
            meas = meas @ filter_matrix(*key)
        else:
            padded = np.concatenate((np.zeros((bsz, n_pre)), meas), axis=1)
            meas = np.array([cfc_filter(row, fs_hz=1.0 / dt_s, cfc=cfc)[n_pre:] for row in padded])
    return xo, vo, ao, meas, to


FilterKey = tuple[int, int, float, float]
_FILTER_MATRICES: dict[FilterKey, NDArray[np.float64]] = {}
_FILTER_MATRICES_KEPT = 8
_FILTER_LOCK = threading.Lock()


def filter_matrix(n_pre: int, n_out: int, fs_hz: float, cfc: float) -> NDArray[np.float64]:
    """The CFC filter of a modelled measurement as a matrix: ``meas @ L`` = the filtered rows of ``meas``.

    :func:`crashdash.filters.cfc_filter` is linear in its input (odd end extension, passes started in the steady
    state of their first sample), so for a fixed length it is a matrix; row i of ``L`` is the filter's output for a
    unit sample at i behind ``n_pre`` zeros (the pre-contact padding), with the padding cut off again. Built once per
    lab grid from ``n_out`` calls of the filter itself and kept (the last few grids); a fit then filters a whole batch
    in one product instead of one filter call per row (equal to rounding).

    Parameters
    ----------
    n_pre : pre-contact zero samples in front of each row [-]
    n_out : samples per row [-]
    fs_hz : grid rate [Hz]
    cfc : CFC class [Hz]

    Returns
    -------
    L : (n_out, n_out), read-only [-]
    """
    key = (int(n_pre), int(n_out), float(fs_hz), float(cfc))
    found = _FILTER_MATRICES.get(key)
    if found is not None:
        return found
    rows = np.empty((n_out, n_out))
    unit = np.zeros(n_pre + n_out)
    for i in range(n_out):
        unit[n_pre + i] = 1.0
        rows[i] = cfc_filter(unit, fs_hz=fs_hz, cfc=cfc)[n_pre:]
        unit[n_pre + i] = 0.0
    rows.setflags(write=False)
    with _FILTER_LOCK:  # the app may fit in several sessions at once
        while len(_FILTER_MATRICES) >= _FILTER_MATRICES_KEPT:
            del _FILTER_MATRICES[next(iter(_FILTER_MATRICES))]
        _FILTER_MATRICES[key] = rows
    return rows


# ----------------------------------------------------------------------------------------------------------------------
# The measured side, prepared once per pulse


@dataclass(frozen=True)
class LabData:
    """A measured pulse resampled on the lab grid, with everything a fit needs.

    Attributes
    ----------
    t_s : lab grid from contact, 0 … end of the lab window [s]
    accel_mps2 : processed (filtered) measured acceleration on the grid [m/s²]
    dt_s : grid step [s]
    cfc : CFC class of the measurement (``None``: unfiltered)
    v0_mps, mass_kg : impact speed [m/s], test mass [kg]
    separation_time_s : measured separation t_f [s], ``None`` when the record has none
    core_end_s : end of the Core II nrmse window [s] (t_f, or the record end)
    max_crush_m, time_of_max_crush_s : measured C [m] and t_m [s] (``None`` when v never reaches 0)
    peak_mps2 : max |measured| over the lab window [m/s²] (the nrmse normaliser)
    noise_sigma_mps2 : standard deviation of the processed pre-trigger [m/s²] (0 when there is no pre-trigger)
    noise_samples : number of pre-trigger samples the σ came from
    effective_samples : independent samples in the lab window, N_eff = 2·ENBW·T (filtered noise is correlated)
    measured_time_s, measured_full_mps2 : the processed measurement at its own rate, from contact to the window end
    """

    t_s: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    dt_s: float
    cfc: int | None
    v0_mps: float
    mass_kg: float
    separation_time_s: float | None
    core_end_s: float
    max_crush_m: float | None
    time_of_max_crush_s: float | None
    peak_mps2: float
    noise_sigma_mps2: float
    noise_samples: int
    effective_samples: float
    measured_time_s: NDArray[np.float64] = field(repr=False)
    measured_full_mps2: NDArray[np.float64] = field(repr=False)

    @property
    def n(self) -> int:
        """Number of grid samples in the lab window."""
        return int(self.t_s.size)

    @property
    def core_mask(self) -> NDArray[np.bool_]:
        """Grid samples inside the Core II nrmse window [0, t_f]."""
        return self.t_s <= self.core_end_s + 1e-12

    @property
    def noise_floor_nrmse(self) -> float:
        """The nrmse a perfect model would reach: σ_noise / max|measured| [-]."""
        return self.noise_sigma_mps2 / self.peak_mps2


def sim_rate_hz(cfc: int | None, record_rate_hz: float) -> float:
    """Rate of the lab grid [Hz]: at least :data:`MIN_SIM_RATE_HZ` and 12 × the CFC class, at most the record's rate.

    Parameters
    ----------
    cfc : CFC class of the measurement [Hz], ``None`` when unfiltered
    record_rate_hz : sample rate of the record [Hz]
    """
    want = max(MIN_SIM_RATE_HZ, 12.0 * (cfc if cfc is not None else 400.0))
    return float(min(want, record_rate_hz))


def effective_bandwidth_hz(cfc: int | None, fs_hz: float) -> float:
    """Equivalent noise bandwidth ∫ |H(f)|² df of the CFC filter at ``fs_hz`` (Nyquist when unfiltered) [Hz].

    Parameters
    ----------
    cfc : CFC class [Hz], ``None`` when unfiltered
    fs_hz : sample rate [Hz], > 0
    """
    if cfc is None:
        return fs_hz / 2.0
    f = np.linspace(0.0, fs_hz / 2.0, 4001)
    gain = cfc_frequency_response(f, fs_hz=fs_hz, cfc=cfc)
    return float(np.trapezoid(gain**2, f))


def _filter_autocorrelation(cfc: int, fs_hz: float, max_lag: int) -> NDArray[np.float64]:
    """Autocorrelation Σ h[n]·h[n+k], k = 0 … max_lag, of the CFC filter's (forward-backward) impulse response."""
    half = max(int(0.1 * fs_hz), max_lag + 1)
    impulse = np.zeros(2 * half + 1)
    impulse[half] = 1.0
    h = cfc_filter(impulse, fs_hz=fs_hz, cfc=cfc, extend_s=0.0)
    full = np.correlate(h, h, mode="full")[h.size - 1:]
    return full[: max_lag + 1]


def pretrigger_noise(pulse: ProcessedPulse) -> tuple[float, int]:
    """Standard deviation the measurement's filter leaves of the pre-trigger noise [m/s²], and the sample count.

    For stationary noise of autocorrelation R_xx through a linear filter with impulse response h,
    var(y) = Σ_k R_xx(k)·R_hh(k) (R_hh the autocorrelation of h). R_xx is estimated from the raw pre-trigger (offset
    removed, sign corrected; samples up to :data:`NOISE_GUARD_S` before contact), R_hh from the CFC filter's impulse
    response. Unlike filtering the short pre-trigger itself this has no end effects. A short pre-trigger says little
    about the noise power inside the filter's pass band (a 20 ms record holds about four independent CFC 60 samples),
    so the larger of this value and the white-noise value σ²·Σh² = σ²·2·ENBW/fs is used: coloured (low-frequency)
    noise raises the floor, a chance low estimate does not lower it. Returns (0, 0) with fewer than 20 pre-trigger
    samples; unfiltered data give the raw σ.

    Parameters
    ----------
    pulse : processed pulse
    """
    t = pulse.time_s
    pre = pulse.raw_accel_mps2[t < -NOISE_GUARD_S]
    if pre.size < 20:
        return 0.0, 0
    cfc = pulse.settings.cfc
    x = pre - pre.mean()
    if cfc is None:
        return float(np.std(x)), int(pre.size)
    fs = pulse.sample_rate_hz
    r_hh = _filter_autocorrelation(cfc, fs, x.size - 1)
    significant = np.flatnonzero(np.abs(r_hh) > 1e-3 * r_hh[0])
    lags = int(min(x.size - 1, significant[-1] if significant.size else 0))
    n_fft = 1 << int(math.ceil(math.log2(2 * x.size)))
    spec = np.fft.rfft(x, n_fft)
    r_xx = np.fft.irfft(spec * np.conj(spec), n_fft)[: lags + 1] / x.size
    coloured = r_xx[0] * r_hh[0] + 2.0 * float(np.dot(r_xx[1:], r_hh[1 : lags + 1]))
    white = r_xx[0] * r_hh[0]  # = σ²·Σh² = σ²·2·ENBW/fs
    return float(math.sqrt(max(coloured, white, 0.0))), int(pre.size)


def prepare(pulse: ProcessedPulse, *, mass_kg: float | None = None) -> LabData:
    """Resample a processed pulse on the lab grid and estimate its noise floor.

    Parameters
    ----------
    pulse : processed pulse (:func:`crashdash.pulse.process_pulse`); CFC route (the Gaussian route has no noise)
    mass_kg : test mass [kg]; default ``pulse.mass_kg``

    Raises
    ------
    CrashDataError
        When the mass is unknown, or the record holds less than 20 ms after contact.
    """
    mass = pulse.mass_kg if mass_kg is None else mass_kg
    if mass is None:
        raise CrashDataError("The model lab needs the test mass; give --mass KG (or set it in the app).")
    require_positive(mass_kg=mass, v0_mps=pulse.v0_mps)
    if pulse.settings.route != "cfc":
        raise CrashDataError("The model lab compares with the CFC-filtered pulse; use the CFC route (not --gaussian).")
    t, a = pulse.time_s, pulse.accel_mps2
    post = t >= 0.0
    if not post.any() or t[-1] < 0.02:
        raise CrashDataError("The record holds less than 20 ms after contact; the model lab needs the whole pulse.")
    metrics = pulse_metrics(pulse)
    t_end_rec = float(t[-1])
    t_f = metrics.separation_time_s
    if t_f is not None and t_f > 0:
        core_end = float(t_f)
        win_end = min(t_end_rec, t_f + max(0.3 * t_f, 0.030))
    else:
        core_end = t_end_rec
        t_m = metrics.time_of_max_crush_s
        win_end = t_end_rec if t_m is None else min(t_end_rec, 2.5 * t_m + 0.03)
    cfc = pulse.settings.cfc
    fs = sim_rate_hz(cfc, pulse.sample_rate_hz)
    dt = 1.0 / fs
    grid = np.arange(0.0, win_end + 0.5 * dt, dt)
    grid = grid[grid <= t_end_rec]
    meas = np.interp(grid, t, a)
    peak = float(np.max(np.abs(meas)))
    if not peak > 0:
        raise CrashDataError("The pulse is zero after contact; check the channel and the contact time.")
    sigma, n_noise = pretrigger_noise(pulse)
    enbw = effective_bandwidth_hz(cfc, fs)
    n_eff = float(min(grid.size, max(2.0, 2.0 * enbw * grid[-1])))
    keep = (t >= 0.0) & (t <= win_end)
    return LabData(
        t_s=grid, accel_mps2=meas, dt_s=dt, cfc=cfc, v0_mps=float(pulse.v0_mps), mass_kg=float(mass),
        separation_time_s=None if t_f is None else float(t_f), core_end_s=core_end,
        max_crush_m=metrics.max_crush_m, time_of_max_crush_s=metrics.time_of_max_crush_s, peak_mps2=peak,
        noise_sigma_mps2=sigma, noise_samples=n_noise, effective_samples=n_eff,
        measured_time_s=t[keep].copy(), measured_full_mps2=a[keep].copy(),
    )


# ----------------------------------------------------------------------------------------------------------------------
# Fitting


@dataclass(frozen=True)
class LabFit:
    """A composite model fitted to a measured pulse.

    Attributes
    ----------
    model : canonical model string, e.g. ``"kelvin+plastic_unloading"``
    effects : the effect names
    parameters : fitted values, name → value [SI units as in the names]
    nrmse : Core II error: RMS(model − measured)/max|measured| over [contact, measured separation] [-]
    window_nrmse : the same over the whole lab window (what the fit minimises) [-]
    rss : residual sum of squares over the lab window, in units of (max|measured|)² [-]
    n_parameters : number of fitted parameters (Kelvin's three included)
    history : the fitted model's histories on the lab grid
    max_crush_m, time_of_max_crush_s : model C [m] and t_m [s] (``None`` when the model never stops)
    separation_time_s : model separation [s] (``None`` when not within the window)
    restitution : model COR = rebound speed / v0 [-] (``None`` without separation)
    n_evaluations : model evaluations the fit used
    """

    model: str
    effects: tuple[str, ...]
    parameters: Mapping[str, float]
    nrmse: float
    window_nrmse: float
    rss: float
    n_parameters: int
    history: ModelHistory = field(repr=False)
    max_crush_m: float | None
    time_of_max_crush_s: float | None
    separation_time_s: float | None
    restitution: float | None
    n_evaluations: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary (the ``crashdash fit --json`` keys, without ``adequate``)."""
        return {
            "model": self.model,
            "parameters": dict(self.parameters),
            "nrmse": self.nrmse,
            "max_crush_m": self.max_crush_m,
            "time_of_max_crush_s": self.time_of_max_crush_s,
            "restitution": self.restitution,
        }


def _to_internal(p: Parameter, value: float) -> float:
    return math.log(value) if p.scale == "log" else value


def _to_external(p: Parameter, u: float | NDArray[np.float64]):
    return np.exp(u) if p.scale == "log" else u


def _typical(p: Parameter, value: float) -> float:
    """Step scale of a parameter in internal units (the optimiser's x_scale; finite-difference steps are 1e-3 × it).

    The stiffening coefficient β spans decades (its bounds are −0.9 … 50 m⁻ⁿ), so like the damping its scale follows
    its magnitude: with a fixed 0.5, fits that end at β of some tens crawled along the β–k valley (the 60-iteration
    limit reached without converging).
    """
    if p.scale == "log":
        return 0.3
    typical = {"c_ns_per_m": max(abs(value), 1.0e3) * 0.3, "contact_shift_s": 5.0e-4, "bias_mps2": 2.0,
               "beta_per_m_n": max(abs(value) * 0.3, 0.5), "exponent_n": 0.5, "mass_fraction": 0.05, "gap_m": 0.05}
    return typical.get(p.name, max(abs(value), 1e-6) * 0.3)


def kinematics(t_s: NDArray[np.float64], x: NDArray[np.float64], v: NDArray[np.float64],
               touching: NDArray[np.bool_], v0_mps: float) -> tuple[float | None, float | None, float | None, float | None]:
    """C, t_m, separation time and COR of a model history.

    Parameters
    ----------
    t_s : grid from contact [s]
    x, v : crush [m], velocity [m/s] of the body
    touching : whether the front is in contact with the barrier
    v0_mps : impact speed [m/s]

    Returns
    -------
    (C [m], t_m [s], t_f [s], COR [-]) with ``None`` for what does not occur on the grid
    """
    stop = np.flatnonzero((v <= 0.0) & (t_s > 0.0))
    if stop.size == 0:
        return None, None, None, None
    j = int(stop[0])
    frac = v[j - 1] / (v[j - 1] - v[j]) if v[j - 1] != v[j] else 1.0
    t_m = float(t_s[j - 1] + frac * (t_s[j] - t_s[j - 1]))
    crush = float(np.max(x[: j + 1]))
    free = np.flatnonzero(~touching & (t_s > t_m))
    if free.size == 0:
        return crush, t_m, None, None
    s = int(free[0])
    return crush, t_m, float(t_s[s]), float(max(0.0, -v[s]) / v0_mps)


class _Problem:
    """One composite on one measured pulse: parameters (internal → SI) and batched residuals."""

    def __init__(self, data: LabData, effects: tuple[str, ...], fixed: Mapping[str, float] | None = None):
        self.data = data
        self.effects = effects
        self.params = model_parameters(effects)
        self.fixed = dict(fixed or {})
        self.free = [p for p in self.params if p.name not in self.fixed]
        self.n_eval = 0

    def external(self, u_batch: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        out = {p.name: np.asarray(_to_external(p, u_batch[:, i]), dtype=np.float64) for i, p in enumerate(self.free)}
        bsz = u_batch.shape[0]
        for name, value in self.fixed.items():
            out[name] = np.full(bsz, float(value))
        return out

    def residual_batch(self, u_batch: NDArray[np.float64]) -> NDArray[np.float64]:
        d = self.data
        self.n_eval += u_batch.shape[0]
        _, _, _, meas, _ = model_measurement(self.effects, self.external(u_batch), dt_s=d.dt_s, n_out=d.n,
                                          v0_mps=d.v0_mps, mass_kg=d.mass_kg, cfc=d.cfc)
        return (meas - d.accel_mps2[None, :]) / d.peak_mps2


RowRunner = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""Residual rows of a batch of internal parameter vectors (B, p) → (B, n)."""


class _Evaluator:
    """Residual and forward-difference Jacobian of one least-squares solve, computed in one batched run.

    A simulation costs about the same for one parameter set as for a handful (the time loop dominates, not the batch
    width), so every residual is run together with the difference rows of its Jacobian: when the optimiser accepts
    the point and asks for its Jacobian, it is already there (the numbers a separate batched run would give).

    Parameters
    ----------
    run : residual rows of a batch (:meth:`_Problem.residual_batch`, or a :class:`_Lockstep` request)
    upper : upper bounds (internal units); a step that would cross one goes backwards
    steps : forward-difference steps (internal units)
    """

    def __init__(self, run: RowRunner, upper: NDArray[np.float64], steps: NDArray[np.float64]):
        self._run = run
        self._upper = upper
        self._steps = steps
        self._cache: tuple[bytes, NDArray[np.float64], NDArray[np.float64]] | None = None

    def _evaluate(self, u: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        key = u.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1], self._cache[2]
        h = self._steps.copy()
        flip = u + h > self._upper
        h[flip] = -h[flip]
        r = self._run(np.vstack((u[None, :], u[None, :] + np.diag(h))))
        r0 = r[0]
        jac = ((r[1:] - r0[None, :]) / h[:, None]).T
        self._cache = (key, r0, jac)
        return r0, jac

    def fun(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(u)[0]

    def jac(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(u)[1]


class _Lockstep:
    """Several least-squares solves (one per start) run side by side, their model runs gathered into one batch.

    Each solve runs in its own thread but only ever waits for residuals; the calling thread collects one request
    from every solve still running, runs them as one batch (sorted by solve, so the batches are the same on every
    run) and hands the rows back. A batched simulation costs about as much as a single one, so k starts cost about
    as much as the longest of them instead of their sum; each solve gets the residuals it would get alone.

    Parameters
    ----------
    run : residual rows of a batch of internal parameter vectors
    """

    def __init__(self, run: RowRunner):
        self._run = run
        self._cond = threading.Condition()
        self._pending: dict[int, NDArray[np.float64]] = {}
        self._results: dict[int, NDArray[np.float64] | BaseException] = {}
        self._live: set[int] = set()
        self._abort: BaseException | None = None  # set when the calling thread stops early (e.g. interrupted)

    def _request(self, i: int, rows: NDArray[np.float64]) -> NDArray[np.float64]:
        with self._cond:
            self._pending[i] = rows
            self._cond.notify_all()
            while i not in self._results and self._abort is None:
                self._cond.wait()
            out = self._results.pop(i) if i in self._results else self._abort
        assert out is not None
        if isinstance(out, BaseException):
            raise out
        return out

    def run(self, tasks: Sequence[Callable[[RowRunner], Any]]) -> list[Any]:
        """Run each task (given its residual runner) to its end; their results in task order."""
        outcomes: list[Any] = [None] * len(tasks)
        errors: list[BaseException | None] = [None] * len(tasks)

        def work(i: int) -> None:
            try:
                outcomes[i] = tasks[i](lambda rows: self._request(i, rows))
            except BaseException as exc:  # handed to the calling thread, raised there
                errors[i] = exc
            finally:
                with self._cond:
                    self._live.discard(i)
                    self._cond.notify_all()

        self._live = set(range(len(tasks)))
        threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(len(tasks))]
        for t in threads:
            t.start()
        try:
            while True:
                with self._cond:
                    while self._live and len(self._pending) < len(self._live):
                        self._cond.wait()
                    if not self._live:
                        break
                    order = sorted(self._pending)
                    batch = [self._pending.pop(i) for i in order]
                try:
                    rows: NDArray[np.float64] | BaseException = self._run(np.vstack(batch))
                except Exception as exc:  # every waiting solve gets it; the calling thread raises it below
                    rows = exc
                with self._cond:
                    first = 0
                    for i, part in zip(order, batch, strict=True):
                        self._results[i] = rows if isinstance(rows, BaseException) else rows[first : first + len(part)]
                        first += len(part)
                    self._cond.notify_all()
        except BaseException as exc:  # interrupted: release the waiting solves (they end with it), then re-raise
            with self._cond:
                self._abort = exc
                self._cond.notify_all()
            raise
        for t in threads:
            t.join()
        for error in errors:
            if error is not None:
                raise error
        return outcomes


def _start_vector(problem: _Problem, start: Mapping[str, float]) -> NDArray[np.float64]:
    u = []
    for p in problem.free:
        value = p.clip(float(start.get(p.name, p.default)))
        u.append(_to_internal(p, value))
    return np.array(u)


def kelvin_starts(data: LabData) -> list[dict[str, float]]:
    """Kelvin starting points from the measured t_m (ω·t_m ≈ π/2 … the damped value) at a few damping ratios."""
    t_m = data.time_of_max_crush_s
    if t_m is None or not t_m > 0:
        t_m = 0.5 * float(data.t_s[-1])
    starts = []
    for zeta in (0.1, 0.3, 0.6):
        tau_m = math.atan(math.sqrt(1.0 - zeta**2) / zeta) / math.sqrt(1.0 - zeta**2)
        omega = tau_m / t_m
        k = omega**2 * data.mass_kg
        c = 2.0 * zeta * omega * data.mass_kg
        starts.append({"k_n_per_m": k, "c_ns_per_m": c, "contact_shift_s": 0.0})
    return starts


def effect_starts(effect: str, base: Mapping[str, float], data: LabData,
                  current: LabFit | None = None) -> list[dict[str, float]]:
    """Starting values of one effect's parameters, adapted to the measured pulse (C, t_m) and the current model.

    Parameters
    ----------
    effect : effect name
    base : the current model's fitted parameters [SI]
    data : the measured pulse on the lab grid
    current : the current model's fit; when given, its residual gives the starting gap of a second mass (the crush
        where the test starts to decelerate harder than the model)

    Returns
    -------
    starts : one or more dicts of the effect's parameters
    """
    crush = data.max_crush_m if data.max_crush_m and data.max_crush_m > 0 else data.v0_mps * float(data.t_s[-1]) / 3
    t_m = data.time_of_max_crush_s if data.time_of_max_crush_s else float(data.t_s[-1]) / 2
    if effect == "sensor_offset":
        tail = data.t_s > (data.separation_time_s or data.t_s[-1] * 0.8)
        bias = float(np.mean(data.accel_mps2[tail])) if tail.sum() > 3 else 0.0
        return [{"bias_mps2": bias}]
    if effect == "nonlinear_stiffness":
        # both directions: the residual's sign at large crush does not tell them apart once other effects are in
        return [{"beta_per_m_n": 1.0 / crush**2, "exponent_n": 2.0}, {"beta_per_m_n": -0.4 / crush, "exponent_n": 1.0}]
    if effect == "plastic_unloading":
        return [{"unloading_ratio": 5.0}]
    if effect == "series_damping":
        return [{"relaxation_time_s": 2.0 * t_m}, {"relaxation_time_s": 0.5 * t_m}]
    if effect == "second_mass":
        generic = [{"mass_fraction": 0.2, "gap_m": g * crush, "mount_hz": 12.0} for g in (0.35, 0.65)]
        if current is None:
            return generic
        # the engine engages where the test starts to decelerate harder than the model: the gap is the crush there
        hist = current.history
        harder = data.accel_mps2 - hist.measured_model_mps2  # < 0 where the test decelerates harder
        loading = hist.velocity_mps > 0.0
        if not loading.any() or float(np.min(harder[loading])) >= 0.0:
            return generic
        j = int(np.argmin(np.where(loading, harder, 0.0)))
        onset = np.flatnonzero(harder[: j + 1] > 0.3 * harder[j])
        i = int(onset[-1]) if onset.size else 0
        gap = float(np.clip(hist.crush_m[i], 0.1 * crush, 0.9 * crush))
        return [{"mass_fraction": 0.2, "gap_m": gap, "mount_hz": 12.0}]
    raise CrashDataError(f"Unknown effect {effect!r}.")


def _history(problem: _Problem, u: NDArray[np.float64]) -> ModelHistory:
    d = problem.data
    x, v, a, meas, touch = model_measurement(problem.effects, problem.external(u[None, :]), dt_s=d.dt_s, n_out=d.n,
                                             v0_mps=d.v0_mps, mass_kg=d.mass_kg, cfc=d.cfc)
    return ModelHistory(t_s=d.t_s, crush_m=x[0], velocity_mps=v[0], accel_mps2=a[0], touching=touch[0],
                        measured_model_mps2=meas[0])


def nrmse_on_window(data: LabData, model_mps2: NDArray[np.float64], mask: NDArray[np.bool_] | None = None) -> float:
    """RMS(model − measured) / max|measured| over the masked grid samples (Core II window by default) [-].

    Parameters
    ----------
    data : the measured pulse on the lab grid
    model_mps2 : modelled measurement on the same grid [m/s²]
    mask : samples to use; default the Core II window [contact, measured separation]
    """
    m = data.core_mask if mask is None else mask
    return nrmse(model_mps2[m], data.accel_mps2[m])


def fit_composite(
    data: LabData,
    effects: Sequence[str] = (),
    *,
    starts: Sequence[Mapping[str, float]] | None = None,
    fixed: Mapping[str, float] | None = None,
    max_nfev: int = 60,
) -> LabFit:
    """Fit a composite model by bounded least squares (``scipy.optimize.least_squares``, trust-region reflective).

    Parameters
    ----------
    data : measured pulse prepared by :func:`prepare`
    effects : effect names added to the Kelvin base
    starts : starting points (name → SI value; missing names take the parameter default); each is fitted and the
        best kept. Default: :func:`kelvin_starts` for Kelvin, else Kelvin starts with the effects' defaults
    fixed : parameters held at a value instead of fitted [SI]
    max_nfev : most iterations per start

    Returns
    -------
    LabFit
    """
    eff = parse_model(list(effects))
    problem = _Problem(data, eff, fixed)
    if starts is None:
        starts = kelvin_starts(data)
    if not starts:
        raise CrashDataError("fit_composite needs at least one starting point (or none given, for the defaults).")
    lower = np.array([_to_internal(p, p.lower) if p.scale == "log" else p.lower for p in problem.free])
    upper = np.array([_to_internal(p, p.upper) if p.scale == "log" else p.upper for p in problem.free])

    def solve(run: RowRunner, u0: NDArray[np.float64], scale: NDArray[np.float64]) -> Any:
        ev = _Evaluator(run, upper, 1e-3 * scale)
        return least_squares(ev.fun, u0, jac=ev.jac, bounds=(lower, upper), x_scale=scale, method="trf",
                             max_nfev=max_nfev, ftol=FIT_TOLERANCE, xtol=FIT_TOLERANCE, gtol=1e-8)

    tasks = []
    for start in starts:
        u0 = _start_vector(problem, start)
        scale = np.array([_typical(p, float(_to_external(p, u0[i]))) for i, p in enumerate(problem.free)])
        tasks.append(functools.partial(solve, u0=u0, scale=scale))
    if len(tasks) > 1 and _uses_ode(eff):
        # integrated models: the starts side by side, one simulation per round for all of them
        results = _Lockstep(problem.residual_batch).run(tasks)
    else:
        # the closed form costs per parameter set: nothing to gain from batching the starts
        results = [task(problem.residual_batch) for task in tasks]
    best: tuple[float, NDArray[np.float64]] | None = None
    for res in results:
        cost = float(np.sum(res.fun**2))
        if best is None or cost < best[0]:
            best = (cost, res.x)
    rss, u = best  # type: ignore[misc]
    hist = _history(problem, u)
    values = {name: float(val[0]) for name, val in problem.external(u[None, :]).items()}
    params = {p.name: values[p.name] for p in problem.params}
    crush, t_m, t_f, cor = kinematics(hist.t_s, hist.crush_m, hist.velocity_mps, hist.touching, data.v0_mps)
    return LabFit(
        model=model_name(eff), effects=eff, parameters=params,
        nrmse=nrmse_on_window(data, hist.measured_model_mps2),
        window_nrmse=float(math.sqrt(rss / data.n)), rss=rss, n_parameters=len(problem.free), history=hist,
        max_crush_m=crush, time_of_max_crush_s=t_m, separation_time_s=t_f, restitution=cor,
        n_evaluations=problem.n_eval,
    )


def extend_fit(data: LabData, current: LabFit, effect: str) -> LabFit:
    """Fit ``current`` plus one more effect, starting from the current fit and the effect's starting values.

    Parameters
    ----------
    data : measured pulse on the lab grid
    current : the fitted current model
    effect : effect to add
    """
    if effect in current.effects:
        raise CrashDataError(f"{effect} is already in the model {current.model}.")
    starts = [{**current.parameters, **s} for s in effect_starts(effect, current.parameters, data, current)]
    fit = fit_composite(data, (*current.effects, effect), starts=starts)
    if fit.rss > current.rss:
        # a local minimum worse than the current model: start again from the effect's (near-)neutral values, which
        # reproduce the current model, so the composite is never worse than what it extends
        fit = fit_composite(data, (*current.effects, effect), starts=[{**current.parameters, **NEAR_NEUTRAL[effect]}])
    return fit


NEAR_NEUTRAL: Mapping[str, Mapping[str, float]] = {
    "sensor_offset": {"bias_mps2": 0.0},
    "nonlinear_stiffness": {"beta_per_m_n": 0.0, "exponent_n": 2.0},
    "plastic_unloading": {"unloading_ratio": 1.0},
    "series_damping": {"relaxation_time_s": 10.0},
    "second_mass": {"mass_fraction": 0.02, "gap_m": 2.0, "mount_hz": 60.0},
}
"""Parameter values at which each effect (nearly) vanishes and the composite reproduces the model it extends."""


def fit_model(pulse: ProcessedPulse, effects: Sequence[str] | str = (), *, mass_kg: float | None = None) -> LabFit:
    """Fit Kelvin (+ effects) to a processed pulse: Kelvin first, then each effect added in library order.

    Parameters
    ----------
    pulse : processed pulse (CFC route)
    effects : effect names, or a model string such as ``"kelvin+plastic_unloading"``
    mass_kg : test mass [kg]; default ``pulse.mass_kg``

    Returns
    -------
    LabFit
    """
    eff = parse_model(effects) if isinstance(effects, str) else parse_model(list(effects))
    data = prepare(pulse, mass_kg=mass_kg)
    return fit_stepwise(data, eff)


def fit_stepwise(data: LabData, effects: Sequence[str], progress: ProgressCallback | None = None) -> LabFit:
    """Fit Kelvin, then add the effects one at a time (each step warm-started from the previous fit).

    Parameters
    ----------
    data : measured pulse on the lab grid
    effects : effect names, in the order to add them
    progress : optional callback(message, fraction done)
    """
    eff = list(parse_model(list(effects)))
    total = len(eff) + 1
    if progress:
        progress("fitting kelvin", 0.0)
    fit = fit_composite(data, ())
    for i, name in enumerate(eff, start=1):
        if progress:
            progress(f"adding {name}", i / total)
        fit = extend_fit(data, fit, name)
    if progress:
        progress("done", 1.0)
    return fit


# ----------------------------------------------------------------------------------------------------------------------
# What-if


@dataclass(frozen=True)
class Prediction:
    """A fitted model run at another impact speed and/or test mass.

    Attributes
    ----------
    model : model string
    v0_mps, mass_kg : the what-if impact speed [m/s] and test mass [kg]
    t_s, accel_mps2, velocity_mps, crush_m : predicted physical pulse from contact [s], [m/s²], [m/s], [m]
    max_crush_m, time_of_max_crush_s : predicted C [m], t_m [s] (``None`` when the model does not stop in 1 s)
    restitution : predicted COR [-] (``None`` without separation)
    esw_mps2 : equivalent square wave v0²/(2C) [m/s²]
    occupant : occupant severity from v0, C, t_m (:func:`crashdash.models.occupant.occupant_severity`), ``None``
        without C and t_m
    """

    model: str
    v0_mps: float
    mass_kg: float
    t_s: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    crush_m: NDArray[np.float64]
    max_crush_m: float | None
    time_of_max_crush_s: float | None
    restitution: float | None
    esw_mps2: float | None
    occupant: OccupantSeverity | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-able figures (no histories): the ``prediction`` object of ``crashdash fit --predict-v0``."""
        return {"model": self.model, "v0_mps": self.v0_mps, "mass_kg": self.mass_kg, "max_crush_m": self.max_crush_m,
                "time_of_max_crush_s": self.time_of_max_crush_s, "restitution": self.restitution,
                "esw_mps2": self.esw_mps2, "occupant_a0_mps2": None if self.occupant is None else self.occupant.a0_mps2,
                "occupant": None if self.occupant is None else self.occupant.to_dict()}


def predict(
    effects: Sequence[str],
    parameters: Mapping[str, float],
    *,
    v0_mps: float,
    mass_kg: float,
    duration_s: float | None = None,
    dt_s: float = 2.5e-4,
    slack_m: float = 0.3,
    restraint_hz: float = 7.0,
) -> Prediction:
    """Run a (fitted) composite model at a new impact speed and test mass: the physical pulse, C, t_m, COR, ESW.

    Parameters
    ----------
    effects : effect names of the model
    parameters : its parameter values [SI] (contact shift and sensor offset are ignored: they belong to the test)
    v0_mps : what-if impact speed [m/s], > 0
    mass_kg : what-if test mass [kg], > 0; stiffness and damping are kept (the same structure), the engine keeps its
        mass fraction
    duration_s : simulated time [s]; default long enough to pass separation (up to 1 s)
    dt_s : time step [s]
    slack_m : occupant slack δ for the occupant a0 [m] (default as ``crashdash analyze``)
    restraint_hz : restraint natural frequency for a0 [Hz]

    Returns
    -------
    Prediction
    """
    require_positive(v0_mps=v0_mps, mass_kg=mass_kg, dt_s=dt_s, slack_m=slack_m, restraint_hz=restraint_hz)
    eff = parse_model(list(effects))
    physical = tuple(e for e in eff if e != "sensor_offset")
    p = {name: np.array([float(v)]) for name, v in parameters.items()}
    missing = [q.name for q in model_parameters(physical) if q.name not in p and q.name != "contact_shift_s"]
    if missing:
        raise CrashDataError(f"Parameter {missing[0]} of {model_name(physical)} is missing; fit the model first.")
    durations = [duration_s] if duration_s is not None else [0.25, 0.5, 1.0]
    for dur in durations:
        require_positive(duration_s=dur)
        n = int(math.ceil(dur / dt_s))
        t = np.arange(n + 1, dtype=np.float64) * dt_s
        if _uses_ode(physical):
            x, v, a, touch = simulate_batch(physical, p, dt_s=dt_s, n_steps=n, v0_mps=v0_mps, mass_kg=mass_kg)
        else:
            x, v, a, touch = _kelvin_closed(p, t, v0_mps, mass_kg)
        crush, t_m, t_f, cor = kinematics(t, x[0], v[0], touch[0], v0_mps)
        if t_f is not None:
            break
    esw = equivalent_square_wave(v0_mps=v0_mps, crush_m=crush) if crush else None
    occupant = None
    if crush and t_m:
        occupant = occupant_severity(v0_mps=v0_mps, crush_m=crush, tm_s=t_m, slack_m=slack_m,
                                     restraint_hz=restraint_hz)
    return Prediction(model=model_name(eff), v0_mps=float(v0_mps), mass_kg=float(mass_kg), t_s=t, accel_mps2=a[0],
                      velocity_mps=v[0], crush_m=x[0], max_crush_m=crush, time_of_max_crush_s=t_m,
                      restitution=cor, esw_mps2=esw, occupant=occupant)
