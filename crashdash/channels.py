"""Which channels of a test make the vehicle pulse, and what else the test measured: barrier force and engine.

The one place that chooses and averages vehicle accelerometers, sums barrier load cells and finds the engine
channel (docs/theory/real-files.md). Everything here asks the record's channel taxonomy
(:meth:`crashdash.record.CrashRecord.find`), never a description text.

* :func:`choose_vehicle_channels`: the user's channels, else the mean of the left/right primary X accelerometers
  at the rear seat (else at the sills) of the tested vehicle when both load and look valid, else the record's
  default channel; with the reason in one line.
* :func:`mean_signal`: the sample-by-sample mean of several acceleration channels (the rigid-body estimate).
* :func:`process_record`: :func:`crashdash.pulse.process_pulse` on that pulse with t = 0 as the file defines it,
  plus the total barrier force and the engine X acceleration on the same grid and CFC.
* :func:`channel_spread`: the chosen channels one by one with the same contact instant: their spread in peak
  deceleration and in maximum crush C, with a warning where they disagree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError
from crashdash.filters import cfc_filter
from crashdash.preprocess import remove_offset
from crashdash.pulse import (VEHICLE_PEAK_RANGE_G, ProcessedPulse, PulseSettings, balance_warnings, process_pulse,
                             pulse_metrics)
from crashdash.record import ChannelInfo, CrashRecord, Signal
from crashdash.units import G_MPS2

PAIRS: tuple[tuple[str, str, str], ...] = (
    ("rear_seat_left", "rear_seat_right", "rear-seat crossmember"),
    ("sill_left", "sill_right", "sill"),
)
"""Left/right accelerometer pairs whose mean is the rigid-body pulse, in order of preference (docs/theory/real-files.md)."""

SPREAD_WARNING_CRUSH: float = 0.10
"""Channels whose maximum crush C differ by more than this fraction of the mean pulse's C are reported [-]."""
SPREAD_WARNING_PEAK: float = 0.20
"""Channels whose peak deceleration differ by more than this fraction of the mean pulse's peak are reported [-]."""


@dataclass(frozen=True)
class ChannelChoice:
    """The channels that make the vehicle pulse and why.

    Attributes
    ----------
    channels : channel names; the pulse is their mean (one name: that channel alone)
    reason : one human line: which channels and why
    warnings : channels passed over and why, one line each
    """

    channels: tuple[str, ...]
    reason: str
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class ChannelSpread:
    """The chosen channels processed one by one (same settings, same contact instant as their mean).

    Attributes
    ----------
    channels : channel names
    peak_decel_g : each channel's peak deceleration [g]
    max_crush_m : each channel's maximum crush C [m] (``None`` where its velocity never reaches zero)
    peak_spread_g : largest minus smallest peak [g]
    crush_spread_m : largest minus smallest C [m] (``None`` when a channel has no C)
    warnings : a line when the channels disagree beyond :data:`SPREAD_WARNING_CRUSH` / :data:`SPREAD_WARNING_PEAK`
    traces : each channel's processed pulse as (time since contact [s], acceleration [m/s²]), for the overlay
    """

    channels: tuple[str, ...]
    peak_decel_g: tuple[float, ...]
    max_crush_m: tuple[float | None, ...]
    peak_spread_g: float
    crush_spread_m: float | None
    warnings: tuple[str, ...] = ()
    traces: tuple[tuple[NDArray[np.float64], NDArray[np.float64]], ...] = field(default=(), repr=False,
                                                                                compare=False)

    def to_dict(self) -> dict[str, float | None]:
        """The ``channel_spread`` object of ``analyze --json``: ``{"peak_decel_g": …, "max_crush_m": …}``."""
        return {"peak_decel_g": float(self.peak_spread_g),
                "max_crush_m": None if self.crush_spread_m is None else float(self.crush_spread_m)}


def parse_channel_list(text: str | Sequence[str] | None) -> tuple[str, ...] | None:
    """Channel names from ``"093,094"`` (or a list); ``None`` for none given.

    Parameters
    ----------
    text : comma-separated channel names, or a sequence of names [-]
    """
    if text is None:
        return None
    parts = text.split(",") if isinstance(text, str) else [str(p) for p in text]
    names = tuple(dict.fromkeys(p.strip() for p in parts if p.strip()))
    if not names:
        raise CrashDataError("No channel named: give one channel or several separated by commas (e.g. 093,094).")
    return names


def _check_channel(record: CrashRecord, name: str) -> ChannelInfo:
    info = record.info(name)
    if not info.is_acceleration:
        raise CrashDataError(f"{record.display_name}: channel {name} ({info.description}) is in {info.unit}, not an "
                             "acceleration; the vehicle pulse needs accelerometers.")
    return info


SignalMemo = dict[str, Signal]
"""Signals already loaded during one analysis (a channel file is parsed once, not once per step)."""


def _load(record: CrashRecord, name: str, memo: SignalMemo | None) -> Signal:
    if memo is None:
        return record.signal(name)
    if name not in memo:
        memo[name] = record.signal(name)
    return memo[name]


def _valid(record: CrashRecord, info: ChannelInfo, memo: SignalMemo | None = None) -> str:
    """Why a vehicle accelerometer should not enter the default mean (``""`` when it may)."""
    if info.status.upper() not in ("", "AM"):
        return f"data status {info.status}"
    try:
        sig = _load(record, info.name, memo)
    except CrashDataError as exc:
        return str(exc)
    peak = float(np.max(np.abs(sig.accel_mps2 - np.median(sig.accel_mps2)))) / G_MPS2
    low, high = VEHICLE_PEAK_RANGE_G
    if not low <= peak <= high:
        return f"raw peak {peak:.3g} g is outside {low:g}–{high:g} g"
    return ""


def choose_vehicle_channels(record: CrashRecord, channels: Sequence[str] | str | None = None, *,
                            memo: SignalMemo | None = None) -> ChannelChoice:
    """The channels whose mean is the vehicle pulse.

    Parameters
    ----------
    record : the test as read [-]
    channels : the user's choice (names, or ``"093,094"``); ``None`` for the default rule [-]
    memo : signals loaded so far in this analysis, filled as channels are loaded [-]

    Notes
    -----
    Default rule: the tested vehicle is the one of the record's default channel (else ``"1"``). Among its structure
    X accelerometers that are primary, the first left/right pair of :data:`PAIRS` (rear-seat crossmember, then sill)
    whose two channels load, have status ``AM`` (or none) and a raw peak within
    :data:`crashdash.pulse.VEHICLE_PEAK_RANGE_G` is averaged. Without such a pair the record's default channel is used
    alone, as before.
    """
    requested = parse_channel_list(channels)
    if requested:
        for name in requested:
            _check_channel(record, name)
        if len(requested) == 1:
            return ChannelChoice(requested, f"Vehicle pulse: channel {requested[0]}, as chosen.")
        return ChannelChoice(requested, f"Vehicle pulse: mean of channels {', '.join(requested)}, as chosen.")
    default = record.default_channel
    vehicle = record.info(default).vehicle or "1"
    notes: list[str] = []
    for left_part, right_part, where in PAIRS:
        found = {}
        for part in (left_part, right_part):
            hits = record.find(body="vehicle", vehicle=vehicle, quantity="acceleration", axis="x", primary=True,
                               part=part)
            usable = []
            for info in hits:
                why = _valid(record, info, memo)
                if why:
                    notes.append(f"Channel {info.name} ({info.description}) not used for the pulse: {why}.")
                else:
                    usable.append(info)
            if usable:
                found[part] = usable[0]
        if len(found) == 2:
            left, right = found[left_part], found[right_part]
            return ChannelChoice(
                (left.name, right.name),
                f"Vehicle pulse: mean of the left and right {where} X accelerometers {left.name} and {right.name} "
                "(the rigid-body estimate: their mean cancels most of the pitch and yaw each one sees).",
                tuple(notes))
        if len(found) == 1:
            only = next(iter(found.values()))
            notes.append(f"Only one {where} X accelerometer ({only.name}) is usable, so no left/right mean there.")
    info = record.info(default)
    reason = f"Vehicle pulse: channel {default} ({info.description}) alone"
    reason += (", the record's default: no usable left/right pair of rear-seat or sill X accelerometers."
               if any(c.body for c in record.channels) else ", the record's default channel.")
    return ChannelChoice((default,), reason, tuple(notes))


def mean_signal(record: CrashRecord, channels: Sequence[str], *, memo: SignalMemo | None = None) -> Signal:
    """The sample-by-sample mean of several acceleration channels, on the first one's time grid.

    Channels sampled differently are interpolated linearly onto the first channel's grid where all of them have
    data (with a warning); one channel is returned as it is.

    Parameters
    ----------
    record : the test as read [-]
    channels : channel names, at least one [-]
    memo : signals loaded so far in this analysis [-]

    Raises
    ------
    CrashDataError
        For an unknown or non-acceleration channel, or channels whose time spans do not overlap.
    """
    names = tuple(channels)
    if not names:
        raise CrashDataError("mean_signal needs at least one channel.")
    for name in names:
        _check_channel(record, name)
    signals = [_load(record, n, memo) for n in names]
    if len(signals) == 1:
        return signals[0]
    first = signals[0]
    lo = max(float(s.time_s[0]) for s in signals)
    hi = min(float(s.time_s[-1]) for s in signals)
    keep = (first.time_s >= lo - 1e-12) & (first.time_s <= hi + 1e-12)
    if keep.sum() < 16:
        raise CrashDataError(f"Channels {', '.join(names)} do not share a time span; average channels recorded "
                             "together.")
    t = first.time_s[keep]
    notes: list[str] = []
    total = np.zeros_like(t)
    for s in signals:
        same = s.time_s.size == first.time_s.size and np.allclose(s.time_s, first.time_s, rtol=0, atol=1e-9)
        if same:
            total += s.accel_mps2[keep]
        else:
            total += np.interp(t, s.time_s, s.accel_mps2)
            notes.append(f"{s.name}: sampled differently from {first.name}; interpolated onto its time grid for "
                         "the mean.")
        notes.extend(s.warnings)
    return Signal(name=" + ".join(names) + " mean", time_s=t, accel_mps2=total / len(signals),
                  sample_rate_hz=first.sample_rate_hz, unit_in_file=first.unit_in_file,
                  warnings=tuple(dict.fromkeys(notes)))


def time_zero_source(record: CrashRecord) -> str | None:
    """``"file"`` when the record's format defines t = 0 as contact, ``"metadata"`` when its metadata say so, else
    ``None``.

    Parameters
    ----------
    record : the test as read [-]
    """
    if record.metadata.time_zero != "contact":
        return None
    if record.metadata.extra.get("time_zero_channel"):  # ISO-MME: a ZERO channel marks t = 0 (readers/isomme.py)
        return "channel"
    return "metadata" if record.format == "delimited" else "file"


def barrier_cells(record: CrashRecord) -> tuple[ChannelInfo, ...]:
    """The barrier's X load cells (NHTSA: vehicle 0, sensor LC, axis XG, unit NWT; ISO-MME: ``B…FBAR…FOX``).

    Parameters
    ----------
    record : the test as read [-]
    """
    return record.find(body="barrier", part="barrier_cell", quantity="force", axis="x")


def engine_channel(record: CrashRecord, vehicle: str = "1") -> ChannelInfo | None:
    """The engine X accelerometer of a vehicle (primary first), ``None`` when the test has none.

    Parameters
    ----------
    record : the test as read [-]
    vehicle : test-object number [-]
    """
    hits = record.find(body="vehicle", vehicle=vehicle, part="engine", quantity="acceleration", axis="x")
    return min(hits, key=lambda c: not c.primary) if hits else None


def _filtered(y: NDArray[np.float64], fs_hz: float, settings: PulseSettings) -> NDArray[np.float64]:
    cfc = settings.cfc if settings.cfc is not None else None
    if settings.route == "gaussian":
        cfc = 60  # the Gaussian route has no CFC of its own: second measurements use the whole-vehicle class
    return cfc_filter(y, fs_hz=fs_hz, cfc=cfc) if cfc is not None else y


def _on_grid(pulse: ProcessedPulse, t_file: NDArray[np.float64], y: NDArray[np.float64],
             what: str) -> tuple[NDArray[np.float64], list[str]]:
    grid = pulse.time_s + pulse.contact_time_s
    notes = []
    if t_file[0] > grid[0] + 1e-9 or t_file[-1] < grid[-1] - 1e-9:
        notes.append(f"The {what} covers {t_file[0]:g} … {t_file[-1]:g} s only; it is taken as zero outside.")
    return np.interp(grid, t_file, y, left=0.0, right=0.0), notes


def barrier_force(record: CrashRecord, pulse: ProcessedPulse) -> tuple[NDArray[np.float64] | None, tuple[str, ...],
                                                                      tuple[str, ...]]:
    """Total barrier force on the pulse's grid: the sum of the X load cells, offset-free, at the pulse's CFC.

    Parameters
    ----------
    record : the test as read [-]
    pulse : the processed vehicle pulse (its contact instant, grid, CFC and offset setting are used) [-]

    Returns
    -------
    (force_n, steps, warnings) : the total force [N], positive in compression (``None`` without cells), and one line
        per step / warning
    """
    cells = barrier_cells(record)
    if not cells:
        return None, (), ()
    first = record.series(cells[0].name)
    t = first.time_s
    total = np.zeros_like(t)
    dead = 0
    notes: list[str] = []
    for info in cells:
        s = first if info.name == first.name else record.series(info.name)
        y = s.values if s.time_s.size == t.size and np.allclose(s.time_s, t, rtol=0, atol=1e-9) \
            else np.interp(t, s.time_s, s.values, left=0.0, right=0.0)
        if np.ptp(y) == 0.0:
            dead += 1
            continue
        if pulse.settings.remove_offset:
            y = remove_offset(t, y, contact_time_s=pulse.contact_time_s).accel_mps2
        total += y
    if dead == len(cells):
        return None, (), (f"All {len(cells)} barrier load cells are constant (no signal): no barrier force.",)
    force = _filtered(total, first.sample_rate_hz, pulse.settings)
    post = t >= pulse.contact_time_s
    flipped = float(np.trapezoid(force[post], t[post])) < 0.0
    if flipped:
        force = -force
    on_grid, grid_notes = _on_grid(pulse, t, force, "barrier force")
    notes.extend(grid_notes)
    cfc = "CFC 60 (Gaussian route)" if pulse.settings.route == "gaussian" else (
        f"CFC {pulse.settings.cfc:g}" if pulse.settings.cfc is not None else "unfiltered")
    steps = (f"Barrier force: sum of {len(cells) - dead} X load cells"
             + (f" ({dead} constant cells left out)" if dead else "")
             + (", offsets removed" if pulse.settings.remove_offset else "")
             + f", {cfc}" + (", sign flipped to positive in compression" if flipped else "") + ".",)
    return on_grid, steps, tuple(notes)


def engine_accel(record: CrashRecord, pulse: ProcessedPulse, vehicle: str = "1") -> tuple[
        NDArray[np.float64] | None, str | None, tuple[str, ...]]:
    """The engine X acceleration on the pulse's grid: offset-free, the pulse's sign correction and CFC.

    Parameters
    ----------
    record : the test as read [-]
    pulse : the processed vehicle pulse [-]
    vehicle : test-object number [-]

    Returns
    -------
    (accel_mps2, channel, warnings) : SAE sign [m/s²] and the channel name, or ``(None, None, …)`` without one
    """
    info = engine_channel(record, vehicle)
    if info is None:
        return None, None, ()
    try:
        sig = record.signal(info.name)
    except CrashDataError as exc:
        return None, None, (f"Engine channel {info.name} not used: {exc}",)
    y = sig.accel_mps2
    if pulse.settings.remove_offset:
        y = remove_offset(sig.time_s, y, contact_time_s=pulse.contact_time_s).accel_mps2
    if pulse.sign_flipped:
        y = -y
    y = _filtered(y, sig.sample_rate_hz, pulse.settings)
    on_grid, notes = _on_grid(pulse, sig.time_s, y, f"engine channel {info.name}")
    return on_grid, info.name, tuple(notes)


def process_record(record: CrashRecord, *, v0_mps: float, mass_kg: float | None = None,
                   settings: PulseSettings = PulseSettings(), channels: Sequence[str] | str | None = None,
                   memo: SignalMemo | None = None) -> tuple[ProcessedPulse, ChannelChoice]:
    """The processed vehicle pulse of a test with what else it measured (barrier force, engine).

    Parameters
    ----------
    record : the test as read [-]
    v0_mps : impact speed [m/s], > 0
    mass_kg : vehicle test mass [kg], or ``None``
    settings : processing choices [-]; ``detect_contact=None`` takes t = 0 as the file defines it
    channels : the vehicle channels (one, or several to average); ``None`` for :func:`choose_vehicle_channels`
    memo : signals loaded so far in this analysis (pass the same dict to :func:`channel_spread`) [-]

    Returns
    -------
    (pulse, choice) : the pulse with ``channels_used``, ``contact_source``, ``onset_time_s``, ``barrier_force_n``,
        ``engine_accel_mps2`` and ``engine_channel`` filled, and the channel choice with its reason
    """
    memo = {} if memo is None else memo
    choice = choose_vehicle_channels(record, channels, memo=memo)
    signal = mean_signal(record, choice.channels, memo=memo)
    pulse = process_pulse(signal, v0_mps=v0_mps, mass_kg=mass_kg, settings=settings,
                          time_zero_source=time_zero_source(record),  # type: ignore[arg-type]
                          channels_used=choice.channels)
    force, f_steps, f_notes = barrier_force(record, pulse)
    vehicle = record.info(choice.channels[0]).vehicle or "1"
    engine, engine_name, e_notes = engine_accel(record, pulse, vehicle)
    steps = (choice.reason,) + pulse.steps + f_steps
    if engine_name is not None:
        steps += (f"Engine channel {engine_name}: offset removed, same sign and filter as the pulse.",)
    warnings = choice.warnings + signal.warnings + pulse.warnings + f_notes + e_notes
    pulse = replace(pulse, barrier_force_n=force, engine_accel_mps2=engine, engine_channel=engine_name,
                    steps=steps, warnings=warnings)
    if force is not None:
        pulse = replace(pulse, warnings=pulse.warnings + balance_warnings(pulse_metrics(pulse)))
    return pulse, choice


def channel_spread(record: CrashRecord, pulse: ProcessedPulse, *,
                   memo: SignalMemo | None = None) -> ChannelSpread | None:
    """Each channel of a mean pulse processed alone, with the mean's settings and contact instant.

    Parameters
    ----------
    record : the test as read [-]
    pulse : the processed mean pulse (from :func:`process_record`) [-]
    memo : signals loaded so far in this analysis [-]

    Returns
    -------
    ChannelSpread, or ``None`` for a pulse from one channel
    """
    names = pulse.channels_used
    if len(names) < 2:
        return None
    settings = replace(pulse.settings, contact_time_s=pulse.contact_time_s)
    mean = pulse_metrics(pulse)
    peaks: list[float] = []
    crushes: list[float | None] = []
    traces = []
    for name in names:
        one = process_pulse(_load(record, name, memo), v0_mps=pulse.v0_mps, mass_kg=pulse.mass_kg,
                            settings=settings)
        traces.append((one.time_s, one.accel_mps2))
        m = pulse_metrics(one)
        peaks.append(m.peak_decel_g)
        crushes.append(m.max_crush_m)
    peak_spread = max(peaks) - min(peaks)
    crush_spread = None if any(c is None for c in crushes) else (
        max(c for c in crushes if c is not None) - min(c for c in crushes if c is not None))
    notes: list[str] = []
    listing = ", ".join(f"{n}: {p:.1f} g, C = {'—' if c is None else f'{c * 1e3:.0f} mm'}"
                        for n, p, c in zip(names, peaks, crushes))
    crush_bad = crush_spread is None or (mean.max_crush_m is not None
                                         and crush_spread > SPREAD_WARNING_CRUSH * mean.max_crush_m)
    peak_bad = peak_spread > SPREAD_WARNING_PEAK * mean.peak_decel_g
    if crush_bad or peak_bad:
        notes.append(f"The averaged channels disagree ({listing}): pitch, yaw or local deformation at a sensor; "
                     "the mean is the rigid-body estimate, check the channels one by one.")
    return ChannelSpread(names, tuple(peaks), tuple(crushes), float(peak_spread),
                         None if crush_spread is None or not math.isfinite(crush_spread) else float(crush_spread),
                         tuple(notes), tuple(traces))
