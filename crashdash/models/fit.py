"""Least-squares fit of a closed-form impact model (Kelvin, Maxwell, any :class:`~crashdash.models.base.ClosedFormModel`)
to a measured crash pulse, and the comparison of two fits.

What is fitted: the two parameters (k, c) of the model for the known mass and impact speed, so that the model
acceleration matches the processed (filtered, SAE sign) measured acceleration over the contact window
[contact, measured separation] (the end of the record when the pulse does not separate in it), scored as every model
comparison of crashdash is (:mod:`crashdash.models.scoring`).

How:
- Parameters are searched as (ln f, ln ζ) with f = √(k/m)/(2π) and the model's own ζ (Kelvin c/(2mω), Maxwell
  k/(2cω)), bounded (:data:`F_BOUNDS_HZ`, :data:`ZETA_BOUNDS`): well scaled, k and c stay positive.
- Start: method 1 (the model's closed-form inversion of t_c/t_m) where the measured t_m and C make it feasible, plus a
  coarse grid of ζ (:attr:`~crashdash.models.base.ClosedFormModel.fit_zeta_range`) with f chosen to keep the measured
  t_m; the best of these starts ``scipy.optimize.least_squares`` (trf, finite-difference Jacobian of two columns:
  each residual costs one closed-form evaluation and one filter pass).
- The model acceleration passes through the measurement's CFC filter before the residual is taken, so both sides see
  the same smoothing (pass ``cfc=None`` to compare the raw closed form).
- Long, oversampled windows are decimated for the residual (at most :data:`MAX_RESIDUAL_SAMPLES` samples); the model
  is still evaluated and filtered at the full rate. The reported ``nrmse`` uses every sample of the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from crashdash.engine.parameter import CONTACT_SHIFT
from crashdash.errors import CrashDataError, require_positive
from crashdash.models.base import ClosedFormModel, ModelFn
from crashdash.models.registry import closed_form_model
from crashdash.models.response import Response
from crashdash.models.scoring import (
    FILTER_MARGIN_S,
    ModelScore,
    contact_window,
    model_accel_as_measured,
    nrmse,
    score_model,
    window_end_s,
)
from crashdash.pulse import ProcessedPulse, pulse_metrics
from crashdash.serialize import field_values, to_jsonable

ModelName = Literal["kelvin", "maxwell"]
"""The names of the registered closed-form models (:data:`crashdash.models.registry.CLOSED_FORM_MODELS`)."""

F_BOUNDS_HZ: tuple[float, float] = (0.05, 500.0)
"""Natural-frequency search range of the fits [Hz]."""
ZETA_BOUNDS: tuple[float, float] = (1.0e-4, 50.0)
"""Damping-ratio search range of the fits [-]."""
MAX_RESIDUAL_SAMPLES: int = 1500
"""The residual uses at most this many (evenly strided) samples of the window."""
SHIFT_BOUND_S: float = CONTACT_SHIFT.upper
"""With ``fit_shift``, the model's contact instant may move this far either way from the detected one [s]: the
bound of the one contact-shift parameter (:data:`crashdash.engine.parameter.CONTACT_SHIFT`) the model lab fits too."""


@dataclass(frozen=True)
class ModelFit:
    """A Kelvin or Maxwell model fitted to a measured pulse; a :class:`~crashdash.models.result.FitResult` (with the
    properties ``parameters`` and ``n_evaluations``), as the model lab's ``LabFit`` is.

    Attributes
    ----------
    model : the model's registry name (:attr:`~crashdash.models.base.ClosedFormModel.name`: "kelvin", "maxwell")
    k_n_per_m : spring stiffness [N/m]
    c_ns_per_m : damping coefficient [N·s/m]
    zeta : the model's damping ratio [-] (Kelvin c/(2mω), Maxwell k/(2cω))
    f_hz : √(k/m)/(2π) [Hz]
    nrmse : RMS(model − measured)/max|measured| over the window [-]
    max_crush_m : model C [m] (Maxwell with ζ ≥ 1: the asymptote m v0/c)
    time_of_max_crush_s : model t_m [s] (``inf`` when a Maxwell model never reaches its maximum)
    restitution : model COR [-]
    separation_time_s : model t_f [s] (``inf`` when it never separates)
    crush_error : (model C − measured C)/measured C [-], None without a measured C
    tm_error : (model t_m − measured t_m)/measured t_m [-], None without a measured t_m
    success : whether the optimiser converged
    message : one line: start, convergence, filter
    start : "method 1" or "grid"
    filtered_cfc : CFC class the model was filtered with before the residual, or None
    window_s : (start, end) of the residual window, relative to contact [s]
    contact_shift_s : fitted shift of the model's contact instant from the detected one [s] (0 without fit_shift)
    nfev : residual evaluations used
    spec : the fitted closed-form model [-]
    time_s : the time axis the fit was made on, relative to contact [s] (the pulse's own array, not a copy)
    v0_mps : impact speed [m/s]
    mass_kg : vehicle mass [kg]
    score : how the fitted model scored (:func:`~crashdash.models.scoring.score_model`): its window, the segment it
        was filtered on and the compared acceleration there

    ``response`` and ``compared_accel_mps2`` (over the whole time axis) are evaluated from the closed form when first
    read, not held by every fit: a command that reports only the fitted values never builds them (a 50 s record at
    20 kHz would hold 4 arrays of 8 MB per fit).
    """

    model: str
    k_n_per_m: float
    c_ns_per_m: float
    zeta: float
    f_hz: float
    nrmse: float
    max_crush_m: float
    time_of_max_crush_s: float
    restitution: float
    separation_time_s: float
    crush_error: float | None
    tm_error: float | None
    success: bool
    message: str
    start: str
    filtered_cfc: int | None
    window_s: tuple[float, float]
    nfev: int
    contact_shift_s: float
    spec: ClosedFormModel = field(repr=False, compare=False)
    time_s: NDArray[np.float64] = field(repr=False, compare=False)
    v0_mps: float = field(repr=False)
    mass_kg: float = field(repr=False)
    score: ModelScore = field(repr=False, compare=False)

    @cached_property
    def response(self) -> Response:
        """The fitted closed-form response on :attr:`time_s` (not filtered) [SI]."""
        fitted = self.spec.response_fn(
            v0_mps=self.v0_mps, k_n_per_m=self.k_n_per_m, c_ns_per_m=self.c_ns_per_m, mass_kg=self.mass_kg,
            contact_shift_s=self.contact_shift_s)
        return fitted(self.time_s)

    @cached_property
    def compared_accel_mps2(self) -> NDArray[np.float64]:
        """The model acceleration as compared (filtered when ``filtered_cfc``), on :attr:`time_s` [m/s²]: the
        score's segment where it was compared, the closed form elsewhere."""
        compared = self.response.accel_mps2.copy()
        compared[self.score.segment] = self.score.segment_accel_mps2
        return compared

    @property
    def parameters(self) -> dict[str, float]:
        """The fitted values, name → SI value: ``k_n_per_m``, ``c_ns_per_m``, ``contact_shift_s``
        (:class:`~crashdash.models.result.FitResult`)."""
        return {"k_n_per_m": self.k_n_per_m, "c_ns_per_m": self.c_ns_per_m, "contact_shift_s": self.contact_shift_s}

    @property
    def n_evaluations(self) -> int:
        """Residual evaluations the fit used (``nfev``, :class:`~crashdash.models.result.FitResult`'s name)."""
        return self.nfev

    def to_dict(self) -> dict:
        """JSON-able scalars (``inf`` → None): every field but the histories, the start label and the cost."""
        return to_jsonable(field_values(self, exclude=("start", "nfev", "spec", "v0_mps", "mass_kg", "score")))


def _starts(spec: ClosedFormModel, v0: float, m: float, tm: float | None, crush: float | None
            ) -> list[tuple[str, float, float]]:
    """Candidate (label, f_hz, ζ) starting points."""
    out: list[tuple[str, float, float]] = []
    if tm is not None and crush is not None and tm > 0 and crush > 0:
        m1 = spec.method1(v0_mps=v0, tm_s=tm, crush_m=crush, mass_kg=m)
        if m1.feasible:
            out.append(("method 1", m1.f_hz, max(m1.zeta, 2.0 * ZETA_BOUNDS[0])))
    for z in np.geomspace(*spec.fit_zeta_range, 10):
        f_start = spec.start_frequency_hz(float(z), tm) if tm is not None and tm > 0 else None
        if f_start is not None:
            out.append(("grid", f_start, float(z)))
            continue
        for f in (1.0, 3.0, 10.0, 30.0):
            out.append(("grid", f, float(z)))
    lo_f, hi_f = F_BOUNDS_HZ
    return [(lab, min(max(f, lo_f * 1.01), hi_f / 1.01), z) for lab, f, z in out]


def _measured(t_s: ArrayLike, accel_mps2: ArrayLike, sample_rate_hz: float | None
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The measured arrays, checked, and the sample rate (default 1/median spacing) [s, m/s², Hz]."""
    t = np.asarray(t_s, dtype=np.float64)
    a = np.asarray(accel_mps2, dtype=np.float64)
    if t.ndim != 1 or t.shape != a.shape or t.size < 10:
        raise CrashDataError("t_s and accel_mps2 must be 1-D arrays of the same length (at least 10 samples).")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(a))) or np.any(np.diff(t) <= 0):
        raise CrashDataError("t_s must be finite and strictly increasing and accel_mps2 finite.")
    fs = float(sample_rate_hz) if sample_rate_hz is not None else 1.0 / float(np.median(np.diff(t)))
    require_positive(sample_rate_hz=fs)
    return t, a, fs


def _fit_message(spec: ClosedFormModel, *, label: str, evaluations: int, cfc: int | None, zeta: float, f_hz: float,
                 shift_s: float | None, nrmse_value: float, at_bound: bool) -> str:
    """One line on a fit: its start, cost, filter, result and whether it hit a bound (``shift_s`` None: not fitted)."""
    return (f"{spec.label} fit from the {label} start ({evaluations} evaluations"
            + (f", model filtered with CFC {cfc}" if cfc is not None else ", model not filtered")
            + f"): ζ = {zeta:.4g}, f = {f_hz:.4g} Hz"
            + (f", contact shift {shift_s * 1e3:+.2f} ms" if shift_s is not None else "")
            + (" (at its bound: the pulse onset does not suit this model)"
               if shift_s is not None and abs(abs(shift_s) - SHIFT_BOUND_S) < 1e-6 else "")
            + f", NRMSE {nrmse_value:.2%}"
            + ("; the optimum is at a search bound, so the model family may not suit this pulse." if at_bound
               else "."))


def fit_model_to_pulse(
    t_s: ArrayLike,
    accel_mps2: ArrayLike,
    *,
    v0_mps: float,
    mass_kg: float,
    model: ModelName | ClosedFormModel = "kelvin",
    separation_s: float | None = None,
    tm_s: float | None = None,
    crush_m: float | None = None,
    cfc: int | None = None,
    sample_rate_hz: float | None = None,
    fit_shift: bool = False,
) -> ModelFit:
    """Least-squares (k, c) of a Kelvin or Maxwell model to a measured acceleration over the contact window.

    Parameters
    ----------
    t_s : sample times relative to contact [s], increasing, uniform (pre-contact samples allowed, negative times)
    accel_mps2 : measured (processed) acceleration, SAE sign [m/s²]
    v0_mps : impact speed [m/s], > 0
    mass_kg : vehicle mass [kg], > 0
    model : a registered model name (``"kelvin"``, ``"maxwell"``) or a :class:`~crashdash.models.base.ClosedFormModel`
    separation_s : measured separation time t_f [s], > 0: the window end (default: the end of the record)
    tm_s : measured time of maximum crush [s], > 0, optional: method-1 start and ``tm_error``
    crush_m : measured maximum crush [m], > 0, optional: method-1 start and ``crush_error``
    cfc : CFC class the measurement was filtered with [Hz]; the model is filtered the same way (None: not filtered)
    sample_rate_hz : sample rate [Hz] (default 1/median sample spacing); needed for the filter
    fit_shift : also fit a contact-time shift s [-] (model = closed form at t − s, |s| ≤ :data:`SHIFT_BOUND_S`): absorbs a
        contact instant detected a little late or early (low-damping pulses start gently and noise hides the
        first millisecond). The window stays [0, end] of the given time axis. The model acceleration is then taken
        as the average over each sample interval (Δv/Δt of the closed-form velocity), which keeps the residual
        differentiable in s although a damped Kelvin pulse starts with a step.

    Returns
    -------
    ModelFit

    Notes
    -----
    Longer than 80 lines on purpose: the residual closures share the window, the filter segment and the residual
    stride set up just before them, and the result needs the optimiser's bounds; split apart, eight arrays would travel
    between the pieces.
    """
    require_positive(v0_mps=v0_mps, mass_kg=mass_kg)
    for name, val in (("separation_s", separation_s), ("tm_s", tm_s), ("crush_m", crush_m)):
        if val is not None:
            require_positive(**{name: val})
    spec = closed_form_model(model)
    t, a, fs = _measured(t_s, accel_mps2, sample_rate_hz)
    end = window_end_s(t, separation_s)
    win = contact_window(t, end_s=end)
    if np.count_nonzero(win) < 10:
        raise CrashDataError("The contact window has fewer than 10 samples: the record is too short to fit a model.")
    if float(np.max(np.abs(a[win]))) == 0.0:
        raise CrashDataError("The measured acceleration is zero over the contact window: nothing to fit.")

    seg = (t >= -FILTER_MARGIN_S) & (t <= end + FILTER_MARGIN_S) if cfc is not None else win
    t_seg = t[seg]
    win_in_seg = win[seg]
    idx = np.flatnonzero(win_in_seg)
    stride = max(1, math.ceil(idx.size / MAX_RESIDUAL_SAMPLES))
    idx_res = idx[::stride]
    y_res = a[seg][idx_res]
    scale = float(np.max(np.abs(a[win])))

    def model_fn(f_hz: float, zeta: float, shift: float) -> ModelFn:
        k, c = spec.parameters(zeta=zeta, f_hz=f_hz, mass_kg=mass_kg)
        return spec.response_fn(v0_mps=v0_mps, k_n_per_m=k, c_ns_per_m=c, mass_kg=mass_kg, contact_shift_s=shift)

    def model_accel(f_hz: float, zeta: float, shift: float) -> NDArray[np.float64]:
        # with a shift: sample-cell averages (Δv/Δt), continuous in the shift, so its derivative exists
        return model_accel_as_measured(t_seg, model_fn(f_hz, zeta, shift), cfc=cfc, sample_rate_hz=fs,
                                       cell_average=fit_shift)

    def resid(p: NDArray[np.float64]) -> NDArray[np.float64]:
        shift = float(p[2]) / 1000.0 if fit_shift else 0.0  # the shift is searched in ms (well scaled)
        return (model_accel(math.exp(p[0]), math.exp(p[1]), shift)[idx_res] - y_res) / scale

    starts = _starts(spec, v0_mps, mass_kg, tm_s, crush_m)
    extra = [0.0] if fit_shift else []
    costs = [float(np.sum(resid(np.array([math.log(f), math.log(z), *extra])) ** 2)) for _, f, z in starts]
    best = int(np.argmin(costs))
    label, f0, z0 = starts[best]
    lo = np.array([math.log(F_BOUNDS_HZ[0]), math.log(ZETA_BOUNDS[0]), *([-SHIFT_BOUND_S * 1e3] if fit_shift else [])])
    hi = np.array([math.log(F_BOUNDS_HZ[1]), math.log(ZETA_BOUNDS[1]), *([SHIFT_BOUND_S * 1e3] if fit_shift else [])])
    sol = least_squares(resid, np.array([math.log(f0), math.log(z0), *extra]), bounds=(lo, hi), method="trf",
                        diff_step=[1e-7, 1e-7, 1e-4][: lo.size], xtol=1e-10, ftol=1e-12, gtol=1e-12, max_nfev=300)
    f_hz, zeta = math.exp(sol.x[0]), math.exp(sol.x[1])
    shift_s = float(sol.x[2]) / 1000.0 if fit_shift else 0.0
    k, c = spec.parameters(zeta=zeta, f_hz=f_hz, mass_kg=mass_kg)
    fitted = spec.response_fn(v0_mps=v0_mps, k_n_per_m=k, c_ns_per_m=c, mass_kg=mass_kg, contact_shift_s=shift_s)
    # the reported score: filtered like the residual; unfiltered, the point values of the closed form
    score = score_model(t, a, fitted, end_s=end, cfc=cfc, sample_rate_hz=fs,
                        cell_average=fit_shift and cfc is not None)
    err = score.nrmse_accel
    props = spec.properties(v0_mps=v0_mps, k_n_per_m=k, c_ns_per_m=c, mass_kg=mass_kg)
    crush_err = None if crush_m is None else (props.max_crush_m - crush_m) / crush_m
    tm_model = props.time_of_max_crush_s + shift_s
    tm_err = None if tm_s is None else (tm_model - tm_s) / tm_s
    at_bound = bool(np.any(np.isclose(sol.x[:2], lo[:2], atol=1e-6)) or np.any(np.isclose(sol.x[:2], hi[:2], atol=1e-6)))
    msg = _fit_message(spec, label=label, evaluations=sol.nfev + len(starts), cfc=cfc, zeta=zeta, f_hz=f_hz,
                       shift_s=shift_s if fit_shift else None, nrmse_value=err, at_bound=at_bound)
    return ModelFit(
        model=spec.name, k_n_per_m=k, c_ns_per_m=c, zeta=zeta, f_hz=f_hz, nrmse=err, max_crush_m=props.max_crush_m,
        time_of_max_crush_s=tm_model, restitution=props.restitution,
        separation_time_s=fitted(t[:1]).separation_time_s, crush_error=crush_err, tm_error=tm_err, contact_shift_s=shift_s,
        success=bool(sol.success) and not at_bound, message=msg, start=label, filtered_cfc=cfc,
        window_s=(0.0, end), nfev=int(sol.nfev) + len(starts), spec=spec, time_s=t, v0_mps=float(v0_mps),
        mass_kg=float(mass_kg), score=score,
    )


def _pulse_inputs(pulse: ProcessedPulse, *, filter_model: bool) -> dict:
    if pulse.mass_kg is None:
        raise CrashDataError("The pulse has no vehicle mass, and a model fit needs it.", needs="mass_kg")
    metrics = pulse_metrics(pulse)
    route_cfc = pulse.settings.cfc if pulse.settings.route == "cfc" else None
    return dict(v0_mps=pulse.v0_mps, mass_kg=pulse.mass_kg, separation_s=metrics.separation_time_s,
                tm_s=metrics.time_of_max_crush_s, crush_m=metrics.max_crush_m,
                cfc=route_cfc if filter_model else None, sample_rate_hz=pulse.sample_rate_hz)


def fit_pulse(pulse: ProcessedPulse, model: ModelName | ClosedFormModel, *, filter_model: bool = True,
              fit_shift: bool | None = None) -> ModelFit:
    """Fit a closed-form model (k, c) to a processed pulse (window: contact to the measured separation).

    Parameters
    ----------
    pulse : :class:`crashdash.pulse.ProcessedPulse` with ``mass_kg`` [SI]
    model : a registered model name or a :class:`~crashdash.models.base.ClosedFormModel`
    filter_model : pass the model through the pulse's CFC filter before comparing [-] (CFC route only)
    fit_shift : also fit a contact-time shift [-] (see :func:`fit_model_to_pulse`); None = when the model's onset is
        a ramp (:attr:`~crashdash.models.base.ClosedFormModel.onset_is_ramp`, Maxwell), not for a step (Kelvin)
    """
    spec = closed_form_model(model)
    kw = _pulse_inputs(pulse, filter_model=filter_model)
    shift = spec.onset_is_ramp if fit_shift is None else fit_shift
    return fit_model_to_pulse(pulse.time_s, pulse.accel_mps2, model=spec, fit_shift=shift, **kw)


def fit_kelvin(pulse: ProcessedPulse, *, filter_model: bool = True, fit_shift: bool = False) -> ModelFit:
    """:func:`fit_pulse` with the Kelvin model (same parameters). No contact shift by default: a damped Kelvin pulse
    starts with a step, which contact detection finds to within a sample, and a free shift trades off against k for
    heavily damped pulses."""
    return fit_pulse(pulse, "kelvin", filter_model=filter_model, fit_shift=fit_shift)


def fit_maxwell(pulse: ProcessedPulse, *, filter_model: bool = True, fit_shift: bool = True) -> ModelFit:
    """:func:`fit_pulse` with the Maxwell model (same parameters). With a contact shift by default: a Maxwell pulse
    starts from zero acceleration (a ramp), so a threshold detector finds its contact late (≈ 0.3–0.5 ms in the
    tests), which otherwise biases k by 1–2 %."""
    return fit_pulse(pulse, "maxwell", filter_model=filter_model, fit_shift=fit_shift)


@dataclass(frozen=True)
class ModelComparison:
    """Kelvin and Maxwell fitted to the same measurement, compared overall and per phase.

    Attributes
    ----------
    kelvin, maxwell : the two fits
    better_overall : "kelvin" or "maxwell" (lower NRMSE over the contact window)
    loading_nrmse : {"kelvin": …, "maxwell": …} over [contact, measured t_m] [-]
    unloading_nrmse : the same over [measured t_m, window end] [-]; None without a measured t_m
    better_loading, better_unloading : which model is closer in that phase (None when not available)
    summary : one line
    """

    kelvin: ModelFit
    maxwell: ModelFit
    better_overall: str
    loading_nrmse: dict[str, float]
    unloading_nrmse: dict[str, float] | None
    better_loading: str
    better_unloading: str | None
    summary: str

    def to_dict(self) -> dict:
        """JSON-able dict."""
        return {"kelvin": self.kelvin.to_dict(), "maxwell": self.maxwell.to_dict(),
                "better_overall": self.better_overall, "loading_nrmse": self.loading_nrmse,
                "unloading_nrmse": self.unloading_nrmse, "better_loading": self.better_loading,
                "better_unloading": self.better_unloading, "summary": self.summary}


def compare_fits(t_s: ArrayLike, accel_mps2: ArrayLike, kelvin: ModelFit, maxwell: ModelFit, *,
                 tm_s: float | None) -> ModelComparison:
    """Compare two fits on the same measurement, overall and in the loading / unloading phases.

    Parameters
    ----------
    t_s : sample times relative to contact [s] (the axis the fits were made on)
    accel_mps2 : measured acceleration [m/s²]
    kelvin, maxwell : fits from :func:`fit_model_to_pulse` on these arrays [-]
    tm_s : measured time of maximum crush [s] splitting loading from unloading, or None

    Notes
    -----
    Each phase's NRMSE is normalised by max|measured| over the whole window, so phase numbers are comparable.
    """
    t = np.asarray(t_s, dtype=np.float64)
    a = np.asarray(accel_mps2, dtype=np.float64)
    start, end = kelvin.window_s
    win = contact_window(t, end_s=end)  # the fits' window: start = 0, contact
    scale = float(np.max(np.abs(a[win])))

    def phase(mask: NDArray[np.bool_]) -> dict[str, float]:
        return {f.model: float(np.sqrt(np.mean((f.compared_accel_mps2[mask] - a[mask]) ** 2)) / scale)
                for f in (kelvin, maxwell)}

    def better(d: dict[str, float]) -> str:
        return min(d, key=d.__getitem__)  # the lower error; a tie goes to the first (Kelvin)

    if tm_s is not None and start < tm_s < end:
        load_mask, unload_mask = win & (t <= tm_s), win & (t >= tm_s)
    else:
        load_mask, unload_mask = win, None
    loading = phase(load_mask)
    unloading = phase(unload_mask) if unload_mask is not None and np.count_nonzero(unload_mask) else None
    overall = min((kelvin, maxwell), key=lambda f: f.nrmse).model
    b_load = better(loading)
    b_unload = better(unloading) if unloading is not None else None
    summary = (f"{overall.capitalize()} fits better overall (NRMSE Kelvin {kelvin.nrmse:.2%}, Maxwell "
               f"{maxwell.nrmse:.2%}); loading: {b_load.capitalize()}"
               + (f", unloading: {b_unload.capitalize()}." if b_unload else "."))
    return ModelComparison(kelvin=kelvin, maxwell=maxwell, better_overall=overall, loading_nrmse=loading,
                           unloading_nrmse=unloading, better_loading=b_load, better_unloading=b_unload,
                           summary=summary)


def compare_models(pulse: ProcessedPulse, *, filter_model: bool = True) -> ModelComparison:
    """Fit Kelvin and Maxwell to the same processed pulse and say which fits better, overall and per phase.

    Parameters
    ----------
    pulse : :class:`crashdash.pulse.ProcessedPulse` with ``mass_kg`` [SI]
    filter_model : filter the models like the measurement before comparing [-] (CFC route only)

    Notes
    -----
    Each model is fitted as :func:`fit_kelvin` and :func:`fit_maxwell` do by default (contact shift for Maxwell only).
    """
    kel = fit_pulse(pulse, "kelvin", filter_model=filter_model)
    max_ = fit_pulse(pulse, "maxwell", filter_model=filter_model)
    return compare_fits(pulse.time_s, pulse.accel_mps2, kel, max_, tm_s=pulse_metrics(pulse).time_of_max_crush_s)


__all__ = ["F_BOUNDS_HZ", "FILTER_MARGIN_S", "MAX_RESIDUAL_SAMPLES", "SHIFT_BOUND_S", "ZETA_BOUNDS", "ModelComparison",
           "ModelFit", "ModelFn", "ModelName", "ModelScore", "compare_fits", "compare_models", "fit_kelvin",
           "fit_maxwell", "fit_model_to_pulse", "fit_pulse", "model_accel_as_measured", "nrmse", "score_model"]
