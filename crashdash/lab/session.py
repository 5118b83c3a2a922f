"""The lab's session for one test: every fit made, the models tried in order, the diagnoses.

The Model lab page, ``crashdash fit`` / ``crashdash diagnose`` and the report share it, so a model gets the same
numbers wherever it is fitted: Kelvin first, then each effect added to the fit of the model without it (warm start).
"""

from __future__ import annotations

from collections.abc import Sequence

from crashdash.lab.diagnose import Diagnosis, diagnose_data
from crashdash.lab.effects import model_name, parse_model
from crashdash.lab.fitting import LabFit, ProgressCallback, extend_fit, fit_composite
from crashdash.lab.measured import LabData, prepare
from crashdash.lab.whatif import Prediction, predict
from crashdash.pulse import ProcessedPulse


class LabSession:
    """Fits, diagnoses and the history of models tried, for one processed pulse.

    Parameters
    ----------
    pulse : processed pulse (CFC route)
    mass_kg : test mass [kg]; default ``pulse.mass_kg``
    fits, diagnoses, history : containers to keep the session in (e.g. an app's per-user state, so the session
        survives reruns); default new ones

    Attributes
    ----------
    pulse : the processed pulse
    data : the pulse on the lab grid (:func:`crashdash.lab.measured.prepare`)
    fits : model string → its fit (every model fitted so far, candidates included)
    diagnoses : model string → its diagnosis
    history : model strings in the order they were visited (no immediate repeats)

    Raises
    ------
    CrashDataError
        When the pulse cannot be fitted (no mass, Gaussian route, too short).
    """

    def __init__(self, pulse: ProcessedPulse, *, mass_kg: float | None = None,
                 fits: dict[str, LabFit] | None = None, diagnoses: dict[str, Diagnosis] | None = None,
                 history: list[str] | None = None):
        self.pulse = pulse
        self.data: LabData = prepare(pulse, mass_kg=mass_kg)
        self.fits: dict[str, LabFit] = {} if fits is None else fits
        self.diagnoses: dict[str, Diagnosis] = {} if diagnoses is None else diagnoses
        self.history: list[str] = [] if history is None else history

    def fit(self, effects: Sequence[str] | str = ()) -> LabFit:
        """The fit of Kelvin plus ``effects`` added in the given order (a model string: library order); cached.

        Parameters
        ----------
        effects : effect names in the order they were added, or a model string
        """
        order = list(parse_model(effects)) if isinstance(effects, str) else [str(e) for e in effects]
        name = model_name(order)
        found = self.fits.get(name)
        if found is not None:
            return found
        fit = extend_fit(self.data, self.fit(order[:-1]), order[-1]) if order else fit_composite(self.data, ())
        self.fits[name] = fit
        return fit

    def steps(self, effects: Sequence[str] | str = ()) -> tuple[LabFit, ...]:
        """Kelvin, then each effect added in library order: the fit after every step.

        Parameters
        ----------
        effects : effect names or a model string
        """
        eff = parse_model(effects) if isinstance(effects, str) else parse_model(list(effects))
        return tuple(self.fit(eff[:i]) for i in range(len(eff) + 1))

    def diagnose(self, effects: Sequence[str] | str = (), *, candidates: Sequence[str] | None = None,
                 progress: ProgressCallback | None = None) -> Diagnosis:
        """The diagnosis of a model (cached; candidate fits become the fits of the models one step further).

        Parameters
        ----------
        effects : the current model's effects in the order added, or a model string
        candidates : effects to try (default: every library effect that can be added)
        progress : optional callback(message, fraction done)
        """
        order = list(parse_model(effects)) if isinstance(effects, str) else [str(e) for e in effects]
        name = model_name(order)
        key = name if candidates is None else f"{name}|{','.join(candidates)}"
        if key not in self.diagnoses:
            if progress and name not in self.fits:
                progress(f"fitting {name}", 0.0)
            base = self.fit(order)
            found = diagnose_data(self.data, self.pulse, base=order, base_fit=base, candidates=candidates,
                                  progress=progress)
            for cand in found.candidates:
                self.fits.setdefault(cand.model, cand.fit)
            self.diagnoses[key] = found
        return self.diagnoses[key]

    def visit(self, effects: Sequence[str] | str) -> str:
        """Record a model as the current one in the history (once per visit); its model string."""
        name = model_name(list(parse_model(effects)) if isinstance(effects, str) else list(effects))
        if not self.history or self.history[-1] != name:
            self.history.append(name)
        return name

    def error_history(self) -> list[tuple[str, float]]:
        """(model, nrmse) of every visited model that has been fitted, in visiting order."""
        return [(m, self.fits[m].nrmse) for m in self.history if m in self.fits]

    def predict(self, effects: Sequence[str] | str, *, v0_mps: float, mass_kg: float, slack_m: float = 0.3,
                restraint_hz: float = 7.0) -> Prediction:
        """A fitted model run at another impact speed and test mass (:func:`crashdash.lab.whatif.predict`).

        Parameters
        ----------
        effects : the model (fitted on demand)
        v0_mps : what-if impact speed [m/s]
        mass_kg : what-if test mass [kg]
        slack_m : occupant slack [m]
        restraint_hz : restraint natural frequency [Hz]
        """
        fit = self.fit(effects)
        return predict(fit.effects, fit.parameters, v0_mps=v0_mps, mass_kg=mass_kg, slack_m=slack_m,
                       restraint_hz=restraint_hz)
