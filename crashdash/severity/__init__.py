"""Severity and injury criteria: vehicle-pulse indices (ASI, THIV, PHD, OIV, ORA, OLC, 3 ms clip), dummy criteria
(HIC15/36, chest 3 ms clip and deflection, femur, Nij), and the paper's occupant model held against the dummy.

One criterion family per module, registered in :data:`crashdash.severity.registry.CRITERIA`; which channels feed
which criterion is :mod:`crashdash.severity.record`; the result is :class:`SeverityReport` with ``to_dict()``.
Theory and sources: ``docs/theory/severity.md``.
"""

from crashdash.severity._common import CriterionValue, Limit
from crashdash.severity.report import DummySeverity, SeverityReport, severity_for_record

__all__ = ["CriterionValue", "DummySeverity", "Limit", "SeverityReport", "severity_for_record"]
