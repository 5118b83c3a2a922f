"""Model lab: compare the model with the measurement, find the missing physical effect, add it, watch the error fall.

- :mod:`crashdash.lab.effects` — the effects library (each a bounded, documented physical mechanism)
- :mod:`crashdash.lab.composite` — Kelvin + effects: simulation, like-with-like comparison, fits, what-if prediction
- :mod:`crashdash.lab.diagnose` — noise floor, evidence, ranked candidates, verdict
- :mod:`crashdash.lab.iso18571` — ISO/TS 18571 objective rating
- :mod:`crashdash.lab.hidden` — synthetic tests with a hidden effect (the proof)
"""

from crashdash.lab.composite import LabFit, Prediction, fit_model, predict
from crashdash.lab.diagnose import Diagnosis, diagnose
from crashdash.lab.effects import EFFECTS, model_name, parse_model

__all__ = ["EFFECTS", "Diagnosis", "LabFit", "Prediction", "diagnose", "fit_model", "model_name", "parse_model",
           "predict"]
