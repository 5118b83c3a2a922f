"""The text of one value in a table cell: the one formatter of the CLI's text output and of the HTML report's tables.

Rules, stated once: a missing value — None, NaN or ±inf (what the JSON output writes as ``null``) — is ``—``; a flag
is ``yes``/``no``; a number is scaled to the unit shown, formatted with a format spec and followed by that unit; any
other value is its text (the report escapes it for HTML, the CLI prints it as it is).

This module imports only the standard library, so the CLI can use it without paying for NumPy at start-up.
"""

from __future__ import annotations

import math
from typing import Any

MISSING: str = "—"
"""The text of a missing value (None, NaN, ±inf)."""


def format_value(value: Any, spec: str = ".4g", scale: float = 1.0, unit: str = "") -> str:
    """One value as table-cell text: :data:`MISSING` for None, NaN or ±inf, ``yes``/``no`` for a flag, a number times
    ``scale`` in ``spec`` with its unit, anything else as ``str(value)``.

    Parameters
    ----------
    value : the value (from a result's ``to_dict()``) [any unit]
    spec : format spec of a number, e.g. ``".4g"``, ``"+.1%"``, ``"d"`` [-]
    scale : factor to the unit shown (not applied when 1, so an integer keeps ``"d"``) [-]
    unit : unit shown after a number [-]
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        text = f"{(value if scale == 1.0 else value * scale):{spec}}"
        return f"{text} {unit}" if unit else text
    return str(value)


__all__ = ["MISSING", "format_value"]
