"""What a reader returns: a crash-test record with its channels and metadata (SI units)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from crashdash.errors import CrashDataError


@dataclass(frozen=True)
class ChannelInfo:
    """One channel as listed by a reader (before its samples are loaded).

    Attributes
    ----------
    name : the key used to ask for the channel (e.g. ``"Accel X [g]"`` or the EV5 curve number ``"149"``)
    description : what the channel measures, human-readable (e.g. ``"VEHICLE CG X"``)
    unit : the unit found in the file (e.g. ``"g"``, ``"m/s^2"``); ``""`` when the file does not say
    status : data status flag from the file (EV5 ``AM`` / ``QD``), ``""`` when none
    is_acceleration : True when the channel is an acceleration the pipeline can use
    """

    name: str
    description: str
    unit: str
    status: str = ""
    is_acceleration: bool = True


@dataclass(frozen=True)
class Signal:
    """One channel's samples, converted to SI. Sign is as in the file (no sign correction yet).

    Attributes
    ----------
    name : channel key
    time_s : sample times in the file's time base [s], strictly increasing, uniform
    accel_mps2 : acceleration [m/s²], as signed in the file
    sample_rate_hz : 1 / sample period [Hz]
    unit_in_file : the unit the values had in the file
    warnings : what the reader did to the data (resampling, gap interpolation …), one line each
    """

    name: str
    time_s: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]
    sample_rate_hz: float
    unit_in_file: str
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class TestMetadata:
    """Test-level facts a file may carry; ``None`` when the file does not say.

    Attributes
    ----------
    mass_kg : test mass of the vehicle [kg]
    impact_speed_mps : impact speed v0 [m/s]
    title : one-line description of the test
    extra : any other key/value pairs found (strings, as in the file)
    """

    mass_kg: float | None = None
    impact_speed_mps: float | None = None
    title: str = ""
    extra: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class CrashRecord:
    """A crash-test file (or EV5 file set) as read: its channels, metadata and how to load each channel.

    Attributes
    ----------
    source : file (or folder) name the record came from
    format : reader name, e.g. ``"delimited"`` or ``"nhtsa-ev5"``
    channels : every channel found, in file order
    default_channel : the channel a user most likely wants (the longitudinal vehicle acceleration)
    metadata : test-level facts
    warnings : reader-level warnings, one line each
    """

    source: str
    format: str
    channels: tuple[ChannelInfo, ...]
    default_channel: str
    metadata: TestMetadata
    warnings: tuple[str, ...]
    loader: Callable[[str], Signal] = field(repr=False, compare=False)

    def channel_names(self) -> list[str]:
        """Names of all channels, in file order."""
        return [c.name for c in self.channels]

    def signal(self, name: str | None = None) -> Signal:
        """Load one channel's samples in SI units.

        Parameters
        ----------
        name : channel key [-]; ``None`` for :attr:`default_channel`

        Raises
        ------
        CrashDataError
            When the channel does not exist or its samples are unusable.
        """
        key = self.default_channel if name is None else name
        if key not in self.channel_names():
            choices = ", ".join(self.channel_names()[:12])
            raise CrashDataError(f"No channel {key!r} in {self.source}; available: {choices}.")
        return self.loader(key)
