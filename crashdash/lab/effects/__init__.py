"""The effects library: physical mechanisms a lumped Kelvin vehicle model may be missing, one module each.

To add an effect: write one module here with a subclass of :class:`~crashdash.lab.effects.base.Effect` (its
parameters, neutral values, starts, step scales, force terms and explanation) and an ``EFFECT`` instance, then add it
to :data:`REGISTRY`. The simulation, the fits, the diagnosis, the CLI and the app take it from there.
"""

from __future__ import annotations

from collections.abc import Mapping

from crashdash.errors import CrashDataError
from crashdash.lab.effects import (
    nonlinear_stiffness,
    plastic_unloading,
    second_mass,
    sensor_offset,
    series_damping,
    staged_stiffness,
)
from crashdash.lab.effects.base import KELVIN_PARAMETERS, Effect, Mechanics, Parameter

REGISTRY: tuple[Effect, ...] = (
    sensor_offset.EFFECT,
    nonlinear_stiffness.EFFECT,
    staged_stiffness.EFFECT,
    plastic_unloading.EFFECT,
    series_damping.EFFECT,
    second_mass.EFFECT,
)
"""The library, in display order (also the order a model string lists its effects and the order their terms are
assembled: a crush characteristic before the effects that read it)."""

EFFECTS: Mapping[str, Effect] = {e.name: e for e in REGISTRY}
"""Effect name → effect."""

BASE_NAME = "kelvin"


def parse_model(text: str | tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The effect names of a model string such as ``"kelvin+plastic_unloading+sensor_offset"``.

    Parameters
    ----------
    text : model string (``kelvin`` first, effects joined by ``+``), or a sequence of effect names

    Returns
    -------
    effects : effect names in library order, no duplicates (the model string is canonical in that order)

    Raises
    ------
    CrashDataError
        When the string does not start with ``kelvin``, or names an unknown or repeated effect, or two effects that
        describe the same thing.
    """
    if isinstance(text, str):
        parts = [p.strip().lower() for p in text.split("+") if p.strip()]
        if not parts or parts[0] != BASE_NAME:
            raise CrashDataError(f"A model must start with 'kelvin' (e.g. kelvin+plastic_unloading), got {text!r}.")
        names = parts[1:]
    else:
        names = [str(n).strip().lower() for n in text]
    unknown = [n for n in names if n not in EFFECTS]
    if unknown:
        raise CrashDataError(f"Unknown effect {unknown[0]!r}; choose from {', '.join(EFFECTS)}.")
    if len(set(names)) != len(names):
        raise CrashDataError(f"An effect is listed twice in {text!r}; list each effect once.")
    for n in names:
        clash = [o for o in EFFECTS[n].excludes if o in names]
        if clash:
            raise CrashDataError(f"{n} and {clash[0]} describe the same thing; keep one of them.")
    return tuple(n for n in EFFECTS if n in names)


def compatible(effect: str, effects: tuple[str, ...] | list[str]) -> bool:
    """Whether ``effect`` can be added to a model holding ``effects`` (not in it, and not excluded by any of them)."""
    if effect in effects:
        return False
    return not any(o in effects for o in EFFECTS[effect].excludes) and not any(
        effect in EFFECTS[o].excludes for o in effects)


def model_name(effects: tuple[str, ...] | list[str]) -> str:
    """Canonical model string: ``kelvin`` followed by the effects in library order."""
    return "+".join((BASE_NAME, *parse_model(list(effects))))


def model_parameters(effects: tuple[str, ...] | list[str]) -> tuple[Parameter, ...]:
    """All parameters of a composite: the Kelvin base first, then each effect's, in library order."""
    params = list(KELVIN_PARAMETERS)
    for name in parse_model(list(effects)):
        params.extend(EFFECTS[name].parameters)
    return tuple(params)


def uses_ode(effects: tuple[str, ...] | list[str]) -> bool:
    """Whether a composite needs the integrator (any effect with force terms) or is the closed-form Kelvin."""
    return any(EFFECTS[n].integrated for n in effects)


__all__ = ["BASE_NAME", "EFFECTS", "KELVIN_PARAMETERS", "REGISTRY", "Effect", "Mechanics", "Parameter", "compatible",
           "model_name", "model_parameters", "parse_model", "uses_ode"]
