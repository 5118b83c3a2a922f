"""The names that lived in one module before the lab was split by job, for code that still imports them from here.

New code imports from the modules that own them: :mod:`crashdash.lab.simulate` (simulation, modelled measurement),
:mod:`crashdash.lab.measured` (the measured side and its noise), :mod:`crashdash.lab.fitting` (fits),
:mod:`crashdash.lab.whatif` (prediction), :mod:`crashdash.lab.history` (the result type).
"""

from crashdash.lab.fitting import LabFit, extend_fit, fit_composite, fit_model, fit_stepwise
from crashdash.lab.history import ModelHistory, kinematics
from crashdash.lab.measured import LabData, prepare
from crashdash.lab.simulate import model_measurement, simulate_batch
from crashdash.lab.whatif import Prediction, predict

__all__ = ["LabData", "LabFit", "ModelHistory", "Prediction", "extend_fit", "fit_composite", "fit_model",
           "fit_stepwise", "kinematics", "model_measurement", "predict", "prepare", "simulate_batch"]
