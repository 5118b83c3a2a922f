"""The paper's occupant model held against the measured dummy: misfit, identified restraint, candidate effects.

Model (relative coordinate e = d − δ, d the occupant's forward travel relative to the vehicle, δ the slack):
e'' = −R − a_vehicle, occupant acceleration a_occ = −R (SAE sign), with the restraint's pull per unit occupant mass

* **paper** (Pawlus et al., section 4; :func:`crashdash.models.occupant.simulate_occupant`): R = ω²·max(e, 0),
  ω = 2πf;
* **restraint_damping** (belt-webbing hysteresis, airbag venting): R = max(ω²e + 2ζω·ė, 0) while e > 0;
* **force_limiter** (load-limiting belt retractor): R = ω²(e − p) capped at R_max; while capped the belt pays out
  (p grows) and it unloads elastically from the new set p (elastic–perfectly-plastic).

The loop is the vehicle model lab's (:mod:`crashdash.lab.diagnose`): the paper model at the default δ and f, then
δ and f fitted to the measured chest X (CFC 180), then each candidate effect added and refitted and ranked by
ΔBIC = N_eff·ln((RSS₁/N + r²)/(RSS₀/N + r²)) + Δp·ln(N_eff), N_eff = 2·ENBW·T; the best paying candidate is added and
the rest tried again on top of it, until none pays. The simulation is a velocity-Verlet step of 0.25 ms on the
vehicle pulse taken linear between samples (checked against the paper model's exact solution in the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError, require_positive
from crashdash.filters import cfc_frequency_response
from crashdash.models.occupant import occupant_severity
from crashdash.units import G_MPS2

STEP_S: float = 0.0005
"""Integration step of the restraint models [s]."""
RESOLUTION_NRMSE: float = 0.004
"""Resolution r of the ranking, as the vehicle lab's (:data:`crashdash.lab.diagnose.RESOLUTION_NRMSE`) [-]."""

EFFECTS: dict[str, dict[str, Any]] = {
    "restraint_damping": {"parameter": "damping_ratio", "bounds": (0.0, 3.0), "start": 0.3, "neutral": 0.0,
                          "what": "restraint damping (belt hysteresis, airbag venting): R = ω²e + 2ζωė"},
    "force_limiter": {"parameter": "limit_g", "bounds": (3.0, 200.0), "start": None, "neutral": 200.0,
                      "what": "belt force limiter: the restraint force plateaus at R_max and the belt pays out"},
}
"""Candidate occupant effects, registered in one place: the parameter each adds, its bounds, its start (None: just
below the current model's peak) and its neutral value (the effect switched off)."""
BASE_BOUNDS: dict[str, tuple[float, float]] = {"slack_m": (0.005, 1.0), "restraint_hz": (1.0, 60.0)}
"""Bounds of the paper model's parameters in a fit."""


def simulate_restraint(t_s: NDArray[np.float64], vehicle_accel_mps2: NDArray[np.float64], *, slack_m: float,
                       restraint_hz: float, damping_ratio: float = 0.0, limit_g: float | None = None,
                       step_s: float = STEP_S) -> NDArray[np.float64]:
    """Occupant acceleration (SAE sign) of the restraint model on the samples ``t_s``.

    Parameters
    ----------
    t_s : sample times [s], strictly increasing; the occupant starts with the vehicle at t_s[0]
    vehicle_accel_mps2 : vehicle acceleration, SAE sign [m/s²]
    slack_m : slack δ [m], > 0
    restraint_hz : restraint natural frequency f [Hz], > 0
    damping_ratio : restraint damping ratio ζ [-], ≥ 0
    limit_g : force-limiter plateau R_max [g], > 0, or None for no limiter
    step_s : integration step [s], > 0
    """
    require_positive(slack_m=slack_m, restraint_hz=restraint_hz, step_s=step_s)
    if not (math.isfinite(damping_ratio) and damping_ratio >= 0):
        raise CrashDataError(f"damping_ratio must be a finite number >= 0, got {damping_ratio!r}.")
    if limit_g is not None:
        require_positive(limit_g=limit_g)
    t0, t1 = float(t_s[0]), float(t_s[-1])
    n = max(2, int(math.ceil((t1 - t0) / step_s)) + 1)
    grid = t0 + step_s * np.arange(n)
    av = np.interp(grid, t_s, vehicle_accel_mps2).tolist()
    om = 2.0 * math.pi * restraint_hz
    k, c = om * om, 2.0 * damping_ratio * om
    cap = math.inf if limit_g is None else limit_g * G_MPS2
    h, half = step_s, 0.5 * step_s
    e, w, p = -float(slack_m), 0.0, 0.0
    out = [0.0] * n

    def pull(e: float, w: float, p: float) -> tuple[float, float]:
        if e <= 0.0:
            return 0.0, p
        r = k * (e - p) + c * w
        if r > cap:  # the limiter pays out webbing so that the pull stays at the plateau
            return cap, e - (cap - c * w) / k
        return (r if r > 0.0 else 0.0), p

    r, p = pull(e, w, p)
    for i in range(n - 1):
        out[i] = -r
        w_half = w + half * (-r - av[i])
        e = e + h * w_half
        r, p = pull(e, w_half, p)
        w = w_half + half * (-r - av[i + 1])
    out[n - 1] = -r
    return np.interp(t_s, grid, np.asarray(out))


@dataclass(frozen=True)
class Candidate:
    """One occupant effect added to the current model and refitted.

    Attributes
    ----------
    effect : effect name (a key of :data:`EFFECTS`)
    nrmse : error against the measured chest X over the window [-]
    delta_bic : ΔBIC against the model it was added to (< 0: it pays)
    parameters : all fitted parameters of the extended model
    """

    effect: str
    nrmse: float
    delta_bic: float
    parameters: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (the ``candidates`` entries)."""
        return {"effect": self.effect, "nrmse": self.nrmse, "delta_bic": self.delta_bic, "pays": self.delta_bic < 0,
                "parameters": dict(self.parameters)}


@dataclass(frozen=True)
class OccupantVsDummy:
    """The occupant models against one dummy's chest X.

    Attributes
    ----------
    position, vehicle : the dummy
    chest_channel, pulse_channel : channels compared and driving the model
    window_s : comparison window, file time base [s]
    default_slack_m, default_restraint_hz : the paper model's δ and f
    paper_model_nrmse : the paper model at the defaults against the measured chest X [-]
    fitted : δ, f fitted (paper model) and its nrmse
    candidates : each effect added to the fitted model, best (lowest ΔBIC) first
    steps : the loop: model after each added effect, with its nrmse (first: the fitted paper model)
    a0_paper_g : the paper's formula a0 = ESW·DAF at the defaults [g]; None when the pulse has no t_m or C
    a0_formula_fitted_g : the same formula with the fitted δ, f [g]
    a0_fitted_g : peak deceleration of the fitted paper model's response [g]
    a0_best_g : peak deceleration of the loop's final model [g]
    chest_3ms_g, chest_x_peak_g : measured: chest 3 ms clip (resultant) [g], peak chest X deceleration [g]
    notes : one line each
    t_s, measured_mps2, paper_mps2, fitted_mps2, best_mps2 : curves on the window for the figure
    """

    position: str
    vehicle: str
    chest_channel: str
    pulse_channel: str
    window_s: tuple[float, float]
    default_slack_m: float
    default_restraint_hz: float
    paper_model_nrmse: float
    fitted: dict[str, float]
    candidates: tuple[Candidate, ...]
    steps: tuple[dict[str, Any], ...]
    a0_paper_g: float | None
    a0_formula_fitted_g: float | None
    a0_fitted_g: float
    a0_best_g: float
    chest_3ms_g: float | None
    chest_x_peak_g: float
    notes: tuple[str, ...] = ()
    t_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)
    measured_mps2: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)
    paper_mps2: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)
    fitted_mps2: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)
    best_mps2: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (the ``occupant_vs_dummy`` entries)."""
        return {
            "position": self.position, "vehicle": self.vehicle, "chest_channel": self.chest_channel,
            "pulse_channel": self.pulse_channel, "window_s": list(self.window_s),
            "default_slack_m": self.default_slack_m, "default_restraint_hz": self.default_restraint_hz,
            "paper_model_nrmse": self.paper_model_nrmse, "fitted": dict(self.fitted),
            "candidates": [c.to_dict() for c in self.candidates], "steps": [dict(s) for s in self.steps],
            "a0_paper_g": self.a0_paper_g, "a0_formula_fitted_g": self.a0_formula_fitted_g,
            "a0_fitted_g": self.a0_fitted_g, "a0_best_g": self.a0_best_g, "chest_3ms_g": self.chest_3ms_g,
            "chest_x_peak_g": self.chest_x_peak_g, "notes": list(self.notes),
        }


def effective_samples(cfc: int | None, fs_hz: float, duration_s: float, n: int) -> float:
    """N_eff = 2·ENBW·T of filtered data (ENBW = ∫|H|² df of the CFC filter), capped at the sample count."""
    if cfc is None:
        return float(n)
    f = np.linspace(0.0, fs_hz / 2.0, 4001)
    enbw = float(np.trapezoid(cfc_frequency_response(f, fs_hz=fs_hz, cfc=cfc) ** 2, f))
    return float(min(n, max(2.0, 2.0 * enbw * duration_s)))


class _Problem:
    """Measured chest X on the window and the vehicle pulse driving the models (both SAE, m/s²)."""

    def __init__(self, t: NDArray[np.float64], vehicle: NDArray[np.float64], chest: NDArray[np.float64],
                 window: NDArray[np.bool_], n_eff: float) -> None:
        last = int(np.flatnonzero(window)[-1]) + 1  # the models run only as far as the window
        self.t, self.vehicle, self.chest, self.window = t[:last], vehicle[:last], chest[:last], window[:last]
        self.measured = chest[:last][self.window]
        self.scale = float(np.max(np.abs(self.measured)))
        self.n = int(window.sum())
        self.n_eff = n_eff

    def response(self, params: dict[str, float]) -> NDArray[np.float64]:
        return simulate_restraint(self.t, self.vehicle, **params)

    def residual(self, params: dict[str, float]) -> NDArray[np.float64]:
        return (self.response(params)[self.window] - self.measured) / self.scale

    def nrmse(self, params: dict[str, float]) -> float:
        return float(np.sqrt(np.mean(self.residual(params) ** 2)))

    def delta_bic(self, rss0: float, rss1: float, dp: int) -> float:
        r2 = RESOLUTION_NRMSE**2
        return float(self.n_eff * math.log((rss1 / self.n + r2) / (rss0 / self.n + r2)) + dp * math.log(self.n_eff))


def _fit(problem: _Problem, names: list[str], bounds: list[tuple[float, float]], starts: list[list[float]],
         fixed: dict[str, float] | None = None) -> tuple[dict[str, float], float]:
    """Least squares over ``names`` from each start; (best parameters, its RSS in units of max|measured|²)."""
    from scipy.optimize import least_squares

    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    best: tuple[dict[str, float], float] | None = None
    for x0 in starts:
        x0a = np.clip(np.asarray(x0, dtype=np.float64), lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))

        def fun(x: NDArray[np.float64]) -> NDArray[np.float64]:
            return problem.residual({**(fixed or {}), **dict(zip(names, x.tolist()))})

        sol = least_squares(fun, x0a, bounds=(lo, hi), x_scale=np.maximum(np.abs(x0a), 1e-3), diff_step=1e-3,
                            max_nfev=40, xtol=1e-5, ftol=1e-7)
        params = {**(fixed or {}), **dict(zip(names, sol.x.tolist()))}
        rss = float(np.sum(sol.fun**2))
        if best is None or rss < best[1]:
            best = (params, rss)
    assert best is not None
    return best


def _a0_formula(v0_mps: float | None, crush_m: float | None, tm_s: float | None, slack_m: float,
                restraint_hz: float) -> float | None:
    if not (v0_mps and crush_m and tm_s) or v0_mps <= 0 or crush_m <= 0 or tm_s <= 0:
        return None
    return occupant_severity(v0_mps=v0_mps, crush_m=crush_m, tm_s=tm_s, slack_m=slack_m,
                             restraint_hz=restraint_hz).a0_g


def occupant_vs_dummy(t_s: NDArray[np.float64], vehicle_accel_mps2: NDArray[np.float64],
                      chest_t_s: NDArray[np.float64], chest_x_mps2: NDArray[np.float64], *, position: str,
                      vehicle: str = "", chest_channel: str = "", pulse_channel: str = "", slack_m: float = 0.3,
                      restraint_hz: float = 7.0, v0_mps: float | None = None, crush_m: float | None = None,
                      tm_s: float | None = None, chest_3ms_g: float | None = None, chest_cfc: int | None = 180,
                      start_s: float = 0.0) -> OccupantVsDummy:
    """Compare the paper's occupant model with a dummy's chest X, identify the restraint and rank the effects.

    Length: one fit loop (the paper model at its defaults, the fitted restraint, then the effects added one at a
    time while they pay) whose steps share the windowed problem and the running fit.

    Parameters
    ----------
    t_s, vehicle_accel_mps2 : the vehicle pulse driving the model, file time base [s], SAE sign [m/s²]
    chest_t_s, chest_x_mps2 : the dummy's chest X acceleration (CFC 180), SAE sign [m/s²]
    position, vehicle, chest_channel, pulse_channel : labels [-]
    slack_m, restraint_hz : the paper model's default δ [m] and f [Hz], > 0
    v0_mps, crush_m, tm_s : impact speed [m/s], maximum dynamic crush [m] and its time [s] for the paper's a0
        formula; None when unknown (then ``a0_paper_g`` is None, with a note)
    chest_3ms_g : measured chest 3 ms clip [g], or None
    chest_cfc : class the chest channel was filtered with [Hz] (for N_eff)
    start_s : contact instant, file time base [s]: the occupant starts with the vehicle there
    """
    require_positive(slack_m=slack_m, restraint_hz=restraint_hz)
    keep = t_s >= start_s
    t, av = t_s[keep], vehicle_accel_mps2[keep]
    if t.size < 10:
        raise CrashDataError("The vehicle pulse has fewer than 10 samples after contact: nothing to drive the "
                             "occupant model with.")
    chest = np.interp(t, chest_t_s, chest_x_mps2)
    notes: list[str] = []
    if np.max(chest) > -np.min(chest):
        notes.append("The chest X reads mostly positive: it is taken as SAE J211 (+X forward) all the same; "
                     "check the sensor's sign if the fit is poor.")
    i_peak = int(np.argmin(chest))
    peak = -float(chest[i_peak])
    if peak <= 0:
        raise CrashDataError(f"The chest X of the {position} shows no deceleration after contact: nothing to fit.")
    after = np.flatnonzero((np.arange(t.size) > i_peak) & (np.abs(chest) < 0.1 * peak))
    t_end = float(t[after[0]]) + 0.02 if after.size else float(t[-1])
    window = t <= min(t_end, float(t[-1]))
    fs = (t.size - 1) / (t[-1] - t[0])
    problem = _Problem(t, av, chest, window, effective_samples(chest_cfc, fs, float(t[window][-1] - t[0]),
                                                               int(window.sum())))
    default = {"slack_m": float(slack_m), "restraint_hz": float(restraint_hz)}
    paper_nrmse = problem.nrmse(default)
    names = ["slack_m", "restraint_hz"]
    bounds = [BASE_BOUNDS[n] for n in names]
    starts = [[slack_m, restraint_hz]] + [[d, f] for d in (0.05, 0.15, 0.3) for f in (8.0, 15.0, 25.0)]
    starts = _best_starts(problem, names, starts, keep_n=3)
    fitted, rss_fit = _fit(problem, names, bounds, starts)
    fitted_nrmse = math.sqrt(rss_fit / problem.n)

    def extend(current: dict[str, float], effect: str) -> tuple[dict[str, float], float]:
        spec = EFFECTS[effect]
        pname = spec["parameter"]
        if spec["start"] is not None:
            start = spec["start"]
        else:  # a plateau just below the current model's peak, so that it acts from the first step
            start = 0.8 * float(-problem.response(current)[problem.window].min()) / G_MPS2
        ext_names = list(current) if pname in current else list(current) + [pname]
        ext_bounds = [BASE_BOUNDS.get(n) or EFFECTS[_effect_of(n)]["bounds"] for n in ext_names]
        # two starts: the effect's own, and its neutral value (the current model itself), so an extended model is
        # never fitted worse than the model it extends
        return _fit(problem, ext_names, ext_bounds, [[current.get(n, start) for n in ext_names],
                                                     [current.get(n, spec["neutral"]) for n in ext_names]])

    current, rss_cur = dict(fitted), rss_fit
    steps: list[dict[str, Any]] = [{"model": "paper (fitted δ, f)", "nrmse": fitted_nrmse, "parameters": dict(fitted)}]
    first_round: list[Candidate] = []
    remaining = list(EFFECTS)
    added: list[str] = []
    while remaining:
        round_c = []
        for effect in remaining:
            params, rss = extend(current, effect)
            round_c.append(Candidate(effect=effect, nrmse=math.sqrt(rss / problem.n),
                                     delta_bic=problem.delta_bic(rss_cur, rss, 1), parameters=params))
        round_c.sort(key=lambda c: c.delta_bic)
        if not first_round:
            first_round = round_c
        best = round_c[0]
        if best.delta_bic >= 0:
            notes.append(f"Adding {', '.join(c.effect for c in round_c)} to the "
                         f"{' + '.join(['paper'] + added)} model does not pay (ΔBIC ≥ 0): the loop stops.")
            break
        added.append(best.effect)
        current, rss_cur = dict(best.parameters), best.nrmse**2 * problem.n
        steps.append({"model": " + ".join(["paper"] + added), "nrmse": best.nrmse, "delta_bic": best.delta_bic,
                      "parameters": dict(current)})
        remaining.remove(best.effect)
    paper_resp, fitted_resp, best_resp = (problem.response(default), problem.response(fitted),
                                          problem.response(current))
    w = problem.window
    a0_paper = _a0_formula(v0_mps, crush_m, tm_s, slack_m, restraint_hz)
    if a0_paper is None:
        notes.append("a0 by the paper's formula (ESW·DAF) needs the impact speed, the maximum dynamic crush C and "
                     "its time t_m of the vehicle pulse; this pulse has none (the vehicle does not stop in the "
                     "record, e.g. a car-to-car test).")
    return OccupantVsDummy(
        position=position, vehicle=vehicle, chest_channel=chest_channel, pulse_channel=pulse_channel,
        window_s=(float(t[0]), float(t[window][-1])), default_slack_m=float(slack_m),
        default_restraint_hz=float(restraint_hz), paper_model_nrmse=paper_nrmse,
        fitted={"slack_m": fitted["slack_m"], "restraint_hz": fitted["restraint_hz"], "nrmse": fitted_nrmse},
        candidates=tuple(first_round), steps=tuple(steps), a0_paper_g=a0_paper,
        a0_formula_fitted_g=_a0_formula(v0_mps, crush_m, tm_s, fitted["slack_m"], fitted["restraint_hz"]),
        a0_fitted_g=float(-fitted_resp[w].min() / G_MPS2), a0_best_g=float(-best_resp[w].min() / G_MPS2),
        chest_3ms_g=chest_3ms_g, chest_x_peak_g=peak / G_MPS2, notes=tuple(notes),
        t_s=problem.t[w], measured_mps2=problem.measured, paper_mps2=paper_resp[w], fitted_mps2=fitted_resp[w],
        best_mps2=best_resp[w])


def _effect_of(parameter: str) -> str:
    return next(name for name, spec in EFFECTS.items() if spec["parameter"] == parameter)


def _best_starts(problem: _Problem, names: list[str], starts: list[list[float]], keep_n: int) -> list[list[float]]:
    """The ``keep_n`` starts with the lowest misfit (the first, the defaults, always kept)."""
    scored = sorted(starts[1:], key=lambda x: problem.nrmse(dict(zip(names, x))))
    return [starts[0]] + scored[: keep_n - 1]
