"""The one simulation of a restrained occupant with effects (velocity-Verlet on the vehicle pulse).

The occupant's forward travel relative to the vehicle d obeys d'' = −R − a_vehicle (d(0) = 0, ḋ(0) = 0 at contact)
with R = R_belt + Σ stages (:class:`~crashdash.occupant_lab.effects.base.Restraint`; a stage, e.g. an airbag,
pulls max(k·(d − gap) + c·ḋ, 0) while d > gap). The belt pulls
R_belt = max(ω²·(e − p) + c·ḋ, 0) while its stretch e = d − δ(t) > 0, capped at R_max: while capped the belt pays
out webbing, its set p grows to e − (R_max − c·ḋ)/ω², so it unloads elastically from the new set. The paper's model
(δ constant, c = 0, R_max = ∞, no extra pulls) is checked against its exact solution
(:func:`crashdash.models.occupant.simulate_occupant`) in the tests.

The step is velocity-Verlet with the pull at the half-step velocity (explicit; second order for the elastic belt),
:data:`STEP_S`, on the vehicle pulse taken linear between samples. A step in which the belt or a stage engages or
lets go is split at that instant (located linearly in the step), so the jump of a damped restraint's pull at
engagement lands where it happens: the response is smooth in the parameters, which a fit needs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError, require_positive
from crashdash.occupant_lab.effects import effects_of
from crashdash.occupant_lab.effects.base import OccupantRun, Restraint

STEP_S: float = 0.0005
"""Integration step of the occupant simulation [s]."""


def restraint_of(parameters: Mapping[str, float], effects: Iterable[str] = ()) -> Restraint:
    """The restraint of one parameter set: the base (``slack_m``, ``restraint_hz``) configured by ``effects``.

    Parameters
    ----------
    parameters : name → value [SI] of the base and of every effect named
    effects : effect names (registry keys)
    """
    try:
        slack, freq = float(parameters["slack_m"]), float(parameters["restraint_hz"])
    except KeyError as exc:
        raise CrashDataError(f"The occupant model needs slack_m and restraint_hz; {exc.args[0]} is missing.") from None
    require_positive(slack_m=slack, restraint_hz=freq)
    restraint = Restraint(slack, freq)
    for effect in effects_of(effects):
        missing = [p.name for p in effect.parameters if p.name not in parameters]
        if missing:
            raise CrashDataError(f"The {effect.title} needs {', '.join(missing)}: give a value for each.")
        bad = [p.name for p in effect.parameters if not math.isfinite(float(parameters[p.name]))
               or not p.lower <= float(parameters[p.name]) <= p.upper]
        if bad:
            p = next(q for q in effect.parameters if q.name == bad[0])
            raise CrashDataError(f"{p.description} must lie between {p.lower:g} and {p.upper:g} {p.unit}, got "
                                 f"{parameters[p.name]!r}.")
        effect.configure(restraint, parameters)
    return restraint


def simulate_restraint(t_s: NDArray[np.float64], vehicle_accel_mps2: NDArray[np.float64],
                       parameters: Mapping[str, float], effects: Iterable[str] = (), *,
                       step_s: float = STEP_S) -> OccupantRun:
    """The occupant on a grid of ``step_s`` from ``t_s[0]`` (its start with the vehicle) to ``t_s[-1]``.

    Parameters
    ----------
    t_s : vehicle pulse times [s], strictly increasing
    vehicle_accel_mps2 : vehicle acceleration, SAE sign [m/s²]
    parameters : name → value [SI] (``slack_m`` [m], ``restraint_hz`` [Hz] and each effect's)
    effects : effect names (registry keys)
    step_s : integration step [s], > 0

    Returns
    -------
    OccupantRun on the grid t_s[0] + k·step_s (:meth:`~crashdash.occupant_lab.effects.base.OccupantRun.accel_at`
    reads the acceleration at other times)
    """
    require_positive(step_s=step_s)
    t = np.asarray(t_s, dtype=np.float64)
    av_in = np.asarray(vehicle_accel_mps2, dtype=np.float64)
    if t.ndim != 1 or t.shape != av_in.shape or t.size < 2:
        raise CrashDataError("The occupant simulation needs a vehicle pulse of at least 2 samples, times and "
                             "accelerations of the same length.")
    restraint = restraint_of(parameters, effects)
    t0, t1 = float(t[0]), float(t[-1])
    n = max(2, int(math.ceil((t1 - t0) / step_s)) + 1)
    grid = t0 + step_s * np.arange(n, dtype=np.float64)
    av = np.interp(grid, t, av_in).tolist()
    k, c, cap = restraint.omega**2, restraint.damping_per_s, restraint.cap_mps2
    slack = restraint.slack_at(step_s * np.arange(n, dtype=np.float64)).tolist()
    stages = [(st.gap_m, st.stiffness_per_s2, st.damping_per_s) for st in restraint.stages]
    gaps = [g for g, _, _ in stages]
    h, half = step_s, 0.5 * step_s
    out_r, out_b, out_d, out_w = [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n
    out_mean = [0.0] * (n - 1)  # the occupant's mean acceleration over each step (its impulse / h)

    def pull(e: float, d: float, w: float, p: float, belt_on: bool, on: tuple[bool, ...]
             ) -> tuple[float, float, float]:
        """(total pull, belt pull, pay-out) with the belt and each stage engaged as flagged."""
        belt = 0.0
        if belt_on:
            r = k * (e - p) + c * w
            if r > cap:  # the limiter pays out webbing so that the pull stays at the plateau
                belt, p = cap, e - (cap - c * w) / k
            elif r > 0.0:
                belt = r
        total = belt
        for (g, ks, cs), engaged in zip(stages, on):
            if engaged:
                q = ks * (d - g) + cs * w
                if q > 0.0:
                    total += q
        return total, belt, p

    d, w, p = 0.0, 0.0, 0.0
    belt_on, on = -slack[0] > 0.0, tuple(0.0 > g for g in gaps)
    r, b, p = pull(-slack[0], d, w, p, belt_on, on)
    for i in range(n - 1):
        out_r[i], out_b[i], out_d[i], out_w[i] = r, b, d, w
        a0, a1 = av[i], av[i + 1]
        wh = w + half * (-r - a0)
        dn = d + h * wh
        e1 = dn - slack[i + 1]
        new_belt, new_on = e1 > 0.0, (tuple([dn > g for g in gaps]) if gaps else ())
        if new_belt == belt_on and new_on == on:
            # nothing engages or lets go: pull(e1, dn, wh, p, belt_on, on) written out (the same operations in the
            # same order, so the same numbers), since this branch is nearly every step of every fit's simulations
            r_start = r
            b = 0.0
            if belt_on:
                r = k * (e1 - p) + c * wh
                if r > cap:
                    b, p = cap, e1 - (cap - c * wh) / k
                elif r > 0.0:
                    b = r
            r = b
            if stages:
                for (g, ks, cs), engaged in zip(stages, on):
                    if engaged:
                        q = ks * (dn - g) + cs * wh
                        if q > 0.0:
                            r += q
            d, w = dn, wh + half * (-r - a1)
            out_mean[i] = -0.5 * (r_start + r)
            continue
        # the belt or a stage engages or lets go inside the step: split the step at the (linearly located)
        # instant, so that the pull's jump (the damping's c·ḋ at engagement) falls where it happens, not at a grid
        # point: the response is then smooth in the parameters (no ripple of grid-phase minima for the fit)
        e0 = d - slack[i]
        events = [(e0 / (e0 - e1), -1)] if new_belt != belt_on and e0 != e1 else []
        events += [((d - g) / (d - dn), j) for j, g in enumerate(gaps) if on[j] != new_on[j] and d != dn]
        frac, which = min(events) if events else (0.5, -2)
        frac = min(max(frac, 1e-9), 1.0 - 1e-9)
        h1, h2 = frac * h, (1.0 - frac) * h
        am, sm = a0 + frac * (a1 - a0), slack[i] + frac * (slack[i + 1] - slack[i])
        r_start = r
        wh1 = w + 0.5 * h1 * (-r - a0)
        d1 = d + h1 * wh1
        r_left, _, p = pull(d1 - sm, d1, wh1, p, belt_on, on)
        w1 = wh1 + 0.5 * h1 * (-r_left - am)
        if which == -1:
            belt_on = not belt_on
        elif which >= 0:
            on = tuple(not f if j == which else f for j, f in enumerate(on))
        r_right, _, p = pull(d1 - sm, d1, w1, p, belt_on, on)
        wh2 = w1 + 0.5 * h2 * (-r_right - am)
        d = d1 + h2 * wh2
        e1 = d - slack[i + 1]
        belt_on, on = e1 > 0.0, (tuple([d > g for g in gaps]) if gaps else ())
        r, b, p = pull(e1, d, wh2, p, belt_on, on)
        w = wh2 + 0.5 * h2 * (-r - a1)
        out_mean[i] = -(h1 * (r_start + r_left) + h2 * (r_right + r)) / (2.0 * h)
    out_r[n - 1], out_b[n - 1], out_d[n - 1], out_w[n - 1] = r, b, d, w
    return OccupantRun(grid, -np.asarray(out_r), np.asarray(out_d), np.asarray(out_w), np.asarray(out_b),
                       np.asarray(out_mean))


__all__ = ["STEP_S", "restraint_of", "simulate_restraint"]
