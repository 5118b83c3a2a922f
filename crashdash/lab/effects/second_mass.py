"""Second mass: the engine/powertrain on compliant mounts, striking the barrier after a gap."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from crashdash.lab.effects.base import (
    Array,
    Effect,
    Mechanics,
    Parameter,
    Params,
    crush_scale_m,
    harder_onset_crush_m,
    pct,
)

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.lab.diagnose import Evidence
    from crashdash.lab.fitting import LabFit
    from crashdash.lab.measured import LabData

ENGINE_MOUNT_DAMPING_RATIO: float = 0.3
"""Damping ratio of the engine mounts (rubber/hydro mounts, typically 0.1–0.5); fixed so the effect adds three
parameters, not four."""


class SecondMass(Effect):
    """A fraction μ of the test mass is an engine (m₂ = μ·m) on mounts k_m = (2π f_m)²·m₂, c_m = 2ζ_m·√(k_m·m₂).

    The body (m₁ = m − m₂, carrying the sensor) feels the mount force ``F_m = k_m·(x₂ − x) + c_m·(ẋ₂ − ẋ)``; the
    engine feels −F_m. After travelling ``gap_m`` the engine strikes the barrier and stops (perfectly plastic; the
    barrier cannot pull it back).
    """

    name = "second_mass"
    title = "Second mass (engine/powertrain)"
    parameters = (
        Parameter("mass_fraction", "-", 0.02, 0.4, 0.2, None, "linear",
                  "engine/powertrain mass / test mass (the body carries the rest and the sensor)", step=0.05),
        Parameter("gap_m", "m", 0.01, 2.0, 0.3, None, "linear", "engine travel until it strikes the barrier",
                  step=0.05),
        Parameter("mount_hz", "Hz", 2.0, 60.0, 12.0, None, "log", "engine-mount natural frequency √(k_m/m₂)/2π"),
    )
    in_the_car = ("The engine and powertrain are a second lumped mass on compliant mounts. After the front has "
                  "crushed by the gap the engine strikes the barrier and stops (plastic impact); the body then loads "
                  "the stopped engine through its mounts.")
    in_the_data = ("A second peak or shoulder in the pulse once the crush reaches the gap; before it the body is "
                   "lighter (a steeper start) and the mount rings; the residual is a bump that begins at a fixed "
                   "crush.")
    near_neutral = {"mass_fraction": 0.02, "gap_m": 2.0, "mount_hz": 60.0}

    def configure(self, mech: Mechanics, params: Params) -> None:
        mu = params["mass_fraction"]
        m1 = (1.0 - mu) * mech.mass_kg
        m2 = mu * mech.mass_kg
        km = (2.0 * math.pi * params["mount_hz"]) ** 2 * m2
        cm = 2.0 * ENGINE_MOUNT_DAMPING_RATIO * np.sqrt(km * m2)
        gap = params["gap_m"]
        inv_m1 = 1.0 / m1
        mech.body_mass_kg = m1
        i = mech.add_states(0.0, mech.v0_mps)  # engine position and velocity

        def term(st: Array, d: Array, fs: Array, a1: Array) -> Array:
            x2, v2 = st[i], st[i + 1]
            fm = km * (x2 - st[0]) + cm * (v2 - st[1])  # force of the engine on the body, forward positive
            a2 = -fm / m2
            stopped = (x2 >= gap) & (v2 <= 0.0)
            d[i] = v2
            d[i + 1] = np.where(stopped, np.minimum(a2, 0.0), a2)
            return a1 + fm * inv_m1

        def strike(state: Array) -> Array:  # the barrier stops the engine at the gap
            x2, v2 = state[i], state[i + 1]
            hit = x2 >= gap
            if hit.any():
                state[i] = np.where(hit & (v2 > 0.0), gap, x2)
                state[i + 1] = np.where(hit, np.minimum(v2, 0.0), v2)
            return state

        mech.terms.append(term)
        mech.after_step.append(strike)
        mech.outputs["engine_accel_mps2"] = lambda d, st: d[i + 1]
        mech.free_flight_is_final = False

    def starts(self, data: LabData, current: LabFit | None) -> list[dict[str, float]]:
        crush = crush_scale_m(data)
        generic = [{"mass_fraction": 0.2, "gap_m": g * crush, "mount_hz": 12.0} for g in (0.35, 0.65)]
        onset = harder_onset_crush_m(data, current)  # the engine engages where the test decelerates harder
        if onset is None:
            return generic
        return [{"mass_fraction": 0.2, "gap_m": float(np.clip(onset, 0.1 * crush, 0.9 * crush)), "mount_hz": 12.0}]

    def explain(self, data: LabData, current: LabFit, candidate: LabFit, evidence: Evidence, gain: str) -> str:
        p = candidate.parameters
        behind = data.accel_mps2 - current.history.measured_model_mps2  # < 0 where the test decelerates harder
        j = int(np.argmin(behind))
        crush_at = float(evidence.measured_crush_m[j])
        return (f"The test decelerates harder than the model around {1e3 * data.t_s[j]:.0f} ms (crush "
                f"{crush_at:.2f} m): a second peak that starts at a fixed crush, as when the engine "
                f"({pct(p['mass_fraction'])} of the mass) strikes the barrier after {p['gap_m']:.2f} m and loads the "
                f"body through its mounts ({p['mount_hz']:.0f} Hz; {gain}).")


EFFECT = SecondMass()
