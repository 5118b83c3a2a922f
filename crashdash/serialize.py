"""Serialisation: the one place that turns results into JSON values, flat table rows, CSV cells and file names.

Every writer of crashdash output goes through here: the CLI's ``--json``, the batch results table, the report's
embedded data and downloads, the processed-signals CSV. Rules, stated once:

- JSON: dataclasses become objects of their fields (or their ``to_dict()`` when they define one), numpy scalars and
  arrays become Python numbers and lists, tuples become lists, paths become strings, and NaN or ±inf become ``null``
  (JSON has no spelling for them; :func:`json.dumps` with ``allow_nan=False`` then never fails on a number).
- Tables: a nested mapping becomes one row of ``parent.child`` columns (:func:`flatten`).
- CSV: a number stays a number (a negative one too); text that a spreadsheet would run as a formula (first character
  ``=``, ``+``, ``-``, ``@``, tab or carriage return) is prefixed with ``'``, as the OWASP "CSV Injection" guidance
  advises. Text that already starts with ``'`` gets one more, so :func:`read_csv_text` undoes the prefix exactly.
- File names: only ``A–Z a–z 0–9 . _ -`` survive (:func:`safe_filename`).

This module imports only the standard library and NumPy; it never imports another crashdash module, so any module can
use it.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as _dt
import io
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

FORMULA_PREFIXES: tuple[str, ...] = ("=", "+", "-", "@", "\t", "\r")
"""First characters that make a spreadsheet treat a CSV cell as a formula (OWASP, "CSV Injection")."""

CSV_ESCAPE: str = "'"
"""Prefix that makes a spreadsheet show a cell as text (OWASP's recommendation)."""

Scalar = str | int | float | bool | None
"""A value a flat table cell or a JSON leaf can hold."""


def to_jsonable(obj: Any) -> Any:
    """``obj`` as JSON-able builtins: dict, list, str, int, float (finite), bool, None.

    Parameters
    ----------
    obj : a result: a dataclass (its ``to_dict()`` when it has one, else its fields), a mapping (keys become
        strings), a list/tuple/set, a NumPy array or scalar, a path, a date/time, or a builtin scalar

    Raises
    ------
    TypeError
        For an object with no JSON meaning (a programming error, not bad input).
    """
    if obj is None or (isinstance(obj, (bool, str, int)) and not isinstance(obj, np.generic)):
        return obj
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        items = [to_jsonable(v) for v in obj]
        return sorted(items, key=repr)
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        to_dict = getattr(obj, "to_dict", None)
        if callable(to_dict):
            return to_jsonable(to_dict())
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, (_dt.datetime, _dt.date, _dt.time)):
        return obj.isoformat()
    raise TypeError(f"to_jsonable: a {type(obj).__name__} has no JSON form; give the result type a to_dict().")


def field_values(obj: Any, *, exclude: Iterable[str] = (), **extra: Any) -> dict[str, Any]:
    """The scalar fields of a result dataclass as a dict, in field order: the body of a typical ``to_dict()``.

    Fields holding NumPy arrays (time histories) are left out, as are the names in ``exclude``; ``extra`` entries
    (derived properties) are added at the end. Values are returned as they are: :func:`to_jsonable` makes them JSON
    (NaN/inf → None) when the result is written.

    Parameters
    ----------
    obj : a dataclass instance
    exclude : field names to leave out
    extra : further entries, name → value
    """
    skip = set(exclude)
    out = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.name not in skip}
    out = {k: v for k, v in out.items() if not isinstance(v, np.ndarray)}
    out.update(extra)
    return out


def flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Scalar]:
    """A nested mapping as one flat row: ``{"a": {"b": 1}}`` → ``{"a.b": 1}``.

    Values are first made JSON-able (:func:`to_jsonable`: NaN → None, numpy → builtins). A list of scalars becomes one
    ``' | '``-joined string (None as an empty item); a list holding mappings or lists is left out, since one cell
    cannot hold a table. Every key of the mapping becomes a column, so a new key in a result's ``to_dict()`` becomes a
    new column of every table built from it without any other edit.

    Parameters
    ----------
    mapping : a mapping such as :meth:`crashdash.analysis.Analysis.to_dict`
    prefix : prepended to every key (``"diagnosis."`` puts a sub-result under its own name)
    """
    out: dict[str, Scalar] = {}
    _flatten_into(out, to_jsonable(mapping), prefix)
    return out


def _flatten_into(out: dict[str, Scalar], data: Mapping[str, Any], prefix: str) -> None:
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            _flatten_into(out, value, f"{name}.")
        elif isinstance(value, list):
            if all(not isinstance(v, (Mapping, list)) for v in value):
                out[name] = " | ".join("" if v is None else str(v) for v in value)
        else:
            out[name] = value


def csv_cell(value: Any) -> str | int | float:
    """One CSV cell: numbers stay numbers, missing values are empty, text cannot start a formula.

    Parameters
    ----------
    value : a scalar: None, bool, int, float (NaN/inf → empty), a NumPy scalar, or anything else (written as text)

    Returns
    -------
    An ``int`` or finite ``float`` unchanged (``csv.writer`` writes a float at full precision, a negative one with its
    minus sign), else a string: ``""`` for None and non-finite numbers, ``"True"``/``"False"`` for booleans, and text
    with :data:`CSV_ESCAPE` in front when it starts with one of :data:`FORMULA_PREFIXES` or with the escape itself.
    """
    if isinstance(value, np.generic):
        value = value.item()
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else ""
    text = value if isinstance(value, str) else str(value)
    if text.startswith(FORMULA_PREFIXES) or text.startswith(CSV_ESCAPE):
        return CSV_ESCAPE + text
    return text


def read_csv_text(cell: str) -> str:
    """The text :func:`csv_cell` was given, from the cell it wrote (drops one leading :data:`CSV_ESCAPE`).

    Parameters
    ----------
    cell : a text cell as read back by :mod:`csv`
    """
    return cell[1:] if cell.startswith(CSV_ESCAPE) else cell


def csv_table(columns: Sequence[str], rows: Iterable[Sequence[Any] | Mapping[str, Any]]) -> str:
    """CSV text: a header row and one line per row, every cell through :func:`csv_cell` (``\\n`` line ends).

    Parameters
    ----------
    columns : the header
    rows : each a sequence aligned with ``columns``, or a mapping read by column name (missing keys are empty)
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([csv_cell(c) for c in columns])
    for row in rows:
        cells = [row.get(c) for c in columns] if isinstance(row, Mapping) else row
        writer.writerow([csv_cell(v) for v in cells])
    return buf.getvalue()


_UNSAFE_NAME = re.compile(r"[^A-Za-z0-9._-]+")
_RESERVED_NAMES = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(1, 10)),
                             *(f"LPT{i}" for i in range(1, 10))})
MAX_FILENAME_CHARS: int = 120
"""Longest name :func:`safe_filename` returns (before the caller's suffix), well under every file system's limit."""


def safe_filename(text: str, *, default: str = "test") -> str:
    """``text`` as a file name safe on every platform: each run of other characters than ``A–Z a–z 0–9 . _ -``
    becomes ``_``; leading dots, dashes and underscores and trailing dots go (no hidden file, no way out of the
    folder, no name a shell reads as an option).

    Parameters
    ----------
    text : a test name, a path, a channel name
    default : the name when nothing of ``text`` survives

    Returns
    -------
    At most :data:`MAX_FILENAME_CHARS` characters, never empty, never a reserved Windows device name (``CON``,
    ``NUL``, … get a ``_`` in front).
    """
    name = _UNSAFE_NAME.sub("_", str(text)).lstrip("._-")[:MAX_FILENAME_CHARS].rstrip("._") or default
    if name.split(".")[0].upper() in _RESERVED_NAMES:
        name = "_" + name
    return name


__all__ = ["CSV_ESCAPE", "FORMULA_PREFIXES", "MAX_FILENAME_CHARS", "Scalar", "csv_cell", "csv_table", "field_values",
           "flatten",
           "read_csv_text", "safe_filename", "to_jsonable"]
