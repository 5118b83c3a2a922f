"""The one serialisation module: JSON values, flat rows, CSV cells (OWASP CSV-injection rule) and file names."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from crashdash.serialize import (
    FORMULA_PREFIXES,
    csv_cell,
    csv_table,
    field_values,
    flatten,
    read_csv_text,
    safe_filename,
    to_jsonable,
)


@dataclass(frozen=True)
class _Plain:
    a_m: float
    b: tuple[int, ...]


@dataclass(frozen=True)
class _WithDict:
    x: float

    def to_dict(self) -> dict:
        return {"x_doubled": 2 * self.x}


def test_to_jsonable_converts_numpy_dataclasses_paths_and_non_finite():
    data = {
        "f": np.float64(1.5), "i": np.int32(3), "b": np.bool_(True), "arr": np.array([[1.0, np.nan], [np.inf, 2.0]]),
        "t": (1, 2.0, float("-inf")), "p": Path("/tmp/x.csv"), "d": _Plain(a_m=float("nan"), b=(1, 2)),
        "w": _WithDict(x=2.0), 7: None,
    }
    out = to_jsonable(data)
    assert out == {"f": 1.5, "i": 3, "b": True, "arr": [[1.0, None], [None, 2.0]], "t": [1, 2.0, None],
                   "p": "/tmp/x.csv", "d": {"a_m": None, "b": [1, 2]}, "w": {"x_doubled": 4.0}, "7": None}
    assert type(out["f"]) is float and type(out["i"]) is int and type(out["b"]) is bool
    json.dumps(out, allow_nan=False)  # never fails on a number


def test_to_jsonable_refuses_objects_without_a_json_form():
    with pytest.raises(TypeError, match="to_dict"):
        to_jsonable({"x": object()})


def test_field_values_keeps_scalar_fields_in_order_and_adds_extras():
    @dataclass(frozen=True)
    class _Result:
        t_s: np.ndarray
        peak_m: float
        note: str

    r = _Result(t_s=np.arange(3.0), peak_m=float("inf"), note="x")
    assert field_values(r) == {"peak_m": float("inf"), "note": "x"}  # histories left out, values as they are
    assert list(field_values(r, exclude=["note"], derived=True)) == ["peak_m", "derived"]


def test_flatten_nests_with_dots_joins_scalar_lists_and_drops_tables():
    assert flatten({"a": 1, "b": {"c": 2.5, "d": {"e": None}}, "w": ["x", "y"], "s": [{"no": 1}]}) == {
        "a": 1, "b.c": 2.5, "b.d.e": None, "w": "x | y"}
    assert flatten({"nan": float("nan"), "np": np.float32(0.5), "l": [1.0, float("nan")]}) == {
        "nan": None, "np": 0.5, "l": "1.0 | "}
    assert flatten({"k": 1}, prefix="diagnosis.") == {"diagnosis.k": 1}


def test_flatten_makes_every_new_key_a_column():
    # A result that gains a key (a new analyze figure, a severity block) gains a column with no edit elsewhere.
    assert flatten({"severity": {"asi": {"value": 1.2, "edition": "2010"}}, "new_key_s": 0.1}) == {
        "severity.asi.value": 1.2, "severity.asi.edition": "2010", "new_key_s": 0.1}


@pytest.mark.parametrize("text", ["=cmd|' /C calc'!A0", "+1+2", "-2+3", "@SUM(A1)", "\tx", "\rx", "'quoted"])
def test_csv_cell_neutralises_formula_text(text):
    cell = csv_cell(text)
    assert isinstance(cell, str) and cell == "'" + text
    assert read_csv_text(cell) == text


def test_csv_cell_keeps_numbers_numbers_and_empties_missing_values():
    assert csv_cell(-1.25) == -1.25 and csv_cell(-3) == -3 and csv_cell(np.float64(-0.5)) == -0.5
    assert csv_cell(None) == "" and csv_cell(float("nan")) == "" and csv_cell(float("inf")) == ""
    assert csv_cell(True) == "True" and csv_cell("plain text") == "plain text"


@given(st.text())
def test_no_text_through_csv_cell_starts_a_formula(text):
    cell = csv_cell(text)
    assert isinstance(cell, str)
    assert not cell.startswith(FORMULA_PREFIXES)
    assert read_csv_text(cell) == text


@given(st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.integers(min_value=-10**18, max_value=10**18)))
def test_numbers_round_trip_through_a_csv_table(number):
    text = csv_table(["v"], [[number]])
    (row,) = list(csv.DictReader(io.StringIO(text)))
    back = float(row["v"]) if isinstance(number, float) else int(row["v"])
    assert back == number and not row["v"].startswith("'")


def test_csv_table_reads_mappings_by_column_and_escapes_headers():
    text = csv_table(["file", "=x"], [{"file": "=cmd|' /C calc'!A0", "=x": -2.0}, {"file": "ok"}])
    rows = list(csv.reader(io.StringIO(text)))
    assert rows == [["file", "'=x"], ["'=cmd|' /C calc'!A0", "-2.0"], ["ok", ""]]


@given(st.text())
def test_safe_filename_is_always_a_plain_name(text):
    name = safe_filename(text)
    assert name and len(name) <= 120
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in name)
    assert not name.startswith(".") and "/" not in name and "\\" not in name


def test_safe_filename_examples():
    assert safe_filename("data/run 1/t01.csv") == "data_run_1_t01.csv"
    assert safe_filename("../x.csv") == "x.csv"
    assert safe_filename("=cmd|' /C calc'!A0") == "cmd_C_calc_A0"
    assert safe_filename("") == "test" and safe_filename("///", default="x") == "x"
    assert safe_filename("NUL.csv") == "_NUL.csv"
    assert safe_filename("a" * 500) == "a" * 120
