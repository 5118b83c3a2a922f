"""The severity of one test: every criterion the record's channels allow, the published values beside them, and the
occupant model held against each dummy (:func:`severity_for_record` → :class:`SeverityReport`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from crashdash.errors import CrashDataError
from crashdash.severity import asi as _asi
from crashdash.severity._common import CriterionValue, finite_or_none
from crashdash.severity._inputs import DummyInputs, VehicleInputs
from crashdash.severity.occupant_dummy import OccupantVsDummy, occupant_vs_dummy
from crashdash.severity.protocols import DEFAULT_PROTOCOL, PROTOCOLS, apply_protocol
from crashdash.severity.published import Published, published_for_record
from crashdash.severity.record import (
    CHEST_CFC,
    DRIVE_PARTS,
    OCCUPANT_DRIVE_CFC,
    ChannelLoader,
    dummy_inputs,
    vehicle_inputs,
    vehicles,
)
from crashdash.severity.registry import CRITERIA, Criterion

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.pulse import ProcessedPulse
    from crashdash.record import CrashRecord

VEHICLE_KEYS: tuple[str, ...] = ("asi_1998", "asi_2010", "asi_class", "thiv_kmh", "phd_g", "oiv_mps", "ora_g",
                                 "olc_g", "clip3ms_g")
"""Keys of the ``vehicle`` object (issue 10)."""
DUMMY_KEYS: tuple[str, ...] = ("hic15", "hic15_t1_s", "hic15_t2_s", "hic36", "hic36_t1_s", "hic36_t2_s",
                               "chest_3ms_g", "chest_deflection_mm", "femur_left_n", "femur_right_n", "nij")
"""Value keys of each ``dummies`` entry (after ``position``)."""


@dataclass(frozen=True)
class DummySeverity:
    """The criteria of one dummy.

    Attributes
    ----------
    position, vehicle, size : the dummy (seat, vehicle number, ``"50M"``/``"5F"``/``""``)
    criteria : its criteria, in registry order
    published : what the lab published for it (NHTSA EV5 OCCUPANT line), None when the file has nothing
    inputs : the prepared channels (for the figures)
    """

    position: str
    vehicle: str
    size: str
    criteria: tuple[CriterionValue, ...]
    published: Published | None = None
    inputs: DummyInputs | None = field(default=None, repr=False, compare=False)

    def get(self, key: str) -> CriterionValue | None:
        """The criterion with JSON key ``key``, or None."""
        return next((c for c in self.criteria if c.key == key), None)

    def to_dict(self) -> dict[str, Any]:
        """The ``dummies`` entry: flat values, then the published values and every criterion in full."""
        out: dict[str, Any] = {"position": self.position, "vehicle": self.vehicle, "dummy_size": self.size}
        for key in ("hic15", "hic36"):
            c = self.get(key)
            out[key] = None if c is None else finite_or_none(c.value)
            window = None if c is None else c.window_s
            out[f"{key}_t1_s"] = None if window is None else window[0]
            out[f"{key}_t2_s"] = None if window is None else window[1]
        for key in ("chest_3ms_g", "chest_deflection_mm", "femur_left_n", "femur_right_n", "nij"):
            c = self.get(key)
            out[key] = None if c is None else finite_or_none(c.value)
        out["published"] = None if self.published is None else self.published.to_dict()
        out["criteria"] = [c.to_dict() for c in self.criteria]
        return out


@dataclass(frozen=True)
class SeverityReport:
    """Severity and injury criteria of one test (issue 10's ``severity`` JSON).

    Attributes
    ----------
    source : file the record came from
    vehicle : the vehicle the vehicle indices describe (``"1"``)
    accelerometer : where its accelerometers are (``"vehicle_cg"``, ``"sill_left"`` …), ``""`` when none
    time_zero_s : the contact instant the indices start from, file time base [s]
    vehicle_criteria : the vehicle-pulse indices, in registry order
    dummies : one per dummy in the file
    occupant_vs_dummy : one per dummy with a chest X channel
    notes : one line for every missing value and every assumption
    vehicle_inputs : the prepared vehicle channels (for the figures)
    protocol : the protocol whose limits the criteria carry (:data:`crashdash.severity.protocols.PROTOCOLS` key)
    """

    source: str
    vehicle: str
    accelerometer: str
    time_zero_s: float
    vehicle_criteria: tuple[CriterionValue, ...]
    dummies: tuple[DummySeverity, ...]
    occupant_vs_dummy: tuple[OccupantVsDummy, ...]
    notes: tuple[str, ...]
    vehicle_inputs: VehicleInputs | None = field(default=None, repr=False, compare=False)
    protocol: str = DEFAULT_PROTOCOL

    def get(self, key: str) -> CriterionValue | None:
        """The vehicle criterion with JSON key ``key``, or None."""
        return next((c for c in self.vehicle_criteria if c.key == key), None)

    def vehicle_dict(self) -> dict[str, Any]:
        """The ``vehicle`` object: the issue's keys, then which vehicle and accelerometer."""
        out: dict[str, Any] = {}
        for key in VEHICLE_KEYS:
            if key == "asi_class":  # the EN 1317-2 class of the value, whichever protocol the report is judged by
                out[key] = _asi_class(self.get("asi_2010") or self.get("asi_1998"))
                continue
            c = self.get(key)
            out[key] = None if c is None else finite_or_none(c.value)
        out["asi_1998_class"] = _asi_class(self.get("asi_1998"))
        out["asi_class_edition"] = "2010"
        for key in ("oiv_mps", "ora_g"):
            c = self.get(key)
            if c is not None:
                for k, v in c.details.items():
                    if k.startswith(("oiv_", "ora_")) and k.endswith(("_mps", "_g")):
                        out[k] = finite_or_none(v) if isinstance(v, float) else v
        out["vehicle"] = self.vehicle
        out["accelerometer"] = self.accelerometer
        return out

    def to_dict(self) -> dict[str, Any]:
        """The ``crashdash severity --json`` object (and ``analyze --json``'s ``severity``): JSON-able builtins."""
        return {
            "source": self.source,
            "protocol": PROTOCOLS[self.protocol].to_dict(),
            "time_zero_s": self.time_zero_s,
            "vehicle": self.vehicle_dict(),
            "dummies": [d.to_dict() for d in self.dummies],
            "occupant_vs_dummy": [o.to_dict() for o in self.occupant_vs_dummy],
            "notes": list(self.notes),
            "vehicle_criteria": [c.to_dict() for c in self.vehicle_criteria],
            "by_dummy": self.by_dummy(),
        }

    def by_dummy(self) -> dict[str, dict[str, Any]]:
        """Each dummy's values as a mapping keyed by seat (``driver``, ``front_passenger``; ``driver_v2`` in vehicle
        2), so that a table built by :func:`crashdash.serialize.flatten` gets one column per value (batch, compare)."""
        out: dict[str, dict[str, Any]] = {}
        for d in self.dummies:
            values = d.to_dict()
            row = {key: values[key] for key in DUMMY_KEYS}
            for key in ("hic", "chest_3ms_g"):
                row[f"published_{key}"] = None if d.published is None else getattr(d.published, key)
            out[_seat_key(d.position, d.vehicle)] = row
        for o in self.occupant_vs_dummy:
            row = out.setdefault(_seat_key(o.position, o.vehicle), {})
            row["paper_model_nrmse"] = o.paper_model_nrmse
            row["fitted_nrmse"] = o.fitted["nrmse"]
            row["best_model"] = o.steps[-1]["model"]
            row["best_nrmse"] = o.steps[-1]["nrmse"]
        return out

    def summary_row(self) -> dict[str, Any]:
        """One flat row of scalars: ``vehicle.<key>`` and ``<seat>.<key>`` (see :meth:`by_dummy`)."""
        row: dict[str, Any] = {f"vehicle.{k}": v for k, v in self.vehicle_dict().items()}
        for seat, values in self.by_dummy().items():
            row.update({f"{seat}.{k}": v for k, v in values.items()})
        return row


def _asi_class(c: CriterionValue | None) -> str | None:
    value = None if c is None else finite_or_none(c.value)
    return None if value is None else _asi.asi_class(value)


def _seat_key(position: str, vehicle: str) -> str:
    return position.replace(" ", "_") + ("" if vehicle in ("", "1") else f"_v{vehicle}")


def _time_zero(record: CrashRecord, pulse: ProcessedPulse | None, notes: list[str]) -> float:
    """Contact instant, file time base: the pulse's, else the file's t = 0 when it defines it, else detected."""
    from crashdash.preprocess import detect_contact

    if pulse is not None:
        return float(pulse.contact_time_s)
    if record.metadata.time_zero == "contact":
        return 0.0
    try:
        signal = record.signal()
        found = detect_contact(signal.time_s, signal.accel_mps2)
    except CrashDataError as exc:
        notes.append(f"Contact not detected ({exc}); the indices start at t = 0 s of the file.")
        return 0.0
    notes.append(f"The file does not define time zero: contact detected at {found.contact_time_s:.4f} s on channel "
                 f"{signal.name}; the indices start there.")
    return float(found.contact_time_s)


def _fallback_vehicle(loader: ChannelLoader, record: CrashRecord, pulse: ProcessedPulse | None,
                      notes: list[str]) -> VehicleInputs:
    """No vehicle accelerometer in the taxonomy: the analysed pulse, else the record's default channel, as the
    vehicle X acceleration (x only)."""
    from crashdash.filters import cfc_filter
    from crashdash.severity._inputs import Channel
    from crashdash.severity.record import VEHICLE_CFC

    if pulse is not None:
        t = pulse.time_s + pulse.contact_time_s
        values = cfc_filter(pulse.raw_accel_mps2, fs_hz=pulse.sample_rate_hz, cfc=VEHICLE_CFC) \
            if pulse.sample_rate_hz >= 9.9 * VEHICLE_CFC else pulse.raw_accel_mps2
        name = "+".join(getattr(pulse, "channels_used", ()) or ()) or "analysed pulse"
        notes.append(f"No vehicle accelerometer is labelled in the file: the analysed pulse ({name}) is taken as the "
                     "vehicle X acceleration (x only).")
        return VehicleInputs(vehicle="", where="analysed pulse", x=Channel(name=name, t_s=t, values=values,
                             cfc=VEHICLE_CFC, si_unit="m/s^2"), start_s=loader.time_zero_s)
    info = next((c for c in record.channels if c.name == record.default_channel), None)
    if info is None or info.quantity != "acceleration" or info.body not in ("", "vehicle"):
        return VehicleInputs(vehicle="", where="", x=None, start_s=loader.time_zero_s)
    notes.append(f"No vehicle accelerometer is labelled in the file: the default channel {info.name} is taken as "
                 "the vehicle X acceleration (x only).")
    return VehicleInputs(vehicle="", where="default channel", x=loader.load(info, VEHICLE_CFC),
                         start_s=loader.time_zero_s)


def _pulse_vehicle(record: CrashRecord, pulse: ProcessedPulse | None) -> str | None:
    if pulse is None:
        return None
    names = getattr(pulse, "channels_used", ()) or ()
    for name in names:
        if name in record.channel_names():
            return record.info(name).vehicle
    return None


def _drive(loader: ChannelLoader, record: CrashRecord, vehicle: str, pulse: ProcessedPulse | None,
           pulse_vehicle: str | None) -> tuple[np.ndarray, np.ndarray, str, float | None, float | None,
                                                float | None] | None:
    """(t file time base, vehicle accel, channel, v0, C, t_m) driving the occupant model of ``vehicle``."""
    from crashdash.pulse import integrate, pulse_metrics

    if pulse is not None and (pulse_vehicle is None or pulse_vehicle == vehicle):
        m = pulse_metrics(pulse)
        return (pulse.time_s + pulse.contact_time_s, pulse.accel_mps2,
                "+".join(getattr(pulse, "channels_used", ()) or ()) or "analysed pulse", pulse.v0_mps,
                m.max_crush_m, m.time_of_max_crush_s)
    drive = _tested_vehicle_pulse(loader, record, vehicle)
    if drive is None:
        inp = vehicle_inputs(loader, vehicle, parts=DRIVE_PARTS, cfc=OCCUPANT_DRIVE_CFC)
        if inp.x is None:
            return None
        drive = (inp.x.t_s, inp.x.values, inp.x.name)
    t_all, a_all, name = drive
    v0 = record.metadata.impact_speed_mps if vehicle in ("1", "") else None
    crush = tm = None
    if v0:
        keep = t_all >= loader.time_zero_s
        t = t_all[keep]
        v, x = integrate(t, a_all[keep], v0)
        stop = np.flatnonzero(v <= 0)
        if stop.size and stop[0] > 0:
            tm = float(t[stop[0]] - t[0])
            crush = float(x[stop[0]])
    return t_all, a_all, name, v0, crush, tm


def _tested_vehicle_pulse(loader: ChannelLoader, record: CrashRecord, vehicle: str
                          ) -> tuple[np.ndarray, np.ndarray, str] | None:
    """The pulse ``analyze`` would use (:func:`crashdash.channels.choose_vehicle_channels`: the left/right rear-seat
    or sill mean) when it belongs to ``vehicle``: offset removed, CFC 60; None otherwise."""
    from crashdash.channels import choose_vehicle_channels, mean_signal
    from crashdash.filters import cfc_filter

    try:
        choice = choose_vehicle_channels(record)
        if any(record.info(n).vehicle not in (vehicle, "") or record.info(n).body not in ("vehicle", "")
               for n in choice.channels):
            return None
        sig = mean_signal(record, choice.channels)
    except CrashDataError:
        return None
    a = sig.accel_mps2
    pre = sig.time_s < loader.time_zero_s
    if int(pre.sum()) >= 10:
        a = a - float(a[pre].mean())
    if sig.sample_rate_hz >= 9.9 * OCCUPANT_DRIVE_CFC:
        a = cfc_filter(a, fs_hz=sig.sample_rate_hz, cfc=OCCUPANT_DRIVE_CFC)
    return sig.time_s, a, "+".join(choice.channels)


def _compute(crit: Criterion, inputs: Any, who: str) -> tuple[CriterionValue, ...]:
    """One criterion family; data it cannot use (a record too short for its window …) give null values with the
    reason instead of stopping the others."""
    try:
        return crit.compute(inputs)
    except CrashDataError as exc:
        return tuple(CriterionValue(key=key, label=key, value=None, unit="", reason=f"{key} ({who}) not computed: {exc}")
                     for key in crit.keys)


def severity_for_record(record: CrashRecord, *, pulse: ProcessedPulse | None = None, slack_m: float | None = None,
                        restraint_hz: float | None = None, occupant: bool = True,
                        published: dict[tuple[str, str], Published] | None = None,
                        protocol: str = DEFAULT_PROTOCOL) -> SeverityReport:
    """Every severity and injury criterion the record's channels allow.

    Length: the parameter documentation takes a fifth; the code (about 70 lines) computes the vehicle criteria, then
    each dummy's, in the order of the report.

    Parameters
    ----------
    record : the test as read (any reader) [-]
    pulse : the analysed vehicle pulse (:func:`crashdash.pulse.process_pulse`) [-]; gives the contact instant, the
        vehicle, and drives the occupant model. None: time zero from the file, the vehicle's own channels
    slack_m, restraint_hz : the paper occupant model's defaults δ [m] and f [Hz] (None: the analysis defaults)
    occupant : also hold the occupant model against each dummy's chest X [-] (the slow part, ≈ 0.5 s per dummy)
    published : published values by (vehicle, seat) [-]; None: read from the EV5 file when the record is one
    protocol : whose limits the criteria carry: ``all`` (default), ``fmvss208``, ``euroncap``, ``en1317``, ``mash``
        (:func:`crashdash.severity.protocols.apply_protocol`) [-]
    """
    from crashdash.models.occupant import DEFAULT_RESTRAINT_HZ, DEFAULT_SLACK_M

    slack = DEFAULT_SLACK_M if slack_m is None else slack_m
    freq = DEFAULT_RESTRAINT_HZ if restraint_hz is None else restraint_hz
    notes: list[str] = []
    t0 = _time_zero(record, pulse, notes)
    loader = ChannelLoader(record, t0)
    pulse_vehicle = _pulse_vehicle(record, pulse)
    known = vehicles(record)
    vehicle = pulse_vehicle if pulse_vehicle is not None else ("1" if "1" in known else (known[0] if known else ""))
    vin = vehicle_inputs(loader, vehicle)
    if vin.x is None:
        vin = _fallback_vehicle(loader, record, pulse, notes)
    vehicle_values: list[CriterionValue] = []
    for crit in CRITERIA:
        if crit.family == "vehicle":
            vehicle_values.extend(_compute(crit, vin, "vehicle"))
    pub = published_for_record(record) if published is None else published
    sizes = {k: p.size for k, p in pub.items()}
    dummies: list[DummySeverity] = []
    comparisons: list[OccupantVsDummy] = []
    for d in dummy_inputs(loader, sizes):
        values: list[CriterionValue] = []
        for crit in CRITERIA:
            if crit.family == "dummy":
                values.extend(_compute(crit, d, d.position))
        p = pub.get((d.vehicle, d.position))
        if d.size == "":
            notes.append(f"{d.position}: the dummy size is not given; the Hybrid III 50th-male limits are shown.")
        dummies.append(DummySeverity(position=d.position, vehicle=d.vehicle, size=d.size, criteria=tuple(values),
                                     published=p, inputs=d))
        if not occupant:
            continue
        if "x" not in d.chest:
            notes.append(f"occupant vs dummy ({d.position}): the dummy has no chest X acceleration channel.")
            continue
        drive = _drive(loader, record, d.vehicle, pulse, pulse_vehicle)
        if drive is None:
            notes.append(f"occupant vs dummy ({d.position}): vehicle {d.vehicle} has no X acceleration channel to "
                         "drive the occupant model.")
            continue
        t_v, a_v, name_v, v0, crush, tm = drive
        clip = next((c.value for c in values if c.key == "chest_3ms_g"), None)
        try:
            comparisons.append(occupant_vs_dummy(
                t_v, a_v, d.chest["x"].t_s, d.chest["x"].values, position=d.position, vehicle=d.vehicle,
                chest_channel=d.chest["x"].name, pulse_channel=name_v, slack_m=slack, restraint_hz=freq, v0_mps=v0,
                crush_m=crush, tm_s=tm, chest_3ms_g=clip, chest_cfc=CHEST_CFC, start_s=t0))
        except CrashDataError as exc:
            notes.append(f"occupant vs dummy ({d.position}): {exc}")
    if not dummies:
        notes.append("The file has no dummy channels: HIC, chest, femur and Nij are not computed.")
    for c in vehicle_values:
        if c.reason:
            notes.append(c.reason)
        notes.extend(c.warnings)
    for dummy in dummies:
        for c in dummy.criteria:
            if c.reason:
                notes.append(c.reason)
            notes.extend(c.warnings)
    for o in comparisons:
        notes.extend(f"occupant vs dummy ({o.position}): {n}" for n in o.notes)
    notes.extend(loader.notes)
    return apply_protocol(SeverityReport(source=record.source, vehicle=vehicle, accelerometer=vin.where,
                                         time_zero_s=t0, vehicle_criteria=tuple(vehicle_values),
                                         dummies=tuple(dummies), occupant_vs_dummy=tuple(comparisons),
                                         notes=tuple(dict.fromkeys(notes)), vehicle_inputs=vin), protocol)


def asi_curves(report: SeverityReport) -> dict[str, _asi.AsiResult]:
    """ASI(t) of both editions from the report's vehicle channels ({} when there is no X channel)."""
    vin = report.vehicle_inputs
    if vin is None or vin.x is None:
        return {}
    t, (ax, ay, az), _ = _asi._axes(vin)
    out = {}
    for edition in ("1998", "2010"):
        try:
            out[edition] = _asi.asi(t, ax, ay, az, edition=edition, from_s=vin.start_s)  # type: ignore[arg-type]
        except CrashDataError:
            continue
    return out
