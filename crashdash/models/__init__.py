"""Lumped-parameter vehicle impact models (Pawlus et al.): Kelvin, Maxwell, identification, fits, occupant.

Modules (import what you use; this package file imports none of them, so ``crashdash kelvin`` does not pay for the
fits' SciPy):

- :mod:`~crashdash.models.base`: the closed-form model interface :class:`~crashdash.models.base.ClosedFormModel`
- :mod:`~crashdash.models.registry`: the one list of closed-form models, ``closed_form_model(name)``
- :mod:`~crashdash.models.kelvin`: Kelvin closed forms, COR, t_f, method 1, design-chart data; ``KELVIN``
- :mod:`~crashdash.models.maxwell`: Maxwell (zero-mass EOM) closed forms, transition damping, inversion; ``MAXWELL``
- :mod:`~crashdash.models.response`: the common :class:`~crashdash.models.response.Response` and contact phases
- :mod:`~crashdash.models.scoring`: the one contact window and the one scoring of a model against a pulse
- :mod:`~crashdash.models.fit`: least-squares fits of any closed-form model to a pulse, comparison of two fits
- :mod:`~crashdash.models.identify`: method 2, second-order element identification
- :mod:`~crashdash.models.occupant`: ESW, t*, DAF, a0, Fig. 8 surface, time-domain occupant
"""
