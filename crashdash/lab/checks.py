"""Second measurements that check a fitted model: the barrier's load cells and the engine's accelerometer.

The fit sees only the body accelerometer. Where the test also measured the total barrier force (load-cell wall) or
the engine's X acceleration, the fitted model predicts both without having seen them: its contact force (front plus
engine stack, :attr:`~crashdash.lab.history.ModelHistory.contact_force_n`) and, with ``second_mass``, its engine
acceleration. Each is filtered with the test's CFC class, like the measurement, and compared over the contact window
[contact, measured separation]: ``nrmse`` = RMS(model − measured) / max|measured|. A good body fit with a poor
engine match says the mass fraction, gap or mount the fit found are not the car's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from crashdash.lab.fitting import LabFit
from crashdash.lab.measured import LabData
from crashdash.lab.simulate import filter_rows
from crashdash.models.scoring import nrmse


@dataclass(frozen=True)
class SecondMeasurement:
    """A fitted model's prediction of a channel it was not fitted to, against the measurement.

    Attributes
    ----------
    quantity : ``"barrier_force"`` or ``"engine_accel"``
    channel : the measured channel's name (the engine channel; ``"barrier"`` for the summed load cells)
    t_s : lab grid from contact [s]
    measured : the measured channel on the grid [N or m/s²]
    model : the model's prediction, filtered like the measurement [N or m/s²]
    nrmse : RMS(model − measured)/max|measured| over [contact, measured separation] [-]
    peak_ratio : max|model| / max|measured| over that window [-]
    """

    quantity: str
    channel: str
    t_s: NDArray[np.float64] = field(repr=False)
    measured: NDArray[np.float64] = field(repr=False)
    model: NDArray[np.float64] = field(repr=False)
    nrmse: float
    peak_ratio: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-able figures (no histories)."""
        return {"quantity": self.quantity, "channel": self.channel, "nrmse": self.nrmse,
                "peak_ratio": self.peak_ratio}


def _compare(data: LabData, quantity: str, channel: str, measured: NDArray[np.float64],
             model: NDArray[np.float64]) -> SecondMeasurement | None:
    filtered = filter_rows(model[None, :], dt_s=data.dt_s, cfc=data.cfc)[0] if data.cfc is not None else model
    core = data.core_mask
    if not np.any(np.abs(measured[core]) > 0):
        return None
    peak = float(np.max(np.abs(measured[core])))
    return SecondMeasurement(quantity=quantity, channel=channel, t_s=data.t_s, measured=measured, model=filtered,
                             nrmse=nrmse(filtered[core], measured[core]),
                             peak_ratio=float(np.max(np.abs(filtered[core]))) / peak)


def barrier_check(data: LabData, fit: LabFit) -> SecondMeasurement | None:
    """The model's contact force against the measured total barrier force; ``None`` without load cells.

    Parameters
    ----------
    data : the measured pulse on the lab grid (with ``barrier_force_n``)
    fit : a fitted model
    """
    if data.barrier_force_n is None or fit.history.contact_force_n is None:
        return None
    return _compare(data, "barrier_force", "barrier", data.barrier_force_n, fit.history.contact_force_n)


def engine_check(data: LabData, fit: LabFit) -> SecondMeasurement | None:
    """The ``second_mass`` model's engine acceleration against the measured engine channel; ``None`` when the test
    has no engine channel or the model no engine.

    Parameters
    ----------
    data : the measured pulse on the lab grid (with ``engine_accel_mps2``)
    fit : a fitted model with ``second_mass``
    """
    if data.engine_accel_mps2 is None or fit.history.engine_accel_mps2 is None:
        return None
    return _compare(data, "engine_accel", data.engine_channel or "engine", data.engine_accel_mps2,
                    fit.history.engine_accel_mps2)


CHECK_KEYS: tuple[str, ...] = ("barrier_check", "engine_check")
"""Keys of :func:`checks_dict` (``diagnose --json``, ``fit --json``, batch ``diagnosis.*``)."""


def checks_dict(data: LabData, fit: LabFit) -> dict[str, dict[str, Any] | None]:
    """Both second measurements of a fitted model as JSON: ``barrier_check`` and ``engine_check``, each ``None``
    where the test (or the model) has no such channel.

    Parameters
    ----------
    data : the measured pulse on the lab grid
    fit : a fitted model
    """
    found = (barrier_check(data, fit), engine_check(data, fit))
    return {key: None if check is None else check.to_dict() for key, check in zip(CHECK_KEYS, found, strict=True)}
