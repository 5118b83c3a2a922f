"""The common result of every impact model: crush, velocity and acceleration histories."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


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
