"""Which channels of a record feed which criterion, and how each is prepared (offset, CFC per SAE J211 / FMVSS 208).

| criterion input | channels (:meth:`CrashRecord.find`) | CFC |
|---|---|---|
| roadside indices (ASI, THIV, PHD, OIV, ORA) | vehicle acceleration x/y/z at the centre of gravity (EN 1317-1, MASH), else the vehicle pulse below; yaw rate (angular velocity z) | 180 (EN 1317-1, NCHRP 350) |
| occupant-compartment indices (OLC, vehicle 3 ms clip) | the vehicle pulse: the channels the analysis averages (left/right rear-seat or sill X mean, :func:`mean_vehicle_inputs`), else the first of rear seat, sill, CG | 180 (Euro NCAP) |
| occupant model's vehicle pulse | vehicle acceleration x, rear seat or sill first (the occupant's seat), else CG | 60 (SAE J211: collision-simulation input) |
| head (HIC) | dummy head acceleration x/y/z | 1000 |
| chest 3 ms clip, occupant vs dummy | dummy chest acceleration x/y/z | 180 |
| chest deflection | dummy chest displacement | 180 |
| femur | dummy femur force (axial, z) | 600 |
| Nij | dummy upper-neck Fx, Fz, My | 600 |

Every channel is read from 1 s before to 3 s after contact (:data:`CRITERIA_LEAD_S`, :data:`CRITERIA_SPAN_S`) and
loses its offset, the mean of its samples before time zero (contact), when it has at least 10 of them.
A class the sample rate does not allow (fs < 9.9·CFC) is lowered to the highest allowed class, with a note.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError
from crashdash.filters import CFC_CLASSES, MIN_SAMPLES_PER_3DB, cfc_filter
from crashdash.preprocess import remove_offset
from crashdash.record import ChannelInfo, CrashRecord
from crashdash.severity._common import on_grid
from crashdash.severity._inputs import Channel, DummyInputs, VehicleInputs

VEHICLE_CFC: int = 180
OCCUPANT_DRIVE_CFC: int = 60
HEAD_CFC: int = 1000
CHEST_CFC: int = 180
DEFLECTION_CFC: int = 180
FEMUR_CFC: int = 600
NECK_CFC: int = 600
MIN_OFFSET_SAMPLES: int = 10
"""Fewest pre-zero samples for the offset to be removed."""
CRITERIA_LEAD_S: float = 1.0
"""The criteria read a channel from at most this long before contact (its offset is the mean of these samples) [s]."""
CRITERIA_SPAN_S: float = 3.0
"""... to at most this long after contact [s]. A crash test's impact, rebound and dummy motion lie well within it
(NCAP and FMVSS 208 records run 0.3–0.5 s after contact, EN 1317 and MASH tests 1–2 s); a longer record (a logger's
whole recording) is cut there, so the criteria's filters and working arrays grow with the impact, not with the
record. The pulse and the models still use the whole record."""

VEHICLE_PARTS: tuple[str, ...] = ("vehicle_cg", "rear_seat_left", "rear_seat_right", "sill_left", "sill_right")
"""Where the vehicle indices look for accelerometers, best first (EN 1317 and NCHRP 350 use the centre of gravity)."""
DRIVE_PARTS: tuple[str, ...] = ("rear_seat_left", "rear_seat_right", "sill_left", "sill_right", "vehicle_cg")
"""Where the occupant model's vehicle pulse comes from, best first."""


class ChannelLoader:
    """Loads, offsets and filters channels of one record once each, collecting notes.

    Parameters
    ----------
    record : the file as read [-]
    time_zero_s : contact instant in the file's time base [s] (offset from the samples before it)
    """

    def __init__(self, record: CrashRecord, time_zero_s: float) -> None:
        self.record = record
        self.time_zero_s = time_zero_s
        self.notes: list[str] = []
        self._cache: dict[tuple[str, int | None], Channel | None] = {}
        self._cut_noted = False

    def span(self, time_s: NDArray[np.float64], origin_s: float = 0.0) -> slice:
        """The samples of ``time_s`` (increasing, ``origin_s`` + ``time_s`` on the file's time base [s]) the criteria
        read: from :data:`CRITERIA_LEAD_S` before contact to :data:`CRITERIA_SPAN_S` after it (a slice, so a view, no
        copy). A record that runs longer is noted once.

        Parameters
        ----------
        time_s : sample times [s]
        origin_s : where ``time_s = 0`` lies on the file's time base [s] (a pulse's times are relative to its
            contact instant: pass ``pulse.contact_time_s``)
        """
        zero = self.time_zero_s - origin_s  # contact on the axis of time_s
        lo = int(np.searchsorted(time_s, zero - CRITERIA_LEAD_S, side="left"))
        hi = int(np.searchsorted(time_s, zero + CRITERIA_SPAN_S, side="right"))
        if (lo > 0 or hi < time_s.size) and not self._cut_noted:
            self._cut_noted = True
            self.notes.append(f"The record runs from {time_s[0] - zero:.3g} s to "
                              f"{time_s[-1] - zero:.3g} s around contact: the criteria read "
                              f"{-CRITERIA_LEAD_S:g} s to {CRITERIA_SPAN_S:g} s of it, where a crash test's impact "
                              "lies (the pulse and the models use the whole record).")
        return slice(lo, hi)

    def load(self, info: ChannelInfo, cfc: int | None) -> Channel | None:
        """The channel offset-corrected and filtered, or None (with a note) when it cannot be loaded."""
        key = (info.name, cfc)
        if key in self._cache:
            return self._cache[key]
        try:
            s = self.record.series(info.name)
            span = self.span(s.time_s)
            time_s = np.asarray(s.time_s[span], dtype=np.float64)
            values = np.asarray(s.values[span], dtype=np.float64)
            if values.size < 2:
                raise CrashDataError(f"it has no samples within {CRITERIA_LEAD_S:g} s before to "
                                     f"{CRITERIA_SPAN_S:g} s after contact.")
            offset = remove_offset(time_s, values, contact_time_s=self.time_zero_s, guard_s=0.0)
            if offset.n_samples >= MIN_OFFSET_SAMPLES:
                values = offset.accel_mps2
            used = cfc
            if cfc is not None:
                allowed = [c for c in CFC_CLASSES if s.sample_rate_hz >= MIN_SAMPLES_PER_3DB * 1.65 * c and c <= cfc]
                used = allowed[-1] if allowed else None
                if used != cfc:
                    self.notes.append(f"{info.name} ({info.description}) is sampled at {s.sample_rate_hz:g} Hz, too "
                                      f"slow for CFC {cfc}; filtered at {'CFC ' + str(used) if used else 'none'}.")
                if used is not None:
                    values = cfc_filter(values, fs_hz=s.sample_rate_hz, cfc=used)
            ch: Channel | None = Channel(name=info.name, time_s=time_s, values=values,
                                         cfc=used, si_unit=s.si_unit)
        except CrashDataError as exc:
            self.notes.append(f"channel {info.name} ({info.description}) not used: {exc}")
            ch = None
        self._cache[key] = ch
        return ch


def _best(channels: Iterable[ChannelInfo]) -> ChannelInfo | None:
    """Primary channels first, then file order."""
    items = list(channels)
    if not items:
        return None
    return sorted(items, key=lambda c: 0 if c.primary else 1)[0]


def vehicles(record: CrashRecord) -> list[str]:
    """The vehicles that carry acceleration channels, in file order."""
    seen: dict[str, None] = {}
    for c in record.find(body="vehicle", quantity="acceleration"):
        seen.setdefault(c.vehicle, None)
    return list(seen)


def vehicle_inputs(loader: ChannelLoader, vehicle: str, *, parts: tuple[str, ...] = VEHICLE_PARTS,
                   cfc: int = VEHICLE_CFC) -> VehicleInputs:
    """The accelerometers of one vehicle for the vehicle indices: x (required), y, z from the first part in
    ``parts`` that has an x channel, and the yaw rate when the file has one."""
    rec = loader.record
    accel = rec.find(body="vehicle", vehicle=vehicle, quantity="acceleration")
    for part in parts:
        x = _best(c for c in accel if c.part == part and c.axis == "x")
        if x is None:
            continue
        y = _best(c for c in accel if c.part == part and c.axis == "y")
        z = _best(c for c in accel if c.part == part and c.axis == "z")
        yaw = _best(rec.find(body="vehicle", vehicle=vehicle, quantity="angular_velocity", axis="z"))
        return VehicleInputs(vehicle=vehicle, where=part, x=loader.load(x, cfc),
                             y=None if y is None else loader.load(y, cfc), z=None if z is None else loader.load(z, cfc),
                             yaw_rate=None if yaw is None else loader.load(yaw, cfc), start_s=loader.time_zero_s)
    return VehicleInputs(vehicle=vehicle, where="", x=None, start_s=loader.time_zero_s)


def _mean(channels: list[Channel]) -> Channel:
    """The sample-by-sample mean of prepared channels on the first one's grid, named ``a+b``."""
    first = channels[0]
    if len(channels) == 1:
        return first
    total = np.zeros_like(first.values)
    for ch in channels:
        total += on_grid(first.time_s, ch.time_s, ch.values)
    cfcs = {ch.cfc for ch in channels}
    return Channel(name="+".join(ch.name for ch in channels), time_s=first.time_s, values=total / len(channels),
                   cfc=cfcs.pop() if len(cfcs) == 1 else min((c for c in cfcs if c is not None), default=None),
                   si_unit=first.si_unit)


def mean_vehicle_inputs(loader: ChannelLoader, vehicle: str, names: Iterable[str], *,
                        cfc: int = VEHICLE_CFC) -> VehicleInputs:
    """The vehicle pulse as the vehicle indices' inputs: the mean of the X channels ``names`` (the channels the
    analysis averages, :func:`crashdash.channels.choose_vehicle_channels`), each offset-corrected and filtered at
    ``cfc``, and the mean of the same locations' Y and Z channels when every location has one.

    Parameters
    ----------
    loader : the record's channel loader [-]
    vehicle : the vehicle number [-]
    names : the X acceleration channels of the pulse [-]
    cfc : CFC class of the vehicle indices [-]
    """
    rec = loader.record
    infos = [rec.info(n) for n in names]
    xs = [ch for ch in (loader.load(info, cfc) for info in infos) if ch is not None]
    if not infos or len(xs) != len(infos):
        return VehicleInputs(vehicle=vehicle, where="", x=None, start_s=loader.time_zero_s)
    accel = rec.find(body="vehicle", vehicle=vehicle, quantity="acceleration")

    def other(axis: str) -> Channel | None:
        found = [_best(c for c in accel if c.part == info.part and info.part and c.axis == axis) for info in infos]
        if any(f is None for f in found):
            return None
        loaded = [loader.load(f, cfc) for f in found if f is not None]
        return None if any(ch is None for ch in loaded) else _mean([ch for ch in loaded if ch is not None])

    parts = [info.part or info.name for info in infos]
    where = parts[0] if len(parts) == 1 else "mean of " + " and ".join(parts)
    yaw = _best(rec.find(body="vehicle", vehicle=vehicle, quantity="angular_velocity", axis="z"))
    return VehicleInputs(vehicle=vehicle, where=where, x=_mean(xs), y=other("y"), z=other("z"),
                         yaw_rate=None if yaw is None else loader.load(yaw, cfc), start_s=loader.time_zero_s)


def dummy_inputs(loader: ChannelLoader, sizes: dict[tuple[str, str], str] | None = None) -> list[DummyInputs]:
    """One :class:`DummyInputs` per (vehicle, seat) that carries dummy channels, in file order."""
    rec = loader.record
    seats: dict[tuple[str, str], list[ChannelInfo]] = {}
    for c in rec.find(body="dummy"):
        seats.setdefault((c.vehicle, c.position), []).append(c)
    out = []
    for (vehicle, position), chans in seats.items():
        def pick(part: str, quantity: str, axis: str | None = None) -> ChannelInfo | None:
            return _best(c for c in chans if c.part == part and c.quantity == quantity
                         and (axis is None or c.axis == axis))

        def axes(part: str, cfc: int) -> dict[str, Channel]:
            found: dict[str, Channel] = {}
            for axis in ("x", "y", "z", "resultant"):
                info = pick(part, "acceleration", axis)
                ch = None if info is None else loader.load(info, cfc)
                if ch is not None:
                    found[axis] = ch
            return found

        deflection = pick("chest_deflection", "displacement") or pick("chest", "displacement")
        neck: dict[str, Channel] = {}
        for quantity, prefix in (("force", "f"), ("moment", "m")):
            for axis in "xyz":
                info = pick("neck_upper", quantity, axis)
                ch = None if info is None else loader.load(info, NECK_CFC)
                if ch is not None:
                    neck[prefix + axis] = ch
        femurs = {}
        for side in ("left", "right"):
            info = pick(f"femur_{side}", "force", "z") or pick(f"femur_{side}", "force")
            femurs[side] = None if info is None else loader.load(info, FEMUR_CFC)
        out.append(DummyInputs(
            position=position or "unknown seat", vehicle=vehicle, size=(sizes or {}).get((vehicle, position), ""),
            head=axes("head", HEAD_CFC), chest=axes("chest", CHEST_CFC),
            chest_deflection=None if deflection is None else loader.load(deflection, DEFLECTION_CFC),
            femur_left=femurs["left"], femur_right=femurs["right"], neck=neck))
    return out
