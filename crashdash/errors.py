"""The one error type crashdash raises for bad input."""

from __future__ import annotations

import math
from numbers import Real


class CrashDataError(ValueError):
    """Bad input: an unreadable file, an impossible physical parameter, an unusable signal.

    The message is always one human-readable line that names the problem and, where possible, the fix.
    The CLI prints it and exits 2; the app shows it with ``st.error``.
    """

    def __init__(self, message: str) -> None:
        one_line = " ".join(str(message).split())
        super().__init__(one_line)


def require_positive(**values: float | None) -> None:
    """Raise :class:`CrashDataError` unless every given value is a finite number > 0.

    Parameters
    ----------
    **values : name=value pairs, e.g. ``mass_kg=873.0`` [units as in the name]
    """
    for name, value in values.items():
        if value is None or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise CrashDataError(f"{name} must be a finite number > 0, got {value!r}.")


def require_nonnegative(**values: float) -> None:
    """Raise :class:`CrashDataError` unless every given value is a finite real number ≥ 0.

    Parameters
    ----------
    **values : name=value pairs, e.g. ``zeta=0.2`` [units as in the name]
    """
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or value < 0:
            raise CrashDataError(f"{name} must be a finite number >= 0, got {value!r}.")
