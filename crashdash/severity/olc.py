"""Occupant Load Criterion (Euro NCAP, MPDB protocol; Kübler et al.), from the vehicle's X acceleration.

A virtual occupant first moves freely, at the vehicle's initial speed, until it is 65 mm ahead of its place in the
vehicle (instant t1). It then decelerates uniformly, at OLC, so that at the instant t2 when its speed equals the
vehicle's it has moved 300 mm relative to the vehicle (65 mm free flight + 235 mm restraint). With W(t) = −∫₀ᵗ a dt
(the vehicle's speed lost) and d(t) = ∫₀ᵗ W dt (the free occupant's relative displacement), the two conditions are
OLC·(t2 − t1) = W(t2) and d(t2) − W(t2)·(t2 − t1)/2 = 0.300 m; the second fixes t2 (first root after t1), the first
gives OLC. For a constant deceleration A (vehicle still moving at t2): OLC = A·0.6/0.47.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from crashdash.pulse import cumulative_trapezoid
from crashdash.severity._common import CriterionValue, Limit, as_series, missing
from crashdash.severity._inputs import VehicleInputs
from crashdash.severity.protocols import limit_value
from crashdash.units import G_MPS2

FREE_FLIGHT_M: float = 0.065
"""Free flight of the virtual occupant [m]."""
TOTAL_TRAVEL_M: float = 0.300
"""Total relative travel when its speed equals the vehicle's [m] (65 mm + 235 mm)."""


def olc(t_s: ArrayLike, ax_mps2: ArrayLike) -> tuple[float, float, float] | None:
    """Occupant load criterion of a vehicle X acceleration from its first sample (contact) on.

    Parameters
    ----------
    t_s : sample times [s], strictly increasing, starting at contact
    ax_mps2 : vehicle X acceleration [m/s²], CFC 180; SAE sign (negative while decelerating), or
        deceleration-positive (recognised by the speed lost over the record being negative)

    Returns
    -------
    (OLC [m/s²], t1 [s], t2 [s]), or None when the occupant does not complete the 300 mm within the record
    """
    t, ax = as_series(t_s, ax_mps2, names=("ax_mps2",))
    w = -cumulative_trapezoid(t, ax)
    if w[-1] < 0:  # a deceleration-positive file: the vehicle's speed lost is then +∫a
        w = -w
    d = cumulative_trapezoid(t, w)
    i1 = int(np.searchsorted(d, FREE_FLIGHT_M)) if np.all(np.diff(d) >= 0) else int(np.argmax(d >= FREE_FLIGHT_M))
    if i1 >= d.size or d[i1] < FREE_FLIGHT_M or i1 == 0:
        return None
    f = (FREE_FLIGHT_M - d[i1 - 1]) / (d[i1] - d[i1 - 1])
    t1 = float(t[i1 - 1] + f * (t[i1] - t[i1 - 1]))
    g = d - w * (t - t1) / 2.0 - TOTAL_TRAVEL_M
    after = np.flatnonzero((g >= 0) & (t > t1))
    if after.size == 0:
        return None
    j = int(after[0])
    if t[j - 1] <= t1:
        t2 = float(t[j])
    else:
        f = -g[j - 1] / (g[j] - g[j - 1])
        t2 = float(t[j - 1] + f * (t[j] - t[j - 1]))
    w2 = float(np.interp(t2, t, w))
    return w2 / (t2 - t1), t1, t2


def compute(inp: VehicleInputs) -> tuple[CriterionValue, ...]:
    """OLC from the vehicle X acceleration."""
    label = "OLC (Euro NCAP occupant load criterion)"
    limits = (Limit("Euro NCAP MPDB modifier: no penalty up to", limit_value("euroncap", "olc_g",
                                                                             role="modifier_start")),
              Limit("Euro NCAP MPDB modifier: full penalty from", limit_value("euroncap", "olc_g",
                                                                             role="modifier_full")))
    if inp.x is None:
        return (missing("olc_g", label, "g", "OLC needs a vehicle X acceleration channel; the file has none.",
                        limits),)
    t, ax, _, _ = inp.from_start()
    r = olc(t, ax)
    if r is None:
        return (missing("olc_g", label, "g", "OLC: the virtual occupant does not complete its 300 mm travel "
                        "within the record.", limits),)
    value = r[0] / G_MPS2
    return (CriterionValue(key="olc_g", label=label, value=value, unit="g", channels=(inp.x.name,), cfc=inp.x.cfc,
                           window_s=(r[1], r[2]), limits=limits,
                           details={"t1_s": r[1], "t2_s": r[2], "free_flight_m": FREE_FLIGHT_M,
                                    "total_travel_m": TOTAL_TRAVEL_M}),)
