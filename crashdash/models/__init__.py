"""Lumped-parameter vehicle impact models (Pawlus et al.): Kelvin, Maxwell, identification, fits, occupant.

Modules: :mod:`~crashdash.models.kelvin` (closed forms, COR, t_f, method 1, design-chart data),
:mod:`~crashdash.models.maxwell` (zero-mass EOM closed forms, transition damping, inversion),
:mod:`~crashdash.models.identify` (method 2), :mod:`~crashdash.models.fit` (least-squares fits to a pulse, comparison),
:mod:`~crashdash.models.occupant` (ESW, DAF, a0, Fig. 8 surface, time-domain occupant),
:mod:`~crashdash.models.response` (the common :class:`Response`).
"""

from crashdash.models.fit import ModelComparison, ModelFit, compare_models, fit_kelvin, fit_maxwell, fit_model_to_pulse
from crashdash.models.identify import SecondOrderId, identify_second_order
from crashdash.models.kelvin import KelvinChart, KelvinMethod1, kelvin_design_chart, kelvin_method1, kelvin_response
from crashdash.models.maxwell import MaxwellMethod1, maxwell_method1, maxwell_response
from crashdash.models.occupant import OccupantResponse, OccupantSeverity, a0_surface, occupant_severity, simulate_occupant
from crashdash.models.response import Response

__all__ = [
    "KelvinChart", "KelvinMethod1", "MaxwellMethod1", "ModelComparison", "ModelFit", "OccupantResponse",
    "OccupantSeverity", "Response", "SecondOrderId", "a0_surface", "compare_models", "fit_kelvin", "fit_maxwell",
    "fit_model_to_pulse", "identify_second_order", "kelvin_design_chart", "kelvin_method1", "kelvin_response",
    "maxwell_method1", "maxwell_response", "occupant_severity", "simulate_occupant",
]
