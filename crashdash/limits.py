"""The one definition of crashdash's input limits: physical ranges of the test inputs and the size of files read.

The app's number inputs, the CLI's flags and the readers' metadata all take their bounds from here, so a value the
app refuses is refused by the CLI too. Importing this module costs nothing (no NumPy): the CLI checks flags with it
before anything heavy is loaded.

Size limits are settings (environment variables, read on every call so a server can set them at start-up):

* ``CRASHDASH_MAX_FILE_MB``: largest single file read, also each member of a zip [MiB], default 200 (the app's
  upload limit, ``server.maxUploadSize`` in ``.streamlit/config.toml``);
* ``CRASHDASH_MAX_UPLOAD_MB``: largest total of one input [MiB]: the files of one upload plus everything its zip
  archives unpack to, default 200.

Both are enforced on the bytes actually read or unpacked, never only on the sizes a file system or a zip header
declares.
"""

from __future__ import annotations

import math
import os

from crashdash.errors import CrashDataError

MASS_RANGE_KG: tuple[float, float] = (1.0, 100_000.0)
"""Accepted test mass [kg]: from a sled or component test to the heaviest truck of a roadside-barrier test (MASH
test level 6 uses a 36,000 kg tractor-trailer; the bound leaves room above it)."""

V0_RANGE_KMH: tuple[float, float] = (0.1, 400.0)
"""Accepted impact speed [km/h]: above a few km/h of a bumper test, below anything a crash-test facility runs."""

V0_RANGE_MPS: tuple[float, float] = (V0_RANGE_KMH[0] / 3.6, V0_RANGE_KMH[1] / 3.6)
""":data:`V0_RANGE_KMH` in m/s [m/s] (1 km/h = 1/3.6 m/s exactly)."""

MIB: int = 1024 * 1024
"""Bytes in one MiB, the unit of the size settings (as Streamlit's ``server.maxUploadSize``) [bytes]."""

MAX_FILE_MB_ENV = "CRASHDASH_MAX_FILE_MB"
"""Environment variable: largest single file read [MiB]."""

MAX_UPLOAD_MB_ENV = "CRASHDASH_MAX_UPLOAD_MB"
"""Environment variable: largest total of one input (upload files plus unpacked zip members) [MiB]."""

DEFAULT_MAX_FILE_MB: float = 200.0
"""Default of :data:`MAX_FILE_MB_ENV` [MiB] (the app's ``server.maxUploadSize``)."""

DEFAULT_MAX_UPLOAD_MB: float = 200.0
"""Default of :data:`MAX_UPLOAD_MB_ENV` [MiB]."""


def _setting_mb(name: str, default: float) -> int:
    text = os.environ.get(name, "").strip()
    if not text:
        return int(default * MIB)
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise CrashDataError(f"The setting {name}={text[:40]!r} is not a positive number of MB; fix or unset it.")
    return int(value * MIB)


def max_file_bytes() -> int:
    """Largest single file (or zip member) crashdash reads [bytes]: ``CRASHDASH_MAX_FILE_MB``, default 200 MiB.

    Raises
    ------
    CrashDataError
        When the setting is not a positive number.
    """
    return _setting_mb(MAX_FILE_MB_ENV, DEFAULT_MAX_FILE_MB)


def max_upload_bytes() -> int:
    """Largest total of one input [bytes]: ``CRASHDASH_MAX_UPLOAD_MB``, default 200 MiB.

    Raises
    ------
    CrashDataError
        When the setting is not a positive number.
    """
    return _setting_mb(MAX_UPLOAD_MB_ENV, DEFAULT_MAX_UPLOAD_MB)


def format_mb(n_bytes: float) -> str:
    """A byte count as a short MB figure for messages (``"200 MB"``, ``"0.5 MB"``) [-]."""
    return f"{n_bytes / MIB:.3g} MB"


def _check(value: float, lo: float, hi: float, *, what: str, unit: str, fix: str) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise CrashDataError(f"{what} must be a number [{unit}], got {type(value).__name__}.")
    value = float(value)
    if not math.isfinite(value) or not lo <= value <= hi:
        raise CrashDataError(f"{what} {value:.4g} {unit} is outside the accepted {lo:g}–{hi:g} {unit}; {fix}.")
    return value


def check_mass_kg(mass_kg: float, *, what: str = "test mass") -> float:
    """The test mass when it lies in :data:`MASS_RANGE_KG`, else a one-line refusal.

    Parameters
    ----------
    mass_kg : test mass [kg]
    what : how to name the value in the message (a flag such as ``"--mass"``, or ``"test mass"``) [-]

    Raises
    ------
    CrashDataError
        For a non-finite mass or one outside :data:`MASS_RANGE_KG`.
    """
    return _check(mass_kg, *MASS_RANGE_KG, what=what, unit="kg", fix="give the test mass in kg")


def check_v0_mps(v0_mps: float, *, what: str = "impact speed") -> float:
    """The impact speed when it lies in :data:`V0_RANGE_MPS`, else a one-line refusal (bounds shown in km/h too).

    Parameters
    ----------
    v0_mps : impact speed [m/s]
    what : how to name the value in the message [-]

    Raises
    ------
    CrashDataError
        For a non-finite speed or one outside :data:`V0_RANGE_MPS`.
    """
    lo, hi = V0_RANGE_MPS
    return _check(v0_mps, lo, hi, what=what, unit="m/s",
                  fix=f"give the impact speed in m/s ({V0_RANGE_KMH[0]:g}–{V0_RANGE_KMH[1]:g} km/h)")


def check_v0_kmh(v0_kmh: float, *, what: str = "impact speed") -> float:
    """The impact speed when it lies in :data:`V0_RANGE_KMH`, else a one-line refusal.

    Parameters
    ----------
    v0_kmh : impact speed [km/h]
    what : how to name the value in the message [-]

    Raises
    ------
    CrashDataError
        For a non-finite speed or one outside :data:`V0_RANGE_KMH`.
    """
    return _check(v0_kmh, *V0_RANGE_KMH, what=what, unit="km/h", fix="give the impact speed in km/h")
