"""The one interface of a fitted model: what every consumer of "a fit" reads, whichever fitter made it.

Two fitters exist because two kinds of model exist: the closed-form least-squares fit of a registered
:class:`~crashdash.models.base.ClosedFormModel` (:class:`crashdash.models.fit.ModelFit`) and the model lab's fit of
Kelvin plus effects integrated in time (:class:`crashdash.lab.fitting.LabFit`). Both are scored the same way
(:mod:`crashdash.models.scoring`: the contact window [contact, measured separation], the model filtered like the
measurement, NRMSE = RMS(model − measured)/max|measured|) and both satisfy :class:`FitResult`, so code that shows,
compares or tabulates a fit takes a :class:`FitResult` and never asks which fitter made it.

:func:`fit_summary` is the common JSON-able summary and :func:`fit_rows` its text rows (one formatting of any fit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

from crashdash.serialize import to_jsonable
from crashdash.textfmt import format_value

SUMMARY_KEYS: tuple[str, ...] = ("model", "parameters", "nrmse", "max_crush_m", "time_of_max_crush_s",
                                 "separation_time_s", "restitution", "n_evaluations")
"""The keys of :func:`fit_summary`, in order: the members of :class:`FitResult` but ``to_dict``."""


@runtime_checkable
class FitResult(Protocol):
    """A model fitted to a measured pulse (read-only; the fit results are frozen dataclasses).

    ``isinstance(obj, FitResult)`` checks that the members exist (a structural check, not their types).
    """

    @property
    def model(self) -> str: ...  # the model's name: "kelvin", "maxwell", "kelvin+plastic_unloading"

    @property
    def parameters(self) -> Mapping[str, float]: ...  # fitted values, name → SI value (unit in the name)

    @property
    def nrmse(self) -> float: ...  # RMS(model − measured)/max|measured| over the contact window [-]

    @property
    def max_crush_m(self) -> float | None: ...  # model C [m]; None (lab) or its asymptote (closed form) if never

    @property
    def time_of_max_crush_s(self) -> float | None: ...  # model t_m [s]; None or inf when the crush never peaks

    @property
    def separation_time_s(self) -> float | None: ...  # model t_f [s]; None or inf when it never separates

    @property
    def restitution(self) -> float | None: ...  # model COR = rebound speed / v0 [-]; None without separation

    @property
    def n_evaluations(self) -> int: ...  # model evaluations the fit used [-]

    def to_dict(self) -> dict[str, Any]: ...  # the fitter's own JSON object (its CLI/analyze keys)


def _finite(value: float | None) -> float | None:
    """``value``, or None when it is missing or not finite (a crush that never peaks, a model that never separates)."""
    return None if value is None or not math.isfinite(value) else float(value)


def relative_error(model: float | None, measured: float | None) -> float | None:
    """(model − measured) / measured [-]: how far a fit's C or t_m lies from the measured one; ``None`` without a
    measured value (or a zero one), or without a finite model value.

    Parameters
    ----------
    model : the model's value [any unit]
    measured : the measured value [same unit]
    """
    if model is None or measured is None or measured == 0 or not math.isfinite(model):
        return None
    return (model - measured) / measured


def fit_summary(fit: FitResult) -> dict[str, Any]:
    """The common JSON-able summary of any fit (:data:`SUMMARY_KEYS`; never-reached times and inf → None).

    Parameters
    ----------
    fit : a :class:`FitResult` (a closed-form ``ModelFit`` or a model-lab ``LabFit``) [SI]
    """
    return to_jsonable({
        "model": fit.model,
        "parameters": {name: float(value) for name, value in fit.parameters.items()},
        "nrmse": fit.nrmse,
        "max_crush_m": _finite(fit.max_crush_m),
        "time_of_max_crush_s": _finite(fit.time_of_max_crush_s),
        "separation_time_s": _finite(fit.separation_time_s),
        "restitution": _finite(fit.restitution),
        "n_evaluations": int(fit.n_evaluations),
    })


def fit_rows(fit: FitResult, *, measured_crush_m: float | None = None,
             measured_tm_s: float | None = None) -> tuple[tuple[str, str], ...]:
    """Any fit as (label, text) rows: model, each parameter, NRMSE, C, t_m, t_f, COR, evaluations, and the errors of
    C and t_m against the measured ones when given.

    Parameters
    ----------
    fit : a :class:`FitResult` [SI]
    measured_crush_m : measured maximum crush C [m], optional (adds "C error")
    measured_tm_s : measured time of maximum crush t_m [s], optional (adds "t_m error")
    """
    s = fit_summary(fit)
    rows: list[tuple[str, str]] = [("model", s["model"])]
    rows += [(name, f"{value:.6g}") for name, value in s["parameters"].items()]
    rows += [("NRMSE", format_value(s["nrmse"], ".2%")),
             ("model C", format_value(s["max_crush_m"], ".4g", unit="m")),
             ("model t_m", format_value(s["time_of_max_crush_s"], ".1f", 1e3, "ms")),
             ("model t_f", format_value(s["separation_time_s"], ".1f", 1e3, "ms")),
             ("model COR", format_value(s["restitution"], ".3f")),
             ("evaluations", str(s["n_evaluations"]))]
    for label, model, measured in (("C error", s["max_crush_m"], measured_crush_m),
                                   ("t_m error", s["time_of_max_crush_s"], measured_tm_s)):
        if measured is not None and measured != 0:
            rows.append((label, format_value(relative_error(model, measured), "+.1%")))
    return tuple(rows)


__all__ = ["SUMMARY_KEYS", "FitResult", "fit_rows", "fit_summary", "relative_error"]
