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


# ------------------------------------------------------------------ bounded input (issue 12): the bytes parser


@SETTINGS
@given(rows=st.integers(2, 60), preamble=st.lists(st.sampled_from(["# mass_kg: 900", "DAQ export v2", "", "# x"]),
                                                   max_size=5),
       footer=st.lists(st.sampled_from(["END OF DATA", "", "# impact_speed_kmh: 40", "checksum 0x1f"]), max_size=4),
       sep=st.sampled_from([",", ";", "\t", " "]), crlf=st.booleans(), seed=st.integers(0, 10_000))
def test_bytes_and_text_parse_alike_and_footer_stays_out(rows, preamble, footer, sep, crlf, seed):
    from crashdash.readers.delimited import parse_table

    rng = np.random.default_rng(seed)
    values = np.round(rng.normal(size=(rows, 3)) * 10, 4)
    body = [sep.join(f"{v:.4f}" for v in row) for row in values]
    end = "\r\n" if crlf else "\n"
    text = end.join([*preamble, sep.join(["time", "a", "b"]), *body, *footer]) + end
    try:
        from_text = parse_table(text, label="p.csv")
    except CrashDataError as exc:
        with np.testing.assert_raises(CrashDataError):
            parse_table(text.encode(), label="p.csv")
        assert "\n" not in str(exc)
        return
    from_bytes = parse_table(text.encode(), label="p.csv")
    np.testing.assert_array_equal(from_text.data, from_bytes.data)
    assert from_text.text_lines == from_bytes.text_lines
    np.testing.assert_allclose(from_bytes.data, values)  # every row, no footer text parsed as data


@SETTINGS
@given(real=st.integers(0, 300_000), declared=st.integers(0, 300_000), limit_kib=st.integers(1, 400))
def test_zip_members_lying_about_their_size_never_exceed_the_limits(real, declared, limit_kib):
    import os
    import struct
    import zlib

    from crashdash.readers._files import expand_zip

    payload = (b"0.0001,1.0\n" * (real // 11 + 1))[:real]
    comp = zlib.compressobj(6, zlib.DEFLATED, -15)
    stream = comp.compress(payload) + comp.flush()
    crc = zlib.crc32(payload)
    name = b"m.csv"
    local = struct.pack("<4s5H3I2H", b"PK\x03\x04", 20, 0, 8, 0, 0, crc, len(stream), declared, len(name), 0) + name
    central = struct.pack("<4s6H3I5H2I", b"PK\x01\x02", 20, 20, 0, 8, 0, 0, crc, len(stream), declared, len(name),
                          0, 0, 0, 0, 0, 0) + name
    end = struct.pack("<4s4H2IH", b"PK\x05\x06", 0, 0, 1, 1, len(central), len(local) + len(stream), 0)
    limit = limit_kib * 1024
    old = os.environ.get("CRASHDASH_MAX_UPLOAD_MB")
    os.environ["CRASHDASH_MAX_UPLOAD_MB"] = str(limit / (1024 * 1024))
    try:
        members = expand_zip(local + stream + central + end, label="lies.zip")
    except CrashDataError as exc:
        assert "\n" not in str(exc)
        return
    finally:
        if old is None:
            os.environ.pop("CRASHDASH_MAX_UPLOAD_MB", None)
        else:
            os.environ["CRASHDASH_MAX_UPLOAD_MB"] = old
    assert sum(len(v) for v in members.values()) <= limit
    assert members == {"m.csv": payload}  # what comes out is only ever the true, complete member


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(columns=st.integers(1995, 2005), line_chars=st.sampled_from([0, 250_000, 270_000]),
       sep=st.sampled_from([",", ";", " "]))
def test_wide_and_long_lines_only_raise_crashdataerror(columns, line_chars, sep):
    from crashdash.readers.delimited import MAX_COLUMNS

    row = sep.join(["1.5"] * columns)
    lines = [f"{i * 1e-4:.4f}{sep}{row}" for i in range(20)]
    if line_chars:
        lines.insert(0, "# " + "x" * line_chars)
    try:
        record = read_crash_bytes({"w.csv": "\n".join(lines).encode()})
    except CrashDataError as exc:
        assert "\n" not in str(exc)
        return
    assert columns + 1 <= MAX_COLUMNS and len(record.channels) == columns
