"""Diagnosis: where the current model fails, which physical effect is missing, and whether adding it pays.

Method
------
1. The current model is fitted (:func:`crashdash.lab.fitting.fit_stepwise`) and its modelled measurement (same CFC
   filter as the test) is compared with the processed pulse over the lab window.
2. **Noise floor.** σ is the standard deviation of the pre-trigger after the same filtering
   (:func:`crashdash.lab.measured.pretrigger_noise`). The floor in nrmse units is
   ``√((σ/max|a|)² + r²)`` with the lab's resolution r = :data:`RESOLUTION_NRMSE` (what a perfect model still misses
   through grid sampling, filter and contact-step discretisation, detector lag and filtered sensor ringing).
   Filtered samples are correlated, so the window holds only ``N_eff = 2·ENBW·T`` independent samples (ENBW: the
   filter's equivalent noise bandwidth). The model is **adequate** when its window nrmse² ≤ floor² · χ²₀.₉₉(N_eff)/N_eff,
   i.e. the residual is what noise of that level would leave 99 % of the time.
3. **Evidence.** Residual over time with the ±3·floor band and the windows where it leaves the band; residual against
   measured crush and velocity; measured force m·|a| against crush and the model's.
4. **Candidates.** Each effect not yet in the model (and not excluded by one in it) is added and the composite refitted (warm start). Candidates are
   ranked by a Bayesian information criterion on the residual, with the effective sample count and the floor:
   ``ΔBIC = N_eff·ln((RSS₁/N + r²)/(RSS₀/N + r²)) + Δp·ln(N_eff)`` (RSS in units of max|a|², r as above, so misfit
   below the lab's resolution is not evidence). A candidate **pays** when ΔBIC < 0; ``improvement`` is the fraction of
   the current squared misfit it removes, 1 − RSS₁/RSS₀.
5. **Verdict.** ``adequate`` when the current model passes the noise-floor test; else ``missing_effect`` with the best
   paying candidate as the suggestion (``None`` when none pays: adding more stops paying — say so).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.special import gammaincinv  # chi2.ppf's own formula; scipy.stats costs ~2 s of CLI start-up

from crashdash.errors import CrashDataError
from crashdash.lab.effects import EFFECTS, compatible, parse_model
from crashdash.lab.effects.base import pct as _pct
from crashdash.lab.fitting import LabFit, ProgressCallback, extend_fit, fit_stepwise
from crashdash.lab.iso18571 import ObjectiveRating, iso18571_rating
from crashdash.lab.measured import LabData, prepare
from crashdash.pulse import ProcessedPulse

RESOLUTION_NRMSE: float = 0.004
"""The lab's resolution r [-]: nrmse a perfect model still shows on a clean synthetic test (measured ≈ 0.02–0.1 % for
grid and filter discretisation; 0.4 % leaves room for detector lag, sub-sample contact and filtered ringing)."""
CONFIDENCE: float = 0.99
"""Quantile of the χ² noise-floor test."""
BAND_SIGMAS: float = 3.0
"""Half-width of the noise band in units of the floor."""
CANNOT_PAY_ROUNDS: int = 8
"""Most rounds per start of a candidate that cannot pay whatever it fits (:func:`cannot_pay`): its fit only tells
how little it explains (one of its starts is the effect at its near-neutral values, about the current model)."""


@dataclass(frozen=True)
class Evidence:
    """Where and how the current model misses the measurement (all on the lab grid, times from contact).

    Attributes
    ----------
    t_s : time [s]
    residual_mps2 : model − measured acceleration (both filtered) [m/s²]
    band_mps2 : half-width of the noise band (± this is consistent with noise) [m/s²]
    out_of_band_s : (start, end) windows where the residual leaves the band [s]
    measured_crush_m, measured_velocity_mps : the test's crush [m] and velocity [m/s] on the grid
    measured_force_n : measured contact force m·(−a) [N]
    model_crush_m, model_force_n : the model's crush [m] and force m·(−a_model) (filtered modelled measurement) [N]
    """

    t_s: NDArray[np.float64]
    residual_mps2: NDArray[np.float64]
    band_mps2: float
    out_of_band_s: tuple[tuple[float, float], ...]
    measured_crush_m: NDArray[np.float64]
    measured_velocity_mps: NDArray[np.float64]
    measured_force_n: NDArray[np.float64]
    model_crush_m: NDArray[np.float64]
    model_force_n: NDArray[np.float64]


@dataclass(frozen=True)
class Candidate:
    """One effect added to the current model and refitted.

    Attributes
    ----------
    effect : effect name
    model : the composite's model string
    nrmse : Core II error of the composite [-]
    window_nrmse : error over the lab window [-]
    improvement : fraction of the current squared misfit it removes, 1 − RSS₁/RSS₀ [-]; ≤ 0 when the optimiser found
        no fit better than the current model (a local minimum of the extended model)
    delta_bic : ΔBIC against the current model (< 0: pays for its extra parameters) [-]
    pays : ΔBIC < 0
    explanation : plain-language reason, tied to the evidence
    fit : the fitted composite
    """

    effect: str
    model: str
    nrmse: float
    window_nrmse: float
    improvement: float
    delta_bic: float
    pays: bool
    explanation: str
    fit: LabFit = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The ``candidates`` entries of ``crashdash diagnose --json``."""
        return {"effect": self.effect, "model": self.model, "nrmse": self.nrmse, "improvement": self.improvement,
                "explanation": self.explanation}


@dataclass(frozen=True)
class Diagnosis:
    """Result of :func:`diagnose`.

    Attributes
    ----------
    baseline : the current model, fitted
    adequate : the current model's residual is consistent with the noise floor
    noise_floor_nrmse : the floor √((σ/max|a|)² + r²) [-]
    noise_nrmse : the filtered pre-trigger noise alone, σ/max|a| [-]
    threshold_nrmse : largest window nrmse judged adequate [-]
    effective_samples : N_eff of the lab window [-]
    candidates : best first
    verdict : ``"adequate"`` or ``"missing_effect"``
    suggested_effect : the effect to add (``None`` when adequate or when no candidate pays)
    explanation : plain-language summary of the verdict and of what each effect explains
    rating : ISO/TS 18571 rating of the current model over [contact, measured separation]
    evidence : residual, band and force–deflection data
    data : the measured pulse on the lab grid
    """

    baseline: LabFit
    adequate: bool
    noise_floor_nrmse: float
    noise_nrmse: float
    threshold_nrmse: float
    effective_samples: float
    candidates: tuple[Candidate, ...]
    verdict: Literal["adequate", "missing_effect"]
    suggested_effect: str | None
    explanation: str
    rating: ObjectiveRating
    evidence: Evidence = field(repr=False)
    data: LabData = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The ``crashdash diagnose --json`` object."""
        return {
            "baseline": {"model": self.baseline.model, "nrmse": self.baseline.nrmse, "adequate": self.adequate,
                         # the verdict compares this one (over the lab window) with the noise floor and threshold
                         "window_nrmse": self.baseline.window_nrmse, "iso18571": self.rating.to_dict()},
            "noise_floor_nrmse": self.noise_floor_nrmse,
            "candidates": [c.to_dict() for c in self.candidates],
            "verdict": self.verdict,
            "suggested_effect": self.suggested_effect,
        }


def noise_floor(data: LabData) -> tuple[float, float]:
    """(floor, adequacy threshold) in nrmse units for a measured pulse [-]; see the module notes."""
    floor = math.sqrt(data.noise_floor_nrmse**2 + RESOLUTION_NRMSE**2)
    n_eff = data.effective_samples
    q = float(2.0 * gammaincinv(n_eff / 2.0, CONFIDENCE) / n_eff)  # chi-square quantile, as scipy.stats.chi2.ppf
    return floor, floor * math.sqrt(q)


def is_adequate(data: LabData, fit: LabFit) -> bool:
    """Whether a fit's residual is consistent with the noise floor (window nrmse ≤ threshold)."""
    return fit.window_nrmse <= noise_floor(data)[1]


def cannot_pay(data: LabData, current: LabFit, n_extra_parameters: int) -> bool:
    """Whether no fit of ``n_extra_parameters`` more can pay against ``current``, however well it fits.

    Even a perfect fit (RSS₁ = 0) gives ``ΔBIC ≥ N_eff·ln(r²/(RSS₀/N + r²)) + Δp·ln(N_eff)``: when that bound is
    positive the current misfit is too close to the lab's resolution for Δp more parameters to pay.
    """
    n, n_eff = data.n, data.effective_samples
    r2 = RESOLUTION_NRMSE**2
    return n_eff * math.log(r2 / (current.rss / n + r2)) + n_extra_parameters * math.log(n_eff) > 0.0


def delta_bic(data: LabData, current: LabFit, extended: LabFit) -> float:
    """ΔBIC of ``extended`` against ``current`` with N_eff and the resolution floor (module notes) [-]."""
    n, n_eff = data.n, data.effective_samples
    r2 = RESOLUTION_NRMSE**2
    dp = extended.n_parameters - current.n_parameters
    return float(n_eff * math.log((extended.rss / n + r2) / (current.rss / n + r2)) + dp * math.log(n_eff))


def _runs(mask: NDArray[np.bool_], t: NDArray[np.float64], merge_s: float = 0.005, min_s: float = 0.002):
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return ()
    runs: list[list[float]] = []
    start = prev = idx[0]
    for i in idx[1:]:
        if t[i] - t[prev] > merge_s:
            runs.append([t[start], t[prev]])
            start = i
        prev = i
    runs.append([t[start], t[prev]])
    return tuple((float(a), float(b)) for a, b in runs if b - a >= min_s or len(runs) == 1)


def _measured_kinematics(pulse: ProcessedPulse, t: NDArray[np.float64]):
    return np.interp(t, pulse.time_s, pulse.crush_m), np.interp(t, pulse.time_s, pulse.velocity_mps)


def evidence(data: LabData, fit: LabFit, pulse: ProcessedPulse) -> Evidence:
    """Residual with its noise band and out-of-band windows, residual vs crush/velocity data, force–deflection.

    Parameters
    ----------
    data : measured pulse on the lab grid
    fit : the current model's fit
    pulse : the processed pulse (for the measured crush and velocity)
    """
    floor, _ = noise_floor(data)
    band = BAND_SIGMAS * floor * data.peak_mps2
    r = fit.history.measured_model_mps2 - data.accel_mps2
    crush, vel = _measured_kinematics(pulse, data.t_s)
    return Evidence(
        t_s=data.t_s, residual_mps2=r, band_mps2=band, out_of_band_s=_runs(np.abs(r) > band, data.t_s),
        measured_crush_m=crush, measured_velocity_mps=vel, measured_force_n=-data.mass_kg * data.accel_mps2,
        model_crush_m=fit.history.crush_m, model_force_n=-data.mass_kg * fit.history.measured_model_mps2,
    )


def explain(effect: str, data: LabData, current: LabFit, cand: LabFit, ev: Evidence) -> str:
    """Plain-language reason for a candidate, tied to what the measurement shows (the effect's own words).

    Parameters
    ----------
    effect : the candidate effect
    data : measured pulse on the lab grid
    current : the current model's fit
    cand : the fit with the effect added
    ev : evidence of the current model
    """
    if effect not in EFFECTS:
        raise CrashDataError(f"Unknown effect {effect!r}.")
    gain = f"nrmse {_pct(current.nrmse)} → {_pct(cand.nrmse)}"
    if _explains(1.0 - cand.rss / current.rss if current.rss > 0 else 0.0) == "none":
        # its fitted parameters then mean nothing (often at a bound): do not describe a mechanism the data do not show
        return f"Adding {effect} explains none of the misfit ({gain}): the measurement shows no sign of it."
    return EFFECTS[effect].explain(data, current, cand, ev, gain)


def _explains(improvement: float) -> str:
    # a negative improvement means the optimiser found no fit better than the current model (a local minimum)
    return _pct(improvement) if improvement > 0.0005 else "none"


def diagnose_data(
    data: LabData,
    pulse: ProcessedPulse,
    *,
    base: Sequence[str] = (),
    base_fit: LabFit | None = None,
    candidates: Sequence[str] | None = None,
    progress: ProgressCallback | None = None,
) -> Diagnosis:
    """Diagnose a model on a prepared pulse (see :func:`diagnose`; this form reuses a fit already made).

    Parameters
    ----------
    data : measured pulse on the lab grid (:func:`crashdash.lab.measured.prepare`)
    pulse : the processed pulse it came from
    base : effects of the current model
    base_fit : the current model already fitted to ``data`` (skips refitting)
    candidates : effects to try (default: every library effect that can be added to the model)
    progress : optional callback(message, fraction done)
    """
    eff = parse_model(list(base))
    unknown = [e for e in (candidates or ()) if e not in EFFECTS]
    if unknown:
        raise CrashDataError(f"Unknown effect {unknown[0]!r}; choose from {', '.join(EFFECTS)}.")
    todo = [e for e in (candidates if candidates is not None else EFFECTS) if compatible(e, eff)]
    steps = len(todo) + 1
    if base_fit is None:
        if progress:
            progress(f"fitting {'+'.join(('kelvin', *eff))}", 0.0)
        base_fit = fit_stepwise(data, eff)
    elif base_fit.effects != eff:
        raise CrashDataError(f"The given fit is {base_fit.model}, not the model to diagnose.")
    ev = evidence(data, base_fit, pulse)
    floor, threshold = noise_floor(data)
    adequate = base_fit.window_nrmse <= threshold
    cands: list[Candidate] = []
    for i, name in enumerate(todo, start=1):
        if progress:
            progress(f"trying {name}", i / steps)
        # a candidate that cannot pay, whatever it fits, is not what the verdict turns on: a few rounds tell how
        # little it explains
        rounds = CANNOT_PAY_ROUNDS if cannot_pay(data, base_fit, EFFECTS[name].n_parameters) else 60
        fit = extend_fit(data, base_fit, name, max_nfev=rounds)
        dbic = delta_bic(data, base_fit, fit)
        improvement = 1.0 - fit.rss / base_fit.rss if base_fit.rss > 0 else 0.0
        cands.append(Candidate(effect=name, model=fit.model, nrmse=fit.nrmse, window_nrmse=fit.window_nrmse,
                               improvement=float(improvement), delta_bic=dbic, pays=dbic < 0,
                               explanation=explain(name, data, base_fit, fit, ev), fit=fit))
    cands.sort(key=lambda c: c.delta_bic)
    best = cands[0] if cands else None
    verdict: Literal["adequate", "missing_effect"]
    if adequate:
        verdict, suggestion = "adequate", None
        text = (f"{base_fit.model} is adequate: its residual (nrmse {_pct(base_fit.window_nrmse)} over the window) "
                f"is consistent with the noise floor ({_pct(floor)}; limit {_pct(threshold)}).")
    elif best is not None and best.pays:
        verdict, suggestion = "missing_effect", best.effect
        text = (f"{base_fit.model} misses the test by more than noise (nrmse {_pct(base_fit.window_nrmse)} against a "
                f"floor of {_pct(floor)}). Add {best.effect}: it explains {_pct(best.improvement)} of the misfit. "
                f"{best.explanation}")
    else:
        verdict, suggestion = "missing_effect", None
        text = (f"{base_fit.model} misses the test by more than noise (nrmse {_pct(base_fit.window_nrmse)} against a "
                f"floor of {_pct(floor)}), but no effect in the library pays for its extra parameters: adding more "
                f"stops paying here; what is left is not one of these mechanisms.")
    if cands:
        lines = [f"{c.effect}: explains {_explains(c.improvement)} of the misfit, "
                 f"{'pays' if c.pays else 'does not pay'} for its {EFFECTS[c.effect].n_parameters} parameter(s) "
                 f"(ΔBIC {c.delta_bic:+.1f})" for c in cands]
        text += " Candidates: " + "; ".join(lines) + "."
    core = data.core_mask
    rating = iso18571_rating(data.t_s[core], data.accel_mps2[core], base_fit.history.measured_model_mps2[core])
    if progress:
        progress("done", 1.0)
    return Diagnosis(
        baseline=base_fit, adequate=adequate, noise_floor_nrmse=floor, noise_nrmse=data.noise_floor_nrmse,
        threshold_nrmse=threshold, effective_samples=data.effective_samples, candidates=tuple(cands), verdict=verdict,
        suggested_effect=suggestion, explanation=text, rating=rating, evidence=ev, data=data,
    )


def diagnose(
    pulse: ProcessedPulse,
    base: Sequence[str] | str = (),
    *,
    mass_kg: float | None = None,
    candidates: Sequence[str] | None = None,
    progress: ProgressCallback | None = None,
) -> Diagnosis:
    """Fit the current model to a processed pulse, judge it against the noise floor and rank the missing effects.

    Parameters
    ----------
    pulse : processed pulse (:func:`crashdash.pulse.process_pulse`, CFC route)
    base : the current model: effect names or a model string (``"kelvin"``, ``"kelvin+plastic_unloading"``)
    mass_kg : test mass [kg]; default ``pulse.mass_kg``
    candidates : effects to try (default: every library effect not in the model)
    progress : optional callback(message, fraction done), e.g. for a progress bar

    Returns
    -------
    Diagnosis
    """
    eff = parse_model(base) if isinstance(base, str) else parse_model(list(base))
    data = prepare(pulse, mass_kg=mass_kg)
    return diagnose_data(data, pulse, base=eff, candidates=candidates, progress=progress)
