"""The one list of severity criteria: each family's module and the JSON keys it fills."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from crashdash.severity import asi, chest, femur, flail, hic, nij, olc, thiv
from crashdash.severity._common import CriterionValue


@dataclass(frozen=True)
class Criterion:
    """One criterion family.

    Attributes
    ----------
    family : ``"vehicle"`` (from the vehicle accelerometers) or ``"dummy"`` (one dummy's channels)
    keys : the JSON keys it fills, in order
    compute : inputs → the values, one per key
    """

    family: Literal["vehicle", "dummy"]
    keys: tuple[str, ...]
    compute: Callable[..., tuple[CriterionValue, ...]]


CRITERIA: tuple[Criterion, ...] = (
    Criterion("vehicle", ("asi_1998", "asi_2010"), asi.compute),
    Criterion("vehicle", ("thiv_kmh", "phd_g"), thiv.compute),
    Criterion("vehicle", ("oiv_mps", "ora_g"), flail.compute),
    Criterion("vehicle", ("olc_g",), olc.compute),
    Criterion("vehicle", ("clip3ms_g",), chest.compute_vehicle),
    Criterion("dummy", ("hic15", "hic36"), hic.compute),
    Criterion("dummy", ("chest_3ms_g", "chest_deflection_mm"), chest.compute_dummy),
    Criterion("dummy", ("femur_left_n", "femur_right_n"), femur.compute),
    Criterion("dummy", ("nij",), nij.compute),
)
"""Every criterion, in report order."""
