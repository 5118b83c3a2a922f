"""The one scoring of a model against a measured pulse: the contact window, the model filtered as the measurement
was, and the normalised RMS error.

Used by the least-squares fits (:mod:`crashdash.models.fit`), the live slider trials (:mod:`crashdash.live`) and
through them the report, so a trial at a fit's parameters shows the fit's own NRMSE.

- Window: the contact phase [contact, end], end = the measured separation t_f, or the end of the record when the
  pulse does not separate in it (:func:`window_end_s`, :func:`contact_window`). The model lab compares over the same
  window extended into free flight (``window_end_s(..., free_flight=LAB_FREE_FLIGHT)``), where a sensor offset or a
  late bump shows, and reports its NRMSE over the contact window itself.
- The measurement is CFC filtered, which rounds the step a damped Kelvin pulse has at contact and spreads it a few ms
  ahead of contact. The model acceleration is therefore passed through the same filter
  (:func:`crashdash.filters.cfc_filter`, same class and sample rate), evaluated over the window widened by
  :data:`FILTER_MARGIN_S` each side so the filter's start-up falls outside the window.
- ``nrmse`` = RMS(model − measured) / max|measured| over the window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError, require_positive
from crashdash.filters import cfc_filter
from crashdash.models.base import ModelFn

FILTER_MARGIN_S: float = 0.030
"""The model is evaluated and filtered from this long before contact to this long after the window [s]."""


@dataclass(frozen=True)
class FreeFlight:
    """How far a comparison window reaches past the contact phase into free flight.

    With a measured separation t_f the window ends at t_f + max(``fraction``·t_f, ``minimum_s``); without one (the
    pulse does not separate in the record) at ``tm_factor``·t_m + ``minimum_s`` (t_m: measured time of maximum
    crush), or at the end of the record when there is no t_m either. Never past the end of the record.

    Attributes
    ----------
    fraction : margin after t_f as a fraction of t_f [-]
    minimum_s : the smallest margin after t_f, and the margin after ``tm_factor``·t_m [s]
    tm_factor : without a separation, the window reaches this many times t_m [-]
    """

    fraction: float
    minimum_s: float
    tm_factor: float


LAB_FREE_FLIGHT: FreeFlight = FreeFlight(fraction=0.3, minimum_s=0.030, tm_factor=2.5)
"""The model lab's window: [0, t_f + max(0.3·t_f, 30 ms)], or [0, 2.5·t_m + 30 ms] without a separation."""


def window_end_s(t_s: ArrayLike, separation_time_s: float | None, *, free_flight: FreeFlight | None = None,
                 time_of_max_crush_s: float | None = None) -> float:
    """End of the comparison window [s]: the measured separation t_f (or the last sample time when there is none),
    extended into free flight by ``free_flight`` when given.

    Parameters
    ----------
    t_s : sample times relative to contact [s], increasing
    separation_time_s : measured t_f [s], or None when the pulse does not separate in the record
    free_flight : how far past the contact phase the window reaches (:class:`FreeFlight`, e.g.
        :data:`LAB_FREE_FLIGHT`); None: the contact window [0, t_f]
    time_of_max_crush_s : measured t_m [s], or None; used with ``free_flight`` when there is no separation
    """
    t_end = float(np.asarray(t_s)[-1])
    if free_flight is None:
        return float(separation_time_s) if separation_time_s is not None else t_end
    if separation_time_s is not None:
        t_f = separation_time_s
        return min(t_end, t_f + max(free_flight.fraction * t_f, free_flight.minimum_s))
    if time_of_max_crush_s is None:
        return t_end
    return min(t_end, free_flight.tm_factor * time_of_max_crush_s + free_flight.minimum_s)


def contact_window(t_s: ArrayLike, *, end_s: float, tolerance_s: float = 0.0) -> NDArray[np.bool_]:
    """Samples of the window: 0 ≤ t ≤ ``end_s`` + ``tolerance_s`` (times relative to contact).

    Parameters
    ----------
    t_s : sample times relative to contact [s]
    end_s : end of the window [s] (:func:`window_end_s`)
    tolerance_s : samples this little past ``end_s`` still count [s], ≥ 0 (a grid built by steps of dt can land a
        rounding error beyond an end that lies on it; the model lab's grid uses 1e-12 s)
    """
    t = np.asarray(t_s, dtype=np.float64)
    return (t >= 0.0) & (t <= end_s + tolerance_s)


def nrmse(model: ArrayLike, measured: ArrayLike) -> float:
    """Normalised RMS error RMS(model − measured) / max|measured| [-].

    Parameters
    ----------
    model : model samples [any unit]
    measured : measured samples at the same times [same unit]; not all zero
    """
    m = np.asarray(model, dtype=np.float64)
    y = np.asarray(measured, dtype=np.float64)
    if m.shape != y.shape or m.size == 0:
        raise CrashDataError("nrmse needs two non-empty arrays of the same length.")
    scale = float(np.max(np.abs(y)))
    if scale == 0.0:
        raise CrashDataError("The measured signal is zero over the window: nothing to compare against.")
    return float(np.sqrt(np.mean((m - y) ** 2)) / scale)


def model_accel_as_measured(t_s: ArrayLike, model_fn: ModelFn, *, cfc: int | None, sample_rate_hz: float,
                            cell_average: bool = False) -> NDArray[np.float64]:
    """The model acceleration on the samples ``t_s`` as the measurement sees it.

    Parameters
    ----------
    t_s : sample times relative to contact [s], uniform at ``sample_rate_hz`` (the filter segment)
    model_fn : the model, ``t_s -> Response`` [s -> SI]
    cfc : CFC class the measurement was filtered with; the model is filtered the same way (None: not filtered) [-]
    sample_rate_hz : sample rate [Hz], > 0
    cell_average : take the average over each sample interval [-], Δv/Δt of the model velocity, instead of the point
        value (continuous in a contact shift although a damped Kelvin pulse starts with a step)

    Returns
    -------
    model acceleration [m/s²] on ``t_s``
    """
    t = np.asarray(t_s, dtype=np.float64)
    if cell_average:
        half_dt = 0.5 / sample_rate_hz
        acc = (model_fn(t + half_dt).velocity_mps - model_fn(t - half_dt).velocity_mps) * sample_rate_hz
    else:
        acc = model_fn(t).accel_mps2
    if cfc is not None:
        acc = cfc_filter(acc, fs_hz=sample_rate_hz, cfc=cfc)
    return acc


@dataclass(frozen=True)
class ModelScore:
    """How a model's acceleration matches a measured one over the contact window (:func:`score_model`).

    Attributes
    ----------
    window : samples of the contact window [contact, end] on the given time axis
    segment : samples the model acceleration was evaluated (and filtered) on: the window widened by
        :data:`FILTER_MARGIN_S` each side when filtered, else the window itself
    segment_accel_mps2 : the model acceleration as compared, on ``segment`` [m/s²]
    nrmse_accel : :func:`nrmse` of the compared model acceleration over the window [-]
    """

    window: NDArray[np.bool_] = field(repr=False)
    segment: NDArray[np.bool_] = field(repr=False)
    segment_accel_mps2: NDArray[np.float64] = field(repr=False)
    nrmse_accel: float

    @property
    def window_accel_mps2(self) -> NDArray[np.float64]:
        """The compared model acceleration on the window samples [m/s²]."""
        return self.segment_accel_mps2[self.window[self.segment]]


def score_model(t_s: ArrayLike, accel_mps2: ArrayLike, model_fn: ModelFn, *, end_s: float, cfc: int | None,
                sample_rate_hz: float, cell_average: bool = False) -> ModelScore:
    """Score a model against a measured acceleration over the contact window [0, ``end_s``].

    The one scoring step of crashdash: the fits' ``nrmse`` (:func:`crashdash.models.fit.fit_model_to_pulse`) and the
    app's live trials
    (:mod:`crashdash.live`) both come from it, so a trial at a fit's parameters shows the fit's own NRMSE. The model
    acceleration is filtered like the measurement (:func:`model_accel_as_measured`) over the window widened by
    :data:`FILTER_MARGIN_S` each side (so the filter's start-up falls outside the window), then compared.

    Parameters
    ----------
    t_s : sample times relative to contact [s], increasing, uniform (pre-contact samples allowed)
    accel_mps2 : measured (processed) acceleration, SAE sign [m/s²]
    model_fn : the model, ``t_s -> Response`` [s -> SI]
    end_s : end of the contact window [s] (measured separation, or the end of the record)
    cfc : CFC class the measurement was filtered with (None: compare the raw closed form) [-]
    sample_rate_hz : sample rate [Hz], > 0
    cell_average : compare sample-interval averages of the model acceleration [-] (see :func:`model_accel_as_measured`)

    Returns
    -------
    ModelScore
    """
    require_positive(sample_rate_hz=sample_rate_hz)
    t = np.asarray(t_s, dtype=np.float64)
    a = np.asarray(accel_mps2, dtype=np.float64)
    window = contact_window(t, end_s=end_s)
    segment = (t >= -FILTER_MARGIN_S) & (t <= end_s + FILTER_MARGIN_S) if cfc is not None else window
    acc = model_accel_as_measured(t[segment], model_fn, cfc=cfc, sample_rate_hz=sample_rate_hz,
                                  cell_average=cell_average)
    return ModelScore(window=window, segment=segment, segment_accel_mps2=acc,
                      nrmse_accel=nrmse(acc[window[segment]], a[window]))


__all__ = ["FILTER_MARGIN_S", "LAB_FREE_FLIGHT", "FreeFlight", "ModelFn", "ModelScore", "contact_window",
           "model_accel_as_measured", "nrmse", "score_model", "window_end_s"]
