"""ISO-MME channel values parsed from bytes (the delimited reader's bounded parser): the same numbers whatever the
line ends, BOM or encoding, a one-line error for a bad value or an overlong line, and the sample count checked
against the header. The expected values are the ones written into each file here."""

from __future__ import annotations

import numpy as np
import pytest

from crashdash.errors import CrashDataError
from crashdash.readers import read_crash_bytes
from crashdash.units import G_MPS2

VALUES_G = [0.0, -1.5, -12.25, -30.0, -7.125, 2.5e-1, 0.0, 1e-3] * 3  # 24 samples (a channel needs ≥ 16)
DT_S = 1e-4
T0_S = -0.0002


def _channel(values: list[str], *, eol: str = "\n", n_said: int | None = None) -> str:
    head = ["Name of the channel :left sill x", "Channel code :10SILLLE00ACXP", "Unit :g",
            f"Time of first sample :{T0_S}", f"Sampling interval :{DT_S}",
            f"Number of samples :{len(values) if n_said is None else n_said}"]
    return eol.join(head + values) + eol


def _set(channel: bytes) -> dict[str, bytes]:
    return {"T1.mme": b"Title :values\nMass test object 1 :1000\nVelocity test object 1 :10\n",
            "Channel/T1.chn": b"Number of channels :1\nName of channel 001 :10SILLLE00ACXP\n",
            "Channel/T1.001": channel}


def _signal(channel: bytes):
    return read_crash_bytes(_set(channel)).signal("001")


@pytest.mark.parametrize("encode", [
    lambda text: text.encode("ascii"),
    lambda text: text.replace("\n", "\r\n").encode("ascii"),
    lambda text: b"\xef\xbb\xbf" + text.encode("utf-8"),
    lambda text: text.encode("utf-16"),
    lambda text: text.replace("left sill", "linker Schweller ä").encode("cp1252"),
], ids=["lf", "crlf", "utf8-bom", "utf16", "cp1252"])
def test_values_and_time_base_whatever_the_bytes(encode):
    sig = _signal(encode(_channel([repr(v) for v in VALUES_G])))
    assert np.allclose(sig.accel_mps2, np.array(VALUES_G) * G_MPS2, rtol=0, atol=1e-12)
    assert np.allclose(sig.time_s, T0_S + DT_S * np.arange(len(VALUES_G)), rtol=0, atol=1e-15)
    assert not [w for w in sig.warnings if "samples" in w]


def test_blank_trailing_lines_and_leading_blanks_are_ignored():
    sig = _signal(_channel(["  " + repr(v) for v in VALUES_G] + ["", ""]).encode())
    assert sig.accel_mps2.size == len(VALUES_G)


def test_sample_count_disagreeing_with_the_header_is_noted():
    sig = _signal(_channel([repr(v) for v in VALUES_G], n_said=20).encode())
    assert any("header says 20 samples, the file has 24" in w for w in sig.warnings)


def test_a_non_numeric_value_is_one_line_naming_it():
    with pytest.raises(CrashDataError, match="non-numeric value 'oops'") as err:
        _signal(_channel(["0.0"] * 10 + ["oops"] + ["2.0"] * 10).encode())
    assert "\n" not in str(err.value) and "T1.001" in str(err.value)


def test_an_overlong_line_is_refused_without_decoding_it():
    with pytest.raises(CrashDataError, match="longer than 4096 characters"):
        _signal(_channel(["Comment :" + "x" * 10_000] + ["0.0"] * 20).encode())
