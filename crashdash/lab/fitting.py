"""Fitting composite models to a measured pulse: bounded least squares, warm-started steps, the starts side by side.

A fit minimises the residual (modelled measurement − processed measurement) / max|measured| over the lab window
(:mod:`crashdash.lab.measured`) with ``scipy.optimize.least_squares`` (trust-region reflective). Log-scaled
parameters are fitted as their logarithm; each parameter's step scale is its own (:meth:`Parameter.step_scale`).
Every residual is run together with its forward-difference Jacobian rows in one batched model run, and the starts
of an integrated model run side by side (:class:`~crashdash.lab.lockstep.Lockstep`), one run per round for all; a
start that cannot catch the best one any more is stopped (:class:`_Pruner`), and integrated fits stop at the
relative tolerance :data:`ODE_FTOL` that what the lab reads from them needs.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from crashdash.errors import CrashDataError
from crashdash.lab.effects import EFFECTS, KELVIN_PARAMETERS, model_name, model_parameters, parse_model, uses_ode
from crashdash.lab.history import ModelHistory
from crashdash.lab.lockstep import Lockstep, RowRunner, Stopped
from crashdash.lab.measured import LabData, nrmse_on_window, prepare
from crashdash.lab.simulate import model_measurement, modelled_measurement
from crashdash.pulse import ProcessedPulse

FIT_TOLERANCE: float = 1e-5
"""Relative tolerance of the least-squares fits: xtol, and ftol of the closed-form models (whose evaluations cost
about 0.1 ms, so their fits run to this)."""
ODE_FTOL: float = 1e-3
"""ftol of the integrated models: a fit stops when a step removes less than 0.1 % of the remaining squared misfit.
What the lab reads from a fit depends on the misfit relatively: nrmse = √(RSS/N) moves by half the relative change of
RSS (0.05 % of itself, e.g. 10 % → 10.005 %), ΔBIC by N_eff·ΔRSS/(RSS + N·r²) ≤ N_eff·10⁻³ (0.01–0.03 on the hidden
cases, against decisions at ΔBIC < 0 whose margins are tens). The steps stopped this way are the tail where a fit
crawls along a valley: 20–40 % of an integrated fit's model runs at 10⁻⁵ (``benchmarks/bench_lab.py``)."""
SHIFT_AT_BOUND: float = 0.99
"""A contact shift beyond this fraction of its bound counts as at the bound [-] (see :func:`extend_fit`)."""

PRUNE_WINDOW: int = 3
"""Rounds over which a losing start's recent rate of improvement is taken (:class:`_Pruner`)."""

ProgressCallback = Callable[[str, float], None]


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
    history : the fitted model's histories on the lab grid (``measured_model_mps2``: what the sensor would read)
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


class FitProblem:
    """One composite on one measured pulse: its free parameters (internal → SI) and batched residuals.

    Parameters
    ----------
    data : the measured pulse on the lab grid
    effects : the composite's effects (library order)
    fixed : parameters held at a value [SI]
    """

    def __init__(self, data: LabData, effects: tuple[str, ...], fixed: Mapping[str, float] | None = None):
        self.data = data
        self.effects = effects
        self.params = model_parameters(effects)
        self.fixed = {**{p.name: p.default for p in self.params if not p.fitted}, **dict(fixed or {})}
        self.free = [p for p in self.params if p.name not in self.fixed]
        self.n_eval = 0

    def external(self, u_batch: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        out = {p.name: np.asarray(p.to_external(u_batch[:, i]), dtype=np.float64) for i, p in enumerate(self.free)}
        bsz = u_batch.shape[0]
        for name, value in self.fixed.items():
            out[name] = np.full(bsz, float(value))
        return out

    def measurement(self, u_batch: NDArray[np.float64]) -> ModelHistory:
        d = self.data
        return model_measurement(self.effects, self.external(u_batch), dt_s=d.dt_s, n_out=d.n, v0_mps=d.v0_mps,
                                 mass_kg=d.mass_kg, cfc=d.cfc)

    def residual_batch(self, u_batch: NDArray[np.float64]) -> NDArray[np.float64]:
        self.n_eval += u_batch.shape[0]
        d = self.data
        meas = modelled_measurement(self.effects, self.external(u_batch), dt_s=d.dt_s, n_out=d.n, v0_mps=d.v0_mps,
                                    mass_kg=d.mass_kg, cfc=d.cfc)
        return (meas - self.data.accel_mps2[None, :]) / self.data.peak_mps2

    def start_vector(self, start: Mapping[str, float]) -> NDArray[np.float64]:
        return np.array([p.to_internal(p.clip(float(start.get(p.name, p.default)))) for p in self.free])


class BatchedJacobian:
    """Residual and forward-difference Jacobian of one least-squares solve, computed in one batched run.

    A simulation costs about the same for one parameter set as for a handful (the time loop dominates, not the batch
    width), so every residual is run together with the difference rows of its Jacobian: when the optimiser accepts
    the point and asks for its Jacobian, it is already there (the numbers a separate batched run would give).

    Parameters
    ----------
    run : residual rows of a batch (:meth:`FitProblem.residual_batch`, or a :class:`Lockstep` request)
    upper : upper bounds (internal units); a step that would cross one goes backwards
    steps : forward-difference steps (internal units)
    """

    def __init__(self, run: RowRunner, upper: NDArray[np.float64], steps: NDArray[np.float64]):
        self._run = run
        self._upper = upper
        self._steps = steps
        self._cache: tuple[bytes, NDArray[np.float64], NDArray[np.float64]] | None = None
        self.best: tuple[float, NDArray[np.float64], NDArray[np.float64]] | None = None
        """(cost, point, residual) of the lowest-cost point evaluated so far."""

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
        cost = float(r0 @ r0)
        if self.best is None or cost < self.best[0]:
            self.best = (cost, u.copy(), r0)
        return r0, jac

    def fun(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(u)[0]

    def jac(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._evaluate(u)[1]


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


def effect_starts(effect: str, data: LabData, current: LabFit | None = None) -> list[dict[str, float]]:
    """Starting values of one effect's parameters (the effect's own :meth:`~crashdash.lab.effects.base.Effect.starts`).

    Parameters
    ----------
    effect : effect name
    data : the measured pulse on the lab grid
    current : the current model's fit, whose residual can place the start
    """
    if effect not in EFFECTS:
        raise CrashDataError(f"Unknown effect {effect!r}; choose from {', '.join(EFFECTS)}.")
    return EFFECTS[effect].starts(data, current)


class _Pruner:
    """The judge of starts fitted side by side (:class:`Lockstep`): stops a start that cannot catch the best one.

    After every round each start's best cost so far is kept. A start behind the best (the lowest cost any start has
    reached) is stopped when, even if it kept the largest rate at which it improved over its last
    :data:`PRUNE_WINDOW` rounds for every round it has left (``max_rounds``), it would still be behind: a
    least-squares fit's gains shrink as it converges, so that projection is optimistic. The best start is never
    stopped, so the fit's result is unchanged unless a stopped start would have overtaken it after a late burst
    of progress; what it saves is the slowest losing start setting the number of rounds for all.
    """

    def __init__(self, max_rounds: int):
        self.max_rounds = max_rounds
        self.best: dict[int, list[float]] = {}  # start → its best cost after each of its rounds

    def __call__(self, rows: dict[int, NDArray[np.float64]]) -> set[int]:
        for i, r in rows.items():
            cost = float(r[0] @ r[0])  # the first row of a request is the point itself (BatchedJacobian)
            hist = self.best.setdefault(i, [])
            hist.append(min(cost, hist[-1]) if hist else cost)
        leader = min(h[-1] for h in self.best.values())
        stop = set()
        for i in rows:
            hist = self.best[i]
            if hist[-1] <= leader or len(hist) <= PRUNE_WINDOW:
                continue
            rate = (hist[-1 - PRUNE_WINDOW] - hist[-1]) / PRUNE_WINDOW
            if hist[-1] - rate * (self.max_rounds - len(hist)) > leader:
                stop.add(i)
        return stop


def _solve_all(problem: FitProblem, starts: Sequence[Mapping[str, float]],
               max_nfev: int) -> tuple[float, NDArray[np.float64]]:
    """Fit from every start (side by side for integrated models); the best one's RSS and internal parameters."""
    lower = np.array([p.to_internal(p.lower) if p.scale == "log" else p.lower for p in problem.free])
    upper = np.array([p.to_internal(p.upper) if p.scale == "log" else p.upper for p in problem.free])
    ftol = ODE_FTOL if uses_ode(problem.effects) else FIT_TOLERANCE

    def solve(run: RowRunner, u0: NDArray[np.float64], scale: NDArray[np.float64]) -> Any:
        ev = BatchedJacobian(run, upper, 1e-3 * scale)
        try:
            return least_squares(ev.fun, u0, jac=ev.jac, bounds=(lower, upper), x_scale=scale, method="trf",
                                 max_nfev=max_nfev, ftol=ftol, xtol=FIT_TOLERANCE, gtol=1e-8)
        except Stopped:  # it could not catch the best start: its best point so far is what it leaves
            assert ev.best is not None
            return SimpleNamespace(x=ev.best[1], fun=ev.best[2])

    tasks = []
    for start in starts:
        u0 = problem.start_vector(start)
        scale = np.array([p.step_scale(float(p.to_external(u0[i]))) for i, p in enumerate(problem.free)])
        tasks.append(functools.partial(solve, u0=u0, scale=scale))
    if len(tasks) > 1 and uses_ode(problem.effects):
        # integrated models: the starts side by side, one simulation per round for all of them
        results = Lockstep(problem.residual_batch, _Pruner(max_nfev)).run(tasks)
    else:
        # the closed form costs per parameter set: nothing to gain from batching the starts
        results = [task(problem.residual_batch) for task in tasks]
    best: tuple[float, NDArray[np.float64]] | None = None
    for res in results:
        cost = float(np.sum(res.fun**2))
        if best is None or cost < best[0]:
            best = (cost, res.x)
    assert best is not None
    return best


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
    data : measured pulse prepared by :func:`crashdash.lab.measured.prepare`
    effects : effect names added to the Kelvin base
    starts : starting points (name → SI value; missing names take the parameter default); each is fitted and the
        best kept. Default: :func:`kelvin_starts`
    fixed : parameters held at a value instead of fitted [SI]
    max_nfev : most iterations per start

    Returns
    -------
    LabFit
    """
    eff = parse_model(list(effects))
    problem = FitProblem(data, eff, fixed)
    if starts is None:
        starts = kelvin_starts(data)
    if not starts:
        raise CrashDataError("fit_composite needs at least one starting point (or none given, for the defaults).")
    rss, u = _solve_all(problem, starts, max_nfev)
    hist = replace(problem.measurement(u[None, :]).row(0), t_s=data.t_s)
    values = {name: float(val[0]) for name, val in problem.external(u[None, :]).items()}
    params = {p.name: values[p.name] for p in problem.params}
    kin = hist.kinematics
    return LabFit(
        model=model_name(eff), effects=eff, parameters=params,
        nrmse=nrmse_on_window(data, hist.measured_model_mps2),
        window_nrmse=float(math.sqrt(rss / data.n)), rss=rss, n_parameters=len(problem.free), history=hist,
        max_crush_m=kin.max_crush_m, time_of_max_crush_s=kin.time_of_max_crush_s,
        separation_time_s=kin.separation_time_s, restitution=kin.restitution, n_evaluations=problem.n_eval,
    )


def extend_fit(data: LabData, current: LabFit, effect: str, *, max_nfev: int = 60) -> LabFit:
    """Fit ``current`` plus one more effect, starting from the current fit and the effect's starting values.

    Parameters
    ----------
    data : measured pulse on the lab grid
    current : the fitted current model
    effect : effect to add
    max_nfev : most iterations per start
    """
    if effect in current.effects:
        raise CrashDataError(f"{effect} is already in the model {current.model}.")
    effects = (*current.effects, effect)
    parse_model(list(effects))  # refuses effects that cannot be combined
    starts = [{**current.parameters, **s} for s in effect_starts(effect, data, current)]
    shift = next(p for p in KELVIN_PARAMETERS if p.name == "contact_shift_s")
    if not shift.lower * SHIFT_AT_BOUND < current.parameters[shift.name] < shift.upper * SHIFT_AT_BOUND:
        # a contact shift at its bound is the current model imitating a missing effect (a progressive stiffness
        # moves the peak later): the same starts again from the detected contact, where the effect can take over
        starts += [{**s, shift.name: 0.0} for s in starts]
    # the effect's (near-)neutral values reproduce the current model, so a fit from there makes the composite never
    # worse than what it extends (when the other starts all end in worse local minima)
    neutral = {**current.parameters, **EFFECTS[effect].near_neutral}
    if uses_ode(effects):
        # integrated: that start runs beside the others from the first round (a start costs rows, not rounds)
        return fit_composite(data, effects, starts=[*starts, neutral], max_nfev=max_nfev)
    fit = fit_composite(data, effects, starts=starts, max_nfev=max_nfev)
    if fit.rss > current.rss:  # the closed form costs per start: the neutral one only when needed
        fit = fit_composite(data, effects, starts=[neutral], max_nfev=max_nfev)
    return fit


def fit_stepwise(data: LabData, effects: Sequence[str], progress: ProgressCallback | None = None) -> LabFit:
    """Fit Kelvin, then add the effects one at a time in library order (each step warm-started from the previous).

    Parameters
    ----------
    data : measured pulse on the lab grid
    effects : effect names
    progress : optional callback(message, fraction done)
    """
    return fit_steps(data, effects, progress)[-1]


def fit_steps(data: LabData, effects: Sequence[str], progress: ProgressCallback | None = None) -> tuple[LabFit, ...]:
    """Every step of :func:`fit_stepwise`: Kelvin, then each effect added in library order.

    Parameters
    ----------
    data : measured pulse on the lab grid
    effects : effect names
    progress : optional callback(message, fraction done)
    """
    eff = list(parse_model(list(effects)))
    total = len(eff) + 1
    if progress:
        progress("fitting kelvin", 0.0)
    steps = [fit_composite(data, ())]
    for i, name in enumerate(eff, start=1):
        if progress:
            progress(f"adding {name}", i / total)
        steps.append(extend_fit(data, steps[-1], name))
    if progress:
        progress("done", 1.0)
    return tuple(steps)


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
    return fit_stepwise(prepare(pulse, mass_kg=mass_kg), eff)
