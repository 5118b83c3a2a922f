"""The severity of one test: every criterion the record's channels allow, the published values beside them, and the
occupant model held against each dummy (:func:`severity_for_record` → :class:`SeverityReport`)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from crashdash.errors import CrashDataError
from crashdash.units import G_MPS2
from crashdash.severity import asi as _asi
from crashdash.severity._common import CriterionValue, finite_or_none
from crashdash.severity._inputs import DummyInputs, VehicleInputs
from crashdash.severity.protocols import AUTO, apply_protocol, choose_protocol
from crashdash.severity.published import Published, published_for_record, published_values
from crashdash.severity.record import (
    CHEST_CFC,
    DRIVE_PARTS,
    OCCUPANT_DRIVE_CFC,
    ChannelLoader,
    dummy_inputs,
    mean_vehicle_inputs,
    vehicle_inputs,
    vehicles,
)
from crashdash.severity.registry import Compute, families
from crashdash.severity.results import DUMMY_KEYS, VEHICLE_KEYS, DummySeverity, SeverityReport, seat_key

if TYPE_CHECKING:  # pragma: no cover
    from crashdash.pulse import ProcessedPulse
    from crashdash.record import CrashRecord
    from crashdash.severity.occupant_dummy import OccupantVsDummy

__all__ = ["DUMMY_KEYS", "VEHICLE_KEYS", "DummySeverity", "SeverityReport", "asi_curves", "seat_key",
           "severity_for_record"]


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
        span = loader.span(pulse.time_s, pulse.contact_time_s)
        t, raw = pulse.time_s[span] + pulse.contact_time_s, pulse.raw_accel_mps2[span]
        values = cfc_filter(raw, fs_hz=pulse.sample_rate_hz, cfc=VEHICLE_CFC) \
            if pulse.sample_rate_hz >= 9.9 * VEHICLE_CFC else raw
        name = "+".join(getattr(pulse, "channels_used", ()) or ()) or "analysed pulse"
        notes.append(f"No vehicle accelerometer is labelled in the file: the analysed pulse ({name}) is taken as the "
                     "vehicle X acceleration (x only).")
        return VehicleInputs(vehicle="", where="analysed pulse", x=Channel(name=name, time_s=t, values=values,
                             cfc=VEHICLE_CFC, si_unit="m/s^2"), start_s=loader.time_zero_s)
    info = next((c for c in record.channels if c.name == record.default_channel), None)
    if info is None or info.quantity != "acceleration" or info.body not in ("", "vehicle"):
        return VehicleInputs(vehicle="", where="", x=None, start_s=loader.time_zero_s)
    notes.append(f"No vehicle accelerometer is labelled in the file: the default channel {info.name} is taken as "
                 "the vehicle X acceleration (x only).")
    return VehicleInputs(vehicle="", where="default channel", x=loader.load(info, VEHICLE_CFC),
                         start_s=loader.time_zero_s)


LATER_IMPACT_FRACTION: float = 0.25
"""A vehicle pulse beyond the criteria's span (:data:`crashdash.severity.record.CRITERIA_SPAN_S`) that reaches this
fraction of its peak within the span is pointed out: a second impact the criteria do not read [-]."""


def _later_impact(loader: ChannelLoader, pulse: ProcessedPulse | None, notes: list[str]) -> None:
    """Note where the analysed pulse, after the criteria's span, reaches :data:`LATER_IMPACT_FRACTION` of its peak
    within the span (nothing without a pulse or when the record ends within the span)."""
    if pulse is None:
        return
    span = loader.span(pulse.time_s, pulse.contact_time_s)
    inside, after = np.abs(pulse.accel_mps2[span]), np.abs(pulse.accel_mps2[span.stop:])
    if not after.size or not inside.size:
        return
    i = int(np.argmax(after))
    when_s = pulse.time_s[span.stop + i] + pulse.contact_time_s - loader.time_zero_s
    if after[i] >= LATER_IMPACT_FRACTION * float(inside.max()):
        notes.append(f"The vehicle pulse reaches {after[i] / G_MPS2:.3g} g at {when_s:.3g} "
                     f"s after contact, after the span the criteria read ({inside.max() / G_MPS2:.3g} g peak within "
                     "it): a later impact is not in the criteria.")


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
        span = loader.span(pulse.time_s, pulse.contact_time_s)
        return (pulse.time_s[span] + pulse.contact_time_s, pulse.accel_mps2[span],
                "+".join(getattr(pulse, "channels_used", ()) or ()) or "analysed pulse", pulse.v0_mps,
                m.max_crush_m, m.time_of_max_crush_s)
    drive = _tested_vehicle_pulse(loader, record, vehicle)
    if drive is None:
        inp = vehicle_inputs(loader, vehicle, parts=DRIVE_PARTS, cfc=OCCUPANT_DRIVE_CFC)
        if inp.x is None:
            return None
        drive = (inp.x.time_s, inp.x.values, inp.x.name)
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
    span = loader.span(sig.time_s)
    return sig.time_s[span], a[span], "+".join(choice.channels)


def _compute(compute: Compute, keys: tuple[str, ...], inputs: Any, who: str) -> tuple[CriterionValue, ...]:
    """One criterion family (its ``keys``); data it cannot use (a record too short for its window …) give null
    values with the reason instead of stopping the others."""
    try:
        return compute(inputs)
    except CrashDataError as exc:
        return tuple(CriterionValue(key=key, label=key, value=None, unit="", reason=f"{key} ({who}) not computed: {exc}")
                     for key in keys)


def _with_published(values: list[CriterionValue], published: Published | None, notes: list[str]
                    ) -> tuple[CriterionValue, ...]:
    """The dummy's criteria, each with the lab's value for it (:func:`published_values`)."""
    if published is None:
        return tuple(values)
    matched, why = published_values(published)
    notes.extend(why)
    return tuple(dataclasses.replace(c, published=matched[c.key]) if c.key in matched else c for c in values)


def _asi_class(c: CriterionValue | None) -> str | None:
    """EN 1317-2 class of an ASI value (None without one)."""
    value = None if c is None else finite_or_none(c.value)
    return None if value is None else _asi.asi_class(value)


def _pulse_names(record: CrashRecord, pulse: ProcessedPulse | None, vehicle: str) -> tuple[str, ...]:
    """The channels of the vehicle pulse: the analysed pulse's, else the ones ``analyze`` would average
    (:func:`crashdash.channels.choose_vehicle_channels`); () when they belong to another vehicle."""
    from crashdash.channels import choose_vehicle_channels

    names = tuple(getattr(pulse, "channels_used", ()) or ()) if pulse is not None else ()
    if not names and pulse is None:
        try:
            names = choose_vehicle_channels(record).channels
        except CrashDataError:
            return ()
    known = set(record.channel_names())
    if not names or any(n not in known or record.info(n).vehicle not in (vehicle, "") for n in names):
        return ()
    return names


def _vehicle_criteria(loader: ChannelLoader, record: CrashRecord, pulse: ProcessedPulse | None, vehicle: str,
                      notes: list[str]) -> tuple[list[CriterionValue], VehicleInputs, tuple[str, ...]]:
    """The vehicle criteria, each from the accelerometers its registry entry names (``source``): the roadside
    indices from the CG accelerometer when the file has one (EN 1317-1, MASH), the occupant-compartment ones (and
    the roadside ones without a CG accelerometer) from the vehicle pulse, the channels the analysis averages.

    Returns (values in registry order, the roadside indices' inputs, the vehicle pulse's channels)."""
    names = _pulse_names(record, pulse, vehicle)
    at_pulse = mean_vehicle_inputs(loader, vehicle, names) if names else VehicleInputs(vehicle, "", None)
    if at_pulse.x is None:
        at_pulse = vehicle_inputs(loader, vehicle)
    if at_pulse.x is None:
        at_pulse = _fallback_vehicle(loader, record, pulse, notes)
    at_cg = vehicle_inputs(loader, vehicle, parts=("vehicle_cg",))
    pulse_text = ", ".join(ch.name for ch in (at_pulse.x,) if ch is not None)
    if at_cg.x is None:
        at_cg = at_pulse
        if at_pulse.x is not None and at_pulse.where not in ("analysed pulse", "default channel"):
            notes.append(f"No CG accelerometer: every vehicle index reads the vehicle pulse ({pulse_text}, "
                         f"{at_pulse.where.replace('_', ' ')}, CFC {at_pulse.x.cfc}).")
    elif at_pulse.x is not None and at_pulse.x.name != at_cg.x.name:
        notes.append(f"ASI, THIV, PHD, OIV and ORA read the CG accelerometer ({at_cg.x.name}): EN 1317-1 and MASH "
                     f"define them at the vehicle's centre of gravity. OLC and the vehicle 3 ms clip read the vehicle "
                     f"pulse of the analysis ({pulse_text}, {at_pulse.where.replace('_', ' ')}).")
    by_key: dict[str, CriterionValue] = {}
    for source, inputs in (("cg", at_cg), ("pulse", at_pulse)):
        for compute, keys in families("vehicle", source):
            by_key.update((c.key, c) for c in _compute(compute, keys, inputs, "vehicle"))
    ordered = [by_key[k] for _, keys in families("vehicle") for k in keys if k in by_key]
    return ordered, at_cg, (names if at_pulse.x is not None and names else
                            (() if at_pulse.x is None else (at_pulse.x.name,)))


def severity_for_record(record: CrashRecord, *, pulse: ProcessedPulse | None = None, slack_m: float | None = None,
                        restraint_hz: float | None = None, occupant: bool = True,
                        published: dict[tuple[str, str], Published] | None = None,
                        protocol: str | None = AUTO) -> SeverityReport:
    """Every severity and injury criterion the record's channels allow, judged by the test's protocol.

    Parameters
    ----------
    record : the test as read (any reader) [-]
    pulse : the analysed vehicle pulse (:func:`crashdash.pulse.process_pulse`) [-]; gives the contact instant, the
        vehicle, the vehicle pulse of the occupant-compartment criteria, and drives the occupant model. None: time
        zero from the file, the vehicle's own channels (the ones ``analyze`` would average)
    slack_m, restraint_hz : the paper occupant model's defaults δ [m] and f [Hz] (None: the analysis defaults)
    occupant : also hold the occupant model against each dummy's chest X [-] (the slow part, ≈ 0.5 s per dummy)
    published : published values by (vehicle, seat) [-]; None: those the record carries (EV5 OCCUPANT lines)
    protocol : whose limits the criteria carry [-]: ``auto`` or None (default: the test's type chooses,
        :func:`crashdash.severity.protocols.choose_protocol`), or a protocol key (``all``, ``frontal``,
        ``roadside``, ``fmvss208``, ``euroncap``, ``en1317``, ``mash``)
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
    vehicle_values, vin, pulse_channels = _vehicle_criteria(loader, record, pulse, vehicle, notes)
    _later_impact(loader, pulse, notes)
    pub = published_for_record(record) if published is None else published
    sizes = {k: p.size for k, p in pub.items()}
    dummies: list[DummySeverity] = []
    comparisons: list[OccupantVsDummy] = []
    for d in dummy_inputs(loader, sizes):
        values: list[CriterionValue] = []
        for compute, keys in families("dummy"):
            values.extend(_compute(compute, keys, d, d.position))
        p = pub.get((d.vehicle, d.position))
        if d.size == "":
            notes.append(f"{d.position}: the dummy size is not given; the Hybrid III 50th-male limits are shown.")
        dummies.append(DummySeverity(position=d.position, vehicle=d.vehicle, size=d.size,
                                     criteria=_with_published(values, p, notes), published=p, inputs=d))
        if occupant:
            _occupant_vs_dummy(loader, record, d, values, pulse, pulse_vehicle, slack, freq, comparisons, notes)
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
    asi_2010 = next((c for c in vehicle_values if c.key == "asi_2010"), None)
    asi_1998 = next((c for c in vehicle_values if c.key == "asi_1998"), None)
    report = SeverityReport(source=record.source, vehicle=vehicle, accelerometer=vin.where, time_zero_s=t0,
                            vehicle_criteria=tuple(vehicle_values), dummies=tuple(dummies),
                            occupant_vs_dummy=tuple(comparisons), notes=tuple(dict.fromkeys(notes)),
                            vehicle_inputs=vin, asi_class=_asi_class(asi_2010) or _asi_class(asi_1998),
                            asi_1998_class=_asi_class(asi_1998), pulse_channels=pulse_channels,
                            auto_protocol=choose_protocol(record.metadata))
    return apply_protocol(report, AUTO if protocol is None else protocol)


def _occupant_vs_dummy(loader: ChannelLoader, record: CrashRecord, d: DummyInputs, values: list[CriterionValue],
                       pulse: ProcessedPulse | None, pulse_vehicle: str | None, slack: float, freq: float,
                       comparisons: list[OccupantVsDummy], notes: list[str]) -> None:
    """The paper's occupant model against dummy ``d``'s chest X, appended to ``comparisons`` (or a note why not)."""
    if "x" not in d.chest:
        notes.append(f"occupant vs dummy ({d.position}): the dummy has no chest X acceleration channel.")
        return
    drive = _drive(loader, record, d.vehicle, pulse, pulse_vehicle)
    if drive is None:
        notes.append(f"occupant vs dummy ({d.position}): vehicle {d.vehicle} has no X acceleration channel to "
                     "drive the occupant model.")
        return
    t_v, a_v, name_v, v0, crush, tm = drive
    clip = next((c.value for c in values if c.key == "chest_3ms_g"), None)
    try:
        from crashdash.severity.occupant_dummy import occupant_vs_dummy  # the occupant lab loads with a dummy only

        comparisons.append(occupant_vs_dummy(
            t_v, a_v, d.chest["x"].time_s, d.chest["x"].values, position=d.position, vehicle=d.vehicle,
            chest_channel=d.chest["x"].name, pulse_channel=name_v, slack_m=slack, restraint_hz=freq, v0_mps=v0,
            crush_m=crush, tm_s=tm, chest_3ms_g=clip, chest_cfc=CHEST_CFC, start_s=loader.time_zero_s))
    except CrashDataError as exc:
        notes.append(f"occupant vs dummy ({d.position}): {exc}")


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
