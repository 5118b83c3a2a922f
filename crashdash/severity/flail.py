"""Occupant Impact Velocity (OIV) and Occupant Ridedown Acceleration (ORA): the flail-space model of NCHRP Report 350
(section A5.3) and AASHTO MASH (2016, section A5.2.2).

An unrestrained occupant, free of the vehicle, moves relative to it in x and y independently: its relative velocity
is −∫a dt per axis and its relative displacement the integral of that. It strikes the interior when it has moved
0.6 m longitudinally or 0.3 m laterally, whichever comes first (instant T). OIV is each relative velocity component
at T (the larger component is the headline ``oiv_mps``); ORA is the largest 10 ms moving average of each vehicle
acceleration component after T (the larger is ``ora_g``). The basic flail-space model ignores yaw.
"""

from __future__ import annotations

import numpy as np

from crashdash.pulse import cumulative_trapezoid
from crashdash.severity._common import CriterionValue, Limit, as_series, missing, window_average
from crashdash.severity._inputs import VehicleInputs
from crashdash.severity.protocols import limit_value
from crashdash.severity.thiv import first_reach, value_at
from crashdash.units import G_MPS2

FLAIL_X_M: float = 0.6
"""Longitudinal flail distance [m] (NCHRP 350, MASH)."""
FLAIL_Y_M: float = 0.3
"""Lateral flail distance [m]."""
ORA_WINDOW_S: float = 0.010
"""ORA moving-average window [s]."""
OIV_LIMITS: tuple[Limit, ...] = (Limit("MASH preferred", limit_value("mash", "oiv_mps", role="preferred")),
                                 Limit("MASH maximum", limit_value("mash", "oiv_mps", role="maximum")))
"""MASH (2016) occupant impact velocity limits per component [m/s] (NCHRP 350: 9 and 12 m/s)."""
ORA_LIMITS: tuple[Limit, ...] = (Limit("MASH preferred", limit_value("mash", "ora_g", role="preferred")),
                                 Limit("MASH maximum", limit_value("mash", "ora_g", role="maximum")))
"""MASH (2016) occupant ridedown acceleration limits per component [g] (NCHRP 350: 15 and 20 g)."""


def _verdict(value: float, limits: tuple[Limit, ...]) -> str:
    preferred, maximum = limits[0].value, limits[1].value
    if value <= preferred:
        return "within preferred"
    return "within maximum" if value <= maximum else "above maximum"


def flail_space(t_s: np.ndarray, ax_mps2: np.ndarray, ay_mps2: np.ndarray | None = None) -> dict[str, float] | None:
    """OIV and ORA components of the flail-space model, from the first sample (contact) on.

    Parameters
    ----------
    t_s : sample times [s], strictly increasing, starting at contact
    ax_mps2, ay_mps2 : vehicle accelerations [m/s²] (CFC 180); ay None: zero

    Returns
    -------
    dict with ``impact_time_s``, ``impact_side``, ``oiv_x_mps``, ``oiv_y_mps`` (magnitudes), ``ora_x_g``,
    ``ora_y_g`` (magnitudes, None when the record ends within 10 ms of T) and their window starts; None when the
    occupant never reaches the flail-space surfaces in the record
    """
    t, ax, ay = as_series(t_s, ax_mps2, ay_mps2, names=("ax_mps2", "ay_mps2"))
    ay = np.zeros_like(ax) if ay is None else ay
    vx, vy = -cumulative_trapezoid(t, ax), -cumulative_trapezoid(t, ay)
    x, y = cumulative_trapezoid(t, vx), cumulative_trapezoid(t, vy)
    hit = first_reach(t, x, y, FLAIL_X_M, FLAIL_Y_M)
    if hit is None:
        return None
    time, side, pos = hit
    out: dict = {"impact_time_s": time, "impact_side": side, "oiv_x_mps": abs(value_at(vx, pos)),
                 "oiv_y_mps": abs(value_at(vy, pos))}
    for name, a in (("x", ax), ("y", ay)):
        if t[-1] - time < ORA_WINDOW_S:
            out[f"ora_{name}_g"], out[f"ora_{name}_start_s"] = None, None
            continue
        ts, mean = window_average(t, a, ORA_WINDOW_S)
        keep = ts >= time
        i = int(np.argmax(np.abs(mean[keep])))
        out[f"ora_{name}_g"] = float(abs(mean[keep][i]) / G_MPS2)
        out[f"ora_{name}_start_s"] = float(ts[keep][i])
    return out


def compute(inp: VehicleInputs) -> tuple[CriterionValue, ...]:
    """OIV and ORA from the vehicle accelerometers."""
    oiv_label, ora_label = "OIV (flail space, NCHRP 350 / MASH)", "ORA (flail space, NCHRP 350 / MASH)"
    if inp.x is None:
        reason = "OIV and ORA need a vehicle X acceleration channel; the file has none."
        return (missing("oiv_mps", oiv_label, "m/s", reason, OIV_LIMITS),
                missing("ora_g", ora_label, "g", reason, ORA_LIMITS))
    t, ax, (ay,), names = inp.from_start("y")
    r = flail_space(t, ax, ay)
    if r is None:
        reason = (f"OIV and ORA: the occupant does not reach the flail-space surfaces ({FLAIL_X_M} m forward, "
                  f"{FLAIL_Y_M} m sideways) within the record (it ends at {t[-1]:.3f} s).")
        return (missing("oiv_mps", oiv_label, "m/s", reason, OIV_LIMITS),
                missing("ora_g", ora_label, "g", reason, ORA_LIMITS))
    oiv = max(r["oiv_x_mps"], r["oiv_y_mps"])
    warn = ("OIV/ORA: lateral component taken as zero (the file has no vehicle Y channel).",) if ay is None else ()
    oiv_v = CriterionValue(key="oiv_mps", label=oiv_label, value=oiv, unit="m/s", channels=names, cfc=inp.x.cfc,
                           time_s=r["impact_time_s"], limits=OIV_LIMITS, classification=_verdict(oiv, OIV_LIMITS),
                           details={"oiv_x_mps": r["oiv_x_mps"], "oiv_y_mps": r["oiv_y_mps"],
                                    "impact_side": r["impact_side"], "flail_x_m": FLAIL_X_M,
                                    "flail_y_m": FLAIL_Y_M}, warnings=warn)
    ora_parts = [(r[f"ora_{a}_g"], r[f"ora_{a}_start_s"], a) for a in "xy" if r[f"ora_{a}_g"] is not None]
    if not ora_parts:
        ora_v = missing("ora_g", ora_label, "g", "ORA: the record ends less than 10 ms after the occupant impact.",
                        ORA_LIMITS)
    else:
        value, start, axis = max(ora_parts)
        ora_v = CriterionValue(key="ora_g", label=ora_label, value=value, unit="g", channels=names, cfc=inp.x.cfc,
                               window_s=(start, start + ORA_WINDOW_S), time_s=start, limits=ORA_LIMITS,
                               classification=_verdict(value, ORA_LIMITS),
                               details={"ora_x_g": r["ora_x_g"], "ora_y_g": r["ora_y_g"], "axis": axis,
                                        "window_s": ORA_WINDOW_S})
    return oiv_v, ora_v
