"""The one result type of a model run: :class:`ModelHistory` (crush, velocity, acceleration, contact … over time).

Every model run of the lab returns it: the batched simulation (rows of a batch), the modelled measurement a fit
compares with the test, a fitted model's history, a what-if prediction and the truth of a hidden-effect case. It
unpacks like a tuple, ``x, v, a, touching = history``, and gives the kinematic figures C, t_m, t_f and COR.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from crashdash.pulse import first_stop


OPTIONAL_OUTPUTS: tuple[str, ...] = ("engine_accel_mps2", "engine_travel_m")
"""Histories only some models have: the names an effect may record (:attr:`Mechanics.outputs`)."""


class Kinematics(NamedTuple):
    """C, t_m, separation time and COR of a history (``None`` for what does not occur on its grid)."""

    max_crush_m: float | None
    time_of_max_crush_s: float | None
    separation_time_s: float | None
    restitution: float | None


def kinematics(t_s: NDArray[np.float64], x: NDArray[np.float64], v: NDArray[np.float64],
               touching: NDArray[np.bool_], v0_mps: float) -> Kinematics:
    """C, t_m, separation time and COR of a model history.

    Parameters
    ----------
    t_s : grid from contact [s]
    x, v : crush [m], velocity [m/s] of the body
    touching : whether the front is in contact with the barrier
    v0_mps : impact speed [m/s]

    Returns
    -------
    Kinematics (C [m], t_m [s], t_f [s], COR [-]) with ``None`` for what does not occur on the grid; t_m is
    :func:`crashdash.pulse.first_stop`, C the largest crush up to it
    """
    stop = first_stop(t_s, v)
    if stop is None:
        return Kinematics(None, None, None, None)
    t_m = stop.time_s
    crush = float(np.max(x[: stop.sample + 1]))
    free = np.flatnonzero(~touching & (t_s > t_m))
    if free.size == 0:
        return Kinematics(crush, t_m, None, None)
    s = int(free[0])
    return Kinematics(crush, t_m, float(t_s[s]), float(max(0.0, -v[s]) / v0_mps))


@dataclass(frozen=True)
class ModelHistory:
    """A model's histories on a uniform grid from contact (t = 0: the model's contact, or the detected one for a
    modelled measurement). Arrays are (n,) for one run, (B, n) for a batch (``t_s`` is always (n,)).

    Attributes
    ----------
    t_s : time since contact [s]
    crush_m, velocity_mps : crush [m] and velocity [m/s] of the body (the sensor's mass)
    accel_mps2 : physical body acceleration [m/s²] (unfiltered, no sensor offset); < 0 while decelerating
    touching : whether the front is in contact with the barrier
    v0_mps : impact speed [m/s]
    measured_model_mps2 : what the sensor reads [m/s²]: for a modelled measurement
        (:func:`crashdash.lab.simulate.model_measurement`) with the effects of the sensor and the same CFC filter as
        the test it is compared with; for a bare simulation the physical acceleration itself
    contact_force_n : total force of the barrier on the vehicle [N], ≥ 0 (positive in compression): the front's
        spring + damper, plus what other masses press on it (an engine striking through its stack)
    engine_accel_mps2 : acceleration of the engine mass [m/s²] (``None`` without ``second_mass``)
    engine_travel_m : travel of the engine mass since contact [m] (``None`` without ``second_mass``)
    """

    t_s: NDArray[np.float64]
    crush_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    touching: NDArray[np.bool_]
    v0_mps: float
    measured_model_mps2: NDArray[np.float64] = field(repr=False)
    contact_force_n: NDArray[np.float64] | None = field(default=None, repr=False)
    engine_accel_mps2: NDArray[np.float64] | None = field(default=None, repr=False)
    engine_travel_m: NDArray[np.float64] | None = field(default=None, repr=False)

    def __iter__(self) -> Iterator[NDArray]:
        """Unpack like a tuple: ``x, v, a, touching = history``."""
        return iter((self.crush_m, self.velocity_mps, self.accel_mps2, self.touching))

    @property
    def batch_size(self) -> int | None:
        """Rows of a batch, ``None`` for a single run."""
        return None if self.crush_m.ndim == 1 else int(self.crush_m.shape[0])

    def row(self, i: int) -> ModelHistory:
        """Row ``i`` of a batch as a single history."""
        if self.batch_size is None:
            raise ValueError("a single history has no rows")

        def pick(a: NDArray | None) -> NDArray | None:
            return None if a is None else a[i]

        return replace(self, crush_m=self.crush_m[i], velocity_mps=self.velocity_mps[i],
                       accel_mps2=self.accel_mps2[i], touching=self.touching[i],
                       measured_model_mps2=self.measured_model_mps2[i], contact_force_n=pick(self.contact_force_n),
                       engine_accel_mps2=pick(self.engine_accel_mps2), engine_travel_m=pick(self.engine_travel_m))

    @functools.cached_property
    def kinematics(self) -> Kinematics:
        """C, t_m, t_f and COR of a single history (:func:`kinematics`)."""
        if self.batch_size is not None:
            raise ValueError("kinematics of a batch: take a row first")
        return kinematics(self.t_s, self.crush_m, self.velocity_mps, self.touching, self.v0_mps)

    @property
    def max_crush_m(self) -> float | None:
        """Model C [m] (``None`` when the body never stops on the grid)."""
        return self.kinematics.max_crush_m

    @property
    def time_of_max_crush_s(self) -> float | None:
        """Model t_m [s]."""
        return self.kinematics.time_of_max_crush_s
