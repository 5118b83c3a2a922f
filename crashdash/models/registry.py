"""The one list of closed-form impact models: to add a model, write its file (its closed forms and one
:class:`~crashdash.models.base.ClosedFormModel` instance) and add it to :data:`CLOSED_FORM_MODELS`."""

from __future__ import annotations

from crashdash.errors import CrashDataError
from crashdash.models.base import ClosedFormModel
from crashdash.models.kelvin import KELVIN
from crashdash.models.maxwell import MAXWELL

CLOSED_FORM_MODELS: tuple[ClosedFormModel, ...] = (KELVIN, MAXWELL)
"""Every closed-form model, in the order the app and the reports show them."""


def closed_form_model(name: str | ClosedFormModel) -> ClosedFormModel:
    """The model registered under ``name`` (a model passes through unchanged).

    Parameters
    ----------
    name : registry name, e.g. ``"kelvin"`` or ``"maxwell"`` (case-insensitive)

    Raises
    ------
    CrashDataError
        For a name no model is registered under (the message lists the names).
    """
    if isinstance(name, ClosedFormModel):
        return name
    key = str(name).strip().lower()
    for model in CLOSED_FORM_MODELS:
        if model.name == key:
            return model
    names = ", ".join(repr(m.name) for m in CLOSED_FORM_MODELS)
    raise CrashDataError(f"model must be one of {names}, got {name!r}.")


__all__ = ["CLOSED_FORM_MODELS", "closed_form_model"]
