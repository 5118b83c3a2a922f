"""The common result of every impact model (crush, velocity and acceleration histories) and the ζ-input convention.

The normalised functions of a damping ratio (``kelvin_tau_m``, ``maxwell_restitution`` …) take a scalar or an array
and return the same kind: :data:`ZetaLike`, checked by :func:`zeta_array` and returned through :func:`same_kind`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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


FreeResponse = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]
"""The closed form of a model while in contact: ``t_s -> (x, ẋ, ẍ)`` for 0 ≤ t ≤ t_f [s -> m, m/s, m/s²]."""


def contact_response(t_s: ArrayLike, *, v0_mps: float, separation_time_s: float, free: FreeResponse) -> Response:
    """A model's :class:`Response` on any time axis, from its closed form during contact.

    Before contact (t < 0) the vehicle moves at v0 (x = v0·t, no force); from contact to separation t_f the model's
    closed form ``free``; after t_f it flies free at its rebound velocity (a = 0: the barrier cannot pull).

    Parameters
    ----------
    t_s : time since contact [s]
    v0_mps : impact speed [m/s]
    separation_time_s : t_f [s]; ``inf`` when the model never separates
    free : the closed form during contact, evaluated on t clipped to [0, t_f] [s -> m, m/s, m/s²]
    """
    t = np.asarray(t_s, dtype=np.float64)
    t_f = separation_time_s
    x, v, a = free(np.clip(t, 0.0, t_f))
    before, after = t < 0.0, t > t_f
    x = np.where(before, v0_mps * t, x)
    v = np.where(before, v0_mps, v)
    a = np.where(before | after, 0.0, a)
    if math.isfinite(t_f):
        x = np.where(after, x + v * (t - t_f), x)
    return Response(t_s=t, crush_m=x, velocity_mps=v, accel_mps2=a, separation_time_s=t_f)

