"""The common result of every impact model (crush, velocity and acceleration histories) and the ζ-input convention.

The normalised functions of a damping ratio (``kelvin_tau_m``, ``maxwell_restitution`` …) take a scalar or an array
and return the same kind: :data:`ZetaLike`, checked by :func:`zeta_array` and returned through :func:`same_kind`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError

ZetaLike = TypeVar("ZetaLike", float, NDArray[np.float64])
"""A damping ratio [-] or an array of them; the ζ functions return a float for a float and an array for an array."""


def zeta_array(zeta: ArrayLike) -> NDArray[np.float64]:
    """The damping ratio(s) as a float array, refused unless finite and ≥ 0.

    Parameters
    ----------
    zeta : damping ratio(s) [-], scalar or array
    """
    z = np.asarray(zeta, dtype=np.float64)
    if not np.all(np.isfinite(z)) or np.any(z < 0):
        raise CrashDataError("zeta must be finite and >= 0 (the damping ratio of a spring-damper cannot be negative).")
    return z


def same_kind(value: NDArray[np.float64], like: ZetaLike) -> ZetaLike:
    """``value`` as a float when the input ``like`` was a scalar, else the array itself.

    Parameters
    ----------
    value : the result, shaped like ``like`` [-]
    like : the ζ input it was computed from [-]
    """
    return cast(ZetaLike, float(value) if np.ndim(like) == 0 else value)


@dataclass(frozen=True)
class Response:
    """Time histories of an impact model in the crush coordinate (ẋ(0) = v0 > 0).

    Attributes
    ----------
    t_s : time since contact [s]
    crush_m : crush x(t) [m]; after separation the vehicle's displacement (free flight)
    velocity_mps : ẋ(t) [m/s]; negative after t_m means rebound
    accel_mps2 : ẍ(t) [m/s²]; negative while decelerating (equals the SAE vehicle acceleration); 0 after separation
    separation_time_s : t_f, when the contact force returns to zero [s]; ``inf`` when it never does
    """

    t_s: NDArray[np.float64]
    crush_m: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    separation_time_s: float

    def __iter__(self):  # unpack like a tuple: x, v, a = response
        return iter((self.crush_m, self.velocity_mps, self.accel_mps2))
