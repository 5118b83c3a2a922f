"""The effects library: physical mechanisms a lumped Kelvin vehicle model may be missing.

A lab model is the Kelvin base (spring k ∥ damper c on the vehicle mass, Pawlus et al. section 2) plus zero or more
named effects. Each effect is a small frozen description: its parameters (SI, bounded, with defaults), what it is in a
real car and how it shows in the data. The simulation of a composite lives in :mod:`crashdash.lab.composite`; the
descriptions here are data only, so the app, the CLI and the docs all list the same library.

Every effect nests the Kelvin model: at its ``neutral`` parameter values the composite is exactly Kelvin, so adding an
effect can never make the best fit worse (the fitter starts from the current model).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from crashdash.errors import CrashDataError


@dataclass(frozen=True)
class Parameter:
    """One bounded model parameter.

    Attributes
    ----------
    name : key, with the unit in the name (``k_n_per_m``, ``gap_m``, ``beta``)
    unit : unit for display (``"N/m"``, ``"-"``)
    lower, upper : SI bounds of the fit
    default : starting value when nothing better is known
    neutral : value at which the effect vanishes (the composite is Kelvin); ``None`` when the effect never vanishes
    scale : ``"log"`` fits the logarithm (positive quantities spanning decades), ``"linear"`` the value itself
    description : one line
    """

    name: str
    unit: str
    lower: float
    upper: float
    default: float
    neutral: float | None
    scale: Literal["log", "linear"]
    description: str

    def clip(self, value: float) -> float:
        """``value`` moved just inside the bounds (a fitter needs a strictly feasible start)."""
        span = self.upper - self.lower
        return float(min(max(value, self.lower + 1e-9 * span), self.upper - 1e-9 * span))


@dataclass(frozen=True)
class Effect:
    """A physical mechanism that can be added to the Kelvin base.

    Attributes
    ----------
    name : key used in model strings (``kelvin+plastic_unloading``)
    title : short human name
    parameters : the effect's extra parameters
    in_the_car : what the mechanism is in a real vehicle
    in_the_data : how it shows in the measured pulse (the evidence the diagnosis looks for)
    """

    name: str
    title: str
    parameters: tuple[Parameter, ...]
    in_the_car: str
    in_the_data: str

    @property
    def n_parameters(self) -> int:
        """Number of extra parameters the effect adds."""
        return len(self.parameters)


KELVIN_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("k_n_per_m", "N/m", 1.0e3, 1.0e9, 2.0e5, None, "log", "front-structure stiffness"),
    Parameter("c_ns_per_m", "N·s/m", 0.0, 1.0e7, 5.0e3, None, "linear", "front-structure damping"),
    Parameter("contact_shift_s", "s", -0.005, 0.005, 0.0, None, "linear",
              "model contact instant minus the detected one (detector lag)"),
)
"""Parameters of the Kelvin base. The contact shift absorbs the lag of the contact detector (a few samples); it is
part of every model, so it never favours one effect over another."""

SENSOR_OFFSET = Effect(
    name="sensor_offset",
    title="Sensor offset",
    parameters=(
        Parameter("bias_mps2", "m/s²", -50.0, 50.0, 0.0, 0.0, "linear",
                  "constant accelerometer zero shift from the impact on"),
    ),
    in_the_car="The accelerometer's zero shifts at impact (shock to the sensor or its mount, cable strain, a zero "
               "shift of a piezoresistive bridge), so a constant bias is added to the channel from contact on; the "
               "pre-trigger offset removal cannot see it.",
    in_the_data="After separation the acceleration does not return to zero and the integrated velocity keeps "
                "drifting; the residual is a step at contact that stays constant through the pulse and after it.",
)

NONLINEAR_STIFFNESS = Effect(
    name="nonlinear_stiffness",
    title="Nonlinear (progressive) stiffness",
    parameters=(
        Parameter("beta_per_m_n", "m⁻ⁿ", -0.9, 50.0, 1.0, 0.0, "linear",
                  "stiffening coefficient β in F = k·x·(1 + β·xⁿ), x in m (β < 0 softens)"),
        Parameter("exponent_n", "-", 1.0, 4.0, 2.0, None, "linear", "exponent n of the stiffening term"),
    ),
    in_the_car="The crush force grows faster than linearly with crush as stiffer structure engages (rails after "
               "the bumper beam, then the subframe and the engine block), or slower when the structure buckles "
               "progressively: F = k·x·(1 + β·xⁿ).",
    in_the_data="The measured force–deflection curve bends upward (downward) away from the model's straight line; "
                "the residual is small early and grows with crush, the measured peak is later and higher than the "
                "model's.",
)

PLASTIC_UNLOADING = Effect(
    name="plastic_unloading",
    title="Plastic unloading",
    parameters=(
        Parameter("unloading_ratio", "-", 1.0, 100.0, 5.0, 1.0, "log",
                  "unloading stiffness / loading stiffness at maximum crush (1 = elastic)"),
    ),
    in_the_car="Sheet metal folds and stays folded: after maximum crush the structure unloads along a much stiffer "
               "line to a permanent crush instead of springing back along its loading curve (elasto-plastic).",
    in_the_data="A Kelvin-like loading phase, then the acceleration collapses quickly after maximum crush; low COR "
                "and early separation; in the force–deflection plot a hysteresis loop that returns to a permanent "
                "crush close to the maximum.",
)

SERIES_DAMPING = Effect(
    name="series_damping",
    title="Series damping (Maxwell branch)",
    parameters=(
        Parameter("relaxation_time_s", "s", 1.0e-3, 10.0, 0.2, None, "log",
                  "τ = c_s / k of the damper c_s in series with the spring (∞ = Kelvin)"),
    ),
    in_the_car="A damper in series with the crush spring: the spring force relaxes while the structure keeps "
               "deforming (material rate effects, progressive folding under a sustained load). This is the "
               "Maxwell element of the paper's pole-impact model and of the viscoelastic hybrid models.",
    in_the_data="The force peaks early and decays while the crush still grows: a front-loaded pulse, long time of "
                "maximum crush, little elastic rebound; the model's force–deflection curve leans over.",
)

SECOND_MASS = Effect(
    name="second_mass",
    title="Second mass (engine/powertrain)",
    parameters=(
        Parameter("mass_fraction", "-", 0.02, 0.4, 0.2, None, "linear",
                  "engine/powertrain mass / test mass (the body carries the rest and the sensor)"),
        Parameter("gap_m", "m", 0.01, 2.0, 0.3, None, "linear",
                  "engine travel until it strikes the barrier"),
        Parameter("mount_hz", "Hz", 2.0, 60.0, 12.0, None, "log",
                  "engine-mount natural frequency √(k_m/m₂)/2π"),
    ),
    in_the_car="The engine and powertrain are a second lumped mass on compliant mounts. After the front has "
               "crushed by the gap the engine strikes the barrier and stops (plastic impact); the body then loads "
               "the stopped engine through its mounts.",
    in_the_data="A second peak or shoulder in the pulse once the crush reaches the gap; before it the body is "
                "lighter (a steeper start) and the mount rings; the residual is a bump that begins at a fixed crush.",
)

ENGINE_MOUNT_DAMPING_RATIO: float = 0.3
"""Damping ratio of the engine mounts in ``second_mass`` (rubber/hydro mounts, typically 0.1–0.5); fixed so the effect
adds three parameters, not four."""

EFFECTS: Mapping[str, Effect] = {
    e.name: e for e in (SENSOR_OFFSET, NONLINEAR_STIFFNESS, PLASTIC_UNLOADING, SERIES_DAMPING, SECOND_MASS)
}
"""The library, in display order."""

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
        When the string does not start with ``kelvin`` or names an unknown or repeated effect.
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
    return tuple(n for n in EFFECTS if n in names)


def model_name(effects: tuple[str, ...] | list[str]) -> str:
    """Canonical model string: ``kelvin`` followed by the effects in library order."""
    return "+".join((BASE_NAME, *parse_model(list(effects))))


def model_parameters(effects: tuple[str, ...] | list[str]) -> tuple[Parameter, ...]:
    """All parameters of a composite: the Kelvin base first, then each effect's, in library order."""
    params = list(KELVIN_PARAMETERS)
    for name in parse_model(list(effects)):
        params.extend(EFFECTS[name].parameters)
    return tuple(params)


def describe_parameters(effects: tuple[str, ...] | list[str]) -> list[dict[str, object]]:
    """Table rows (name, unit, lower, upper, default, description) of a composite's parameters, for docs and the app."""
    return [
        {"name": p.name, "unit": p.unit, "lower": p.lower, "upper": p.upper, "default": p.default,
         "description": p.description}
        for p in model_parameters(effects)
    ]
