"""The test protocols a severity report is judged against: one table, one entry per protocol, each limit cited.

A protocol lists the criteria it assesses and their limits. :func:`apply_protocol` gives every criterion it lists
these limits and the verdict they imply, and shows every other criterion without limits (its value is kept; a note
says the protocol does not assess it). The default, ``all``, judges each criterion by the standard that defines
it: the FMVSS 208 dummy limits, the EN 1317-2 classes and limits of ASI, THIV and PHD, the MASH limits of OIV and ORA
and the Euro NCAP MPDB modifier of OLC (what a report of a car or a roadside test shows without a choice).

Verdicts by the kind of limit:

- one ``limit`` (FMVSS 208, EN 1317 THIV and PHD): ``"below limit"`` / ``"above limit"``;
- ``higher`` and ``lower`` performance limits (Euro NCAP): ``"better than the higher performance limit"``,
  ``"between the performance limits"``, ``"worse than the lower performance limit"``. Euro NCAP scores a value
  between the limits on a sliding scale; the points are not given here (the scale is not in crashdash's theory note);
- ``class`` upper bounds (EN 1317-2 ASI classes A, B, C): the first class whose bound the value does not exceed,
  else ``"above C"``;
- ``preferred`` and ``maximum`` (MASH): ``"within preferred"``, ``"within maximum"``, ``"above maximum"``;
- ``modifier`` bounds (Euro NCAP MPDB OLC): ``"no penalty"``, ``"partial penalty"``, ``"full penalty"``.

Values are compared by magnitude (femur forces are compressive, negative in SAE sign).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from crashdash.errors import CrashDataError
from crashdash.severity._common import CriterionValue, Limit

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.severity.report import SeverityReport

Role = Literal["limit", "higher", "lower", "class", "preferred", "maximum", "modifier_start", "modifier_full"]


@dataclass(frozen=True)
class ProtocolLimit:
    """One limit of a protocol.

    Attributes
    ----------
    role : what kind of bound it is (see the module docstring)
    value : the bound [unit of the criterion]
    source : where the standard states it (document and clause)
    name : the class name for ``role="class"`` (``"A"``), else ``""``
    size : the dummy size it holds for (``"50M"``, ``"5F"``), ``""`` for any
    """

    role: Role
    value: float
    source: str
    name: str = ""
    size: str = ""

    def label(self) -> str:
        """The label shown beside the number: the kind of bound and its source."""
        what = {"limit": "limit", "higher": "higher performance limit", "lower": "lower performance limit",
                "class": f"class {self.name}", "preferred": "preferred", "maximum": "maximum",
                "modifier_start": "modifier: no penalty up to", "modifier_full": "modifier: full penalty from"}
        size = f", {self.size}" if self.size else ""
        return f"{what[self.role]} ({self.source}{size})"


@dataclass(frozen=True)
class Protocol:
    """A test protocol: the criteria it assesses and their limits.

    Attributes
    ----------
    key : CLI and JSON name (``"fmvss208"``)
    title : human name
    citation : the documents the limits come from
    limits : criterion JSON key → its limits
    """

    key: str
    title: str
    citation: str
    limits: Mapping[str, tuple[ProtocolLimit, ...]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary (key, title, citation, the keys it assesses)."""
        return {"key": self.key, "title": self.title, "citation": self.citation, "assesses": list(self.limits)}


_CFR = "FMVSS 208, 49 CFR 571.208"
_EN1317_2 = "EN 1317-2:2010, impact severity levels"
_MASH = "AASHTO MASH 2016, occupant risk, A5.2.2"
_EURONCAP = "Euro NCAP Assessment Protocol – Adult Occupant Protection v6.0 (2013), 3.1, frontal ODB"

PROTOCOLS: dict[str, Protocol] = {
    "fmvss208": Protocol(
        key="fmvss208", title="FMVSS 208", citation=f"{_CFR} (Hybrid III 50th male: S6.2 head, S6.3 chest "
        "acceleration, S6.4 chest deflection, S6.5 femur, S6.6 neck; 5th female: S15.3)",
        limits={
            "hic15": (ProtocolLimit("limit", 700.0, f"{_CFR} S6.2"),),
            "hic36": (ProtocolLimit("limit", 1000.0, f"{_CFR} S6.2, HIC36: the rule before the 2000 amendment"),),
            "chest_3ms_g": (ProtocolLimit("limit", 60.0, f"{_CFR} S6.3"),),
            "chest_deflection_mm": (ProtocolLimit("limit", 63.0, f"{_CFR} S6.4", size="50M"),
                                    ProtocolLimit("limit", 52.0, f"{_CFR} S15.3", size="5F")),
            "femur_left_n": (ProtocolLimit("limit", 10_000.0, f"{_CFR} S6.5", size="50M"),
                             ProtocolLimit("limit", 6_805.0, f"{_CFR} S15.3", size="5F")),
            "femur_right_n": (ProtocolLimit("limit", 10_000.0, f"{_CFR} S6.5", size="50M"),
                              ProtocolLimit("limit", 6_805.0, f"{_CFR} S15.3", size="5F")),
            "nij": (ProtocolLimit("limit", 1.0, f"{_CFR} S6.6"),),
        }),
    "euroncap": Protocol(
        key="euroncap", title="Euro NCAP frontal", citation="Euro NCAP Assessment Protocol – Adult Occupant "
        "Protection, frontal impact (Hybrid III 50th male: head, femur) and the MPDB Testing & Assessment Protocol "
        "(compatibility: OLC)",
        limits={
            "hic15": (ProtocolLimit("higher", 500.0, f"{_EURONCAP}, head"),
                      ProtocolLimit("lower", 700.0, f"{_EURONCAP}, head")),
            "chest_deflection_mm": (ProtocolLimit("higher", 22.0, f"{_EURONCAP}, chest compression"),
                                    ProtocolLimit("lower", 42.0, f"{_EURONCAP}, chest compression")),
            "femur_left_n": (ProtocolLimit("higher", 3_800.0, f"{_EURONCAP}, femur compression"),
                             ProtocolLimit("lower", 9_070.0, f"{_EURONCAP}, femur compression")),
            "femur_right_n": (ProtocolLimit("higher", 3_800.0, f"{_EURONCAP}, femur compression"),
                              ProtocolLimit("lower", 9_070.0, f"{_EURONCAP}, femur compression")),
            "olc_g": (ProtocolLimit("modifier_start", 25.0, "Euro NCAP MPDB protocol, OLC"),
                      ProtocolLimit("modifier_full", 40.0, "Euro NCAP MPDB protocol, OLC")),
        }),
    "en1317": Protocol(
        key="en1317", title="EN 1317", citation="EN 1317-1 (ASI, THIV, PHD definitions) and EN 1317-2 (impact "
        "severity classes A, B, C)",
        limits={
            "asi_1998": (ProtocolLimit("class", 1.0, _EN1317_2, name="A"),
                         ProtocolLimit("class", 1.4, _EN1317_2, name="B"),
                         ProtocolLimit("class", 1.9, _EN1317_2, name="C")),
            "asi_2010": (ProtocolLimit("class", 1.0, _EN1317_2, name="A"),
                         ProtocolLimit("class", 1.4, _EN1317_2, name="B"),
                         ProtocolLimit("class", 1.9, _EN1317_2, name="C")),
            "thiv_kmh": (ProtocolLimit("limit", 33.0, f"{_EN1317_2}, classes A, B, C"),),
            "phd_g": (ProtocolLimit("limit", 20.0, "EN 1317-1:1998, PHD"),),
        }),
    "mash": Protocol(
        key="mash", title="MASH", citation=f"{_MASH} (occupant risk, flail-space model; NCHRP 350 before it)",
        limits={
            "oiv_mps": (ProtocolLimit("preferred", 9.1, f"{_MASH}: 30 ft/s"),
                        ProtocolLimit("maximum", 12.2, f"{_MASH}: 40 ft/s")),
            "ora_g": (ProtocolLimit("preferred", 15.0, _MASH), ProtocolLimit("maximum", 20.49, _MASH)),
        }),
}

PROTOCOLS = {"all": Protocol(
    key="all", title="each criterion's own standard",
    citation="FMVSS 208 (dummy), EN 1317-2 (ASI, THIV, PHD), AASHTO MASH 2016 (OIV, ORA), Euro NCAP MPDB (OLC)",
    limits={**PROTOCOLS["fmvss208"].limits, **PROTOCOLS["en1317"].limits, **PROTOCOLS["mash"].limits,
            "olc_g": PROTOCOLS["euroncap"].limits["olc_g"]}), **PROTOCOLS}
"""Every protocol, by key; ``all`` first (the default: each criterion against the standard that defines it)."""

DEFAULT_PROTOCOL = "all"
"""The protocol a report is judged against unless another is chosen."""


def protocol(key: str) -> Protocol:
    """The protocol named ``key`` (``all``, ``fmvss208``, ``euroncap``, ``en1317``, ``mash``).

    Raises
    ------
    CrashDataError
        For an unknown key, naming the known ones.
    """
    found = PROTOCOLS.get(str(key).strip().lower().replace(" ", "").replace("-", "").replace("_", ""))
    if found is None:
        raise CrashDataError(f"Unknown protocol {key!r}; choose one of {', '.join(PROTOCOLS)}.")
    return found


def limits_for(proto: Protocol, key: str, size: str = "") -> tuple[ProtocolLimit, ...]:
    """The limits ``proto`` sets for criterion ``key`` and a dummy of ``size`` (50th male when not given or not
    listed); ``()`` when the protocol does not assess the criterion."""
    found = proto.limits.get(key, ())
    sized = [lim for lim in found if lim.size]
    if not sized:
        return found
    want = size if any(lim.size == size for lim in sized) else "50M"
    return tuple(lim for lim in found if lim.size in ("", want))


def limit_value(key: str, criterion: str, *, role: Role = "limit", size: str = "") -> float:
    """One number of the table (the criterion modules take their own defaults from here).

    Parameters
    ----------
    key : protocol key [-]
    criterion : criterion JSON key [-]
    role : which bound [-]
    size : dummy size (``"50M"``, ``"5F"``) for size-dependent limits [-]
    """
    return next(lim.value for lim in limits_for(PROTOCOLS[key], criterion, size) if lim.role == role)


def classify(value: float | None, limits: tuple[ProtocolLimit, ...]) -> str | None:
    """The verdict of ``value`` against ``limits`` (see the module docstring); None without a value or limits."""
    if value is None or not limits or value != value:
        return None
    v = abs(float(value))
    roles = {lim.role: lim.value for lim in limits}
    if "class" in roles:
        for lim in sorted((lim for lim in limits if lim.role == "class"), key=lambda lim: lim.value):
            if v <= lim.value:
                return lim.name
        return f"above {max((lim for lim in limits if lim.role == 'class'), key=lambda lim: lim.value).name}"
    if "higher" in roles and "lower" in roles:
        if v <= roles["higher"]:
            return "better than the higher performance limit"
        return "between the performance limits" if v < roles["lower"] else "worse than the lower performance limit"
    if "preferred" in roles and "maximum" in roles:
        if v <= roles["preferred"]:
            return "within preferred"
        return "within maximum" if v <= roles["maximum"] else "above maximum"
    if "modifier_start" in roles and "modifier_full" in roles:
        if v <= roles["modifier_start"]:
            return "no penalty"
        return "partial penalty" if v < roles["modifier_full"] else "full penalty"
    return "above limit" if v > roles["limit"] else "below limit"


def _judged(c: CriterionValue, proto: Protocol, size: str, unassessed: list[str]) -> CriterionValue:
    found = limits_for(proto, c.key, size)
    if not found:
        if c.value is not None:
            unassessed.append(c.label.split(" (")[0])
        return dataclasses.replace(c, limits=(), classification=None)
    return dataclasses.replace(c, limits=tuple(Limit(lim.label(), lim.value) for lim in found),
                               classification=classify(c.value, found))


def apply_protocol(report: SeverityReport, key: str = DEFAULT_PROTOCOL) -> SeverityReport:
    """``report`` judged against protocol ``key``: its limits and verdicts on the criteria it assesses, no limits
    on the others (their values kept; one note names them). Values, windows and channels are unchanged.

    Parameters
    ----------
    report : a severity report (:func:`crashdash.severity.severity_for_record`) [-]
    key : protocol name: ``all`` (default: each criterion's own standard), ``fmvss208``, ``euroncap``,
        ``en1317``, ``mash`` [-]

    Raises
    ------
    CrashDataError
        For an unknown protocol.
    """
    proto = protocol(key)
    unassessed: list[str] = []
    vehicle = tuple(_judged(c, proto, "", unassessed) for c in report.vehicle_criteria)
    dummies = tuple(dataclasses.replace(d, criteria=tuple(_judged(c, proto, d.size, unassessed)
                                                          for c in d.criteria)) for d in report.dummies)
    notes = [n for n in report.notes if not n.startswith("Not assessed under ")]
    if unassessed:
        notes.append(f"Not assessed under {proto.title} (shown without limits): "
                     f"{', '.join(dict.fromkeys(unassessed))}.")
    return dataclasses.replace(report, vehicle_criteria=vehicle, dummies=dummies, notes=tuple(notes),
                               protocol=proto.key)
