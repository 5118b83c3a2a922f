"""Property tests: junk never escapes as anything but CrashDataError; tables round-trip in every dialect."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.readers import read_crash_bytes

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _read_all(files, **kw):
    """Read and load every channel; return normally or raise CrashDataError only."""
    try:
        rec = read_crash_bytes(files, **kw)
        for name in rec.channel_names():
            try:
                sig = rec.signal(name)
            except CrashDataError:
                continue
            assert np.all(np.isfinite(sig.accel_mps2)) and np.all(np.diff(sig.time_s) > 0)
            assert sig.time_s.size >= 16
    except CrashDataError as exc:
        assert "\n" not in str(exc) and str(exc)


@SETTINGS
@given(st.binary(max_size=2000), st.sampled_from(["x.csv", "x.bin", "x.EV5", "x.zip", "x.txt"]))
def test_random_bytes_only_raise_crashdataerror(data, name):
    _read_all({name: data})


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes_after_zip_magic_only_raise_crashdataerror(tail):
    _read_all({"x.zip": b"PK\x03\x04" + tail})


_ALPHABET = st.sampled_from(list("0123456789.,;\t -+eE#:[]()\n\r\"") + ["nan", "inf", "g", "s", "ms", "Time",
                                                                          "Accel X", "mass_kg"])


@SETTINGS
@given(st.lists(_ALPHABET, max_size=400).map("".join), st.sampled_from([None, "s", "ms"]),
       st.sampled_from([None, "g", "m/s2"]))
def test_random_text_only_raises_crashdataerror(text, time_unit, accel_unit):
    _read_all({"x.csv": text.encode()}, time_unit=time_unit, accel_unit=accel_unit)


@SETTINGS
@given(st.integers(16, 120).flatmap(lambda n: st.lists(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False) | st.just(float("nan")),
             min_size=3, max_size=3), min_size=n, max_size=n)))
def test_random_numeric_tables_only_raise_crashdataerror(table):
    lines = ["Time [s],a [g],b [g]"] + [",".join(repr(v) for v in row) for row in table]
    _read_all({"x.csv": "\n".join(lines).encode()})


DIALECTS = [(",", "."), (";", ","), (";", "."), ("\t", "."), ("\t", ","), ("  ", "."), (" ", ",")]


@SETTINGS
@given(n=st.integers(16, 300), k=st.integers(1, 3), fs=st.sampled_from([1000.0, 10_000.0, 12_500.0, 20_000.0]),
       dialect=st.sampled_from(DIALECTS), header=st.booleans(), crlf=st.booleans(), bom=st.booleans(),
       t0=st.sampled_from([0.0, -0.02, 0.5]), seed=st.integers(0, 2**32 - 1))
def test_numeric_table_round_trips_in_every_dialect(n, k, fs, dialect, header, crlf, bom, t0, seed):
    rng = np.random.default_rng(seed)
    values = rng.normal(scale=rng.choice([1e-3, 1.0, 300.0]), size=(n, k))
    t = t0 + np.arange(n) / fs
    sep, dec = dialect

    def fmt(x: float) -> str:
        s = repr(float(x))
        return s.replace(".", ",") if dec == "," else s

    lines = []
    if header:
        names = ["Time [s]"] + [f"ch{c} [m/s^2]" for c in range(k)]
        lines += ["# synthetic table", sep.join(names)]
    lines += [sep.join([fmt(ti)] + [fmt(v) for v in row]) for ti, row in zip(t, values, strict=True)]
    text = ("\r\n" if crlf else "\n").join(lines)
    data = (b"\xef\xbb\xbf" if bom else b"") + text.encode()
    kw = {} if header else {"time_unit": "s", "accel_unit": "m/s2"}
    rec = read_crash_bytes({"x.csv": data}, **kw)
    assert len(rec.channels) == k
    for c, name in enumerate(rec.channel_names()):
        sig = rec.signal(name)
        np.testing.assert_array_equal(sig.accel_mps2, values[:, c])
        np.testing.assert_allclose(sig.time_s, t, rtol=0, atol=1e-9 / fs)
        assert sig.sample_rate_hz == np.float64(sig.sample_rate_hz)
        assert abs(sig.sample_rate_hz - fs) < 1e-6 * fs
