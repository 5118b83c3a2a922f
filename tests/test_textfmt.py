"""The one table-cell formatter of the CLI's text output and the report's tables (crashdash.textfmt)."""

from __future__ import annotations

import math

import pytest

from crashdash import report
from crashdash.cli import format_value as cli_format_value
from crashdash.textfmt import MISSING, format_value


@pytest.mark.parametrize("value", [None, math.nan, math.inf, -math.inf])
def test_missing_values_are_a_dash_in_the_cli_and_the_report(value):
    """NaN and ±inf are missing, as the JSON output writes them (null): the CLI used to print 'nan' and 'inf'."""
    assert format_value(value, ".3f", 1e3, "ms") == MISSING == "—"
    assert cli_format_value(value) == report._num(value) == "—"


def test_numbers_flags_and_text():
    assert format_value(0.012345, ".1f", 1e3, "ms") == "12.3 ms"  # 0.012345 s = 12.345 ms
    assert format_value(-0.0421, "+.1%") == "-4.2%"
    assert format_value(7, "d") == "7"  # an integer keeps an integer spec (no scale applied at 1)
    assert format_value(1234567.0) == "1.235e+06"  # the default spec .4g
    assert format_value(True) == "yes" and format_value(False) == "no"  # a flag, not the number 1/0
    assert format_value("kelvin") == "kelvin"


def test_the_report_escapes_the_same_text_for_html():
    assert report._num("<b>a&b</b>") == "&lt;b&gt;a&amp;b&lt;/b&gt;"
    assert cli_format_value("<b>a&b</b>") == "<b>a&b</b>"
    assert report._num(0.5, ".1%") == cli_format_value(0.5, ".1%") == "50.0%"
