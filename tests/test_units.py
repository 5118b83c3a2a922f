"""Unit parsing: factors to SI. Reference values: SI brochure / NIST SP 811 (g_n = 9.80665 m/s², 1 ft = 0.3048 m)."""

import pytest

from crashdash.errors import CrashDataError
from crashdash.units import G_MPS2, KMH_PER_MPS, parse_accel_unit, parse_time_unit


@pytest.mark.parametrize("text, factor", [
    ("s", 1.0), ("S", 1.0), ("sec", 1.0), ("SEC", 1.0), ("seconds", 1.0), ("[s]", 1.0),
    ("ms", 1e-3), ("MS", 1e-3), ("msec", 1e-3), (" ms ", 1e-3),
    ("us", 1e-6), ("µs", 1e-6), ("μs", 1e-6), ("usec", 1e-6),
])
def test_time_units(text, factor):
    assert parse_time_unit(text) == factor


@pytest.mark.parametrize("text, factor", [
    ("g", 9.80665), ("G", 9.80665), ("G'S", 9.80665), ("gs", 9.80665),
    ("m/s^2", 1.0), ("m/s2", 1.0), ("m/s²", 1.0), ("mps2", 1.0), ("M/S2", 1.0), ("m s^-2", 1.0), ("m/s/s", 1.0),
    ("ft/s^2", 0.3048), ("ft/s2", 0.3048), ("ft/s²", 0.3048), ("fps2", 0.3048),
])
def test_accel_units(text, factor):
    assert parse_accel_unit(text) == factor


def test_constants_kept():
    assert G_MPS2 == 9.80665  # CGPM 1901 standard gravity
    assert KMH_PER_MPS == 3.6


@pytest.mark.parametrize("bad", ["", "min", "hours", "kg", "furlong"])
def test_unknown_time_unit_names_accepted_ones(bad):
    with pytest.raises(CrashDataError, match=r"use s, ms or us"):
        parse_time_unit(bad)


@pytest.mark.parametrize("bad", ["", "N", "km/h", "m/s", "gal", "ms"])
def test_unknown_accel_unit_names_accepted_ones(bad):
    with pytest.raises(CrashDataError, match=r"use g, m/s\^2 .* ft/s\^2"):
        parse_accel_unit(bad)
