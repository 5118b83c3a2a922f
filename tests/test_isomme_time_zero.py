"""ISO-MME time zero: a channel with main location ZERO ("Time Zero", ISO/TS 13499 RED B) marks T0.

ISO/TS 13499 references every channel's ``Time of first sample`` to T0; the format has no header field stating the
T0 event itself, but its channel codes define main location ``ZERO`` for a channel that marks it (e.g. a contact
switch, physical dimension ``EV`` event). Here a synthetic test (labelled synthetic, not measured) whose recorder's
t = 0 is 2.0 ms before contact carries such a channel: the reader puts t = 0 at its event and the pulse says its
contact came from the channel.
"""

from __future__ import annotations

import numpy as np
import pytest

from crashdash.analysis import analyze_record
from crashdash.readers import read_crash_file
from crashdash.readers.isomme import _event_time

DT_S = 1e-4
T_FIRST_S = -0.010
N = 1200
CONTACT_S = 0.002  # in the recorder's own time base: contact 2.0 ms after its t = 0
T_S = T_FIRST_S + DT_S * np.arange(N)


def _pulse_g() -> np.ndarray:
    """A 60 ms half-sine of 20 g from contact: a synthetic frontal pulse (SAE: deceleration negative)."""
    tau = T_S - CONTACT_S
    return np.where((tau >= 0) & (tau < 0.060), -20.0 * np.sin(np.pi * np.clip(tau, 0, 0.060) / 0.060), 0.0)


def _write(root, *, zero: np.ndarray | None) -> None:
    (root / "Channel").mkdir(parents=True)
    (root / "Z001.mme").write_text("Data format edition number  :1.6\nTitle                       :Synthetic test "
                                   "(not measured)\nMass test object 1          :1300\n"
                                   "Velocity test object 1      :15.6\n")
    channels = [("10SILLLE0000ACXP", "Left sill X", "g", _pulse_g())]
    if zero is not None:
        channels.append(("10ZERO000000EV00", "Time zero contact switch", "1", zero))
    for n, (code, name, unit, values) in enumerate(channels, start=1):
        head = [f"Name of the channel         :{name}", f"Channel code                :{code}",
                f"Time of first sample        :{T_FIRST_S}", f"Sampling interval           :{DT_S}",
                f"Number of samples           :{values.size}", f"Unit                        :{unit}"]
        (root / "Channel" / f"Z001.{n:03d}").write_text("\n".join(head + [f"{v:.6f}" for v in values]) + "\n")


def test_event_time_is_the_half_way_crossing_interpolated():
    t = np.arange(10) * 1e-3
    # rising 0 → 1: half-way between the samples at 2 and 3 ms
    assert _event_time(t, np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1.0])) == pytest.approx(2.5e-3)
    # falling 5 → 1: half-way (3) reached at the sample at 4 ms
    assert _event_time(t, np.array([5, 5, 5, 5, 3, 1, 1, 1, 1, 1.0])) == pytest.approx(4.0e-3)
    assert _event_time(t, np.zeros(10)) is None


def test_zero_channel_puts_t0_at_its_event_and_the_pulse_says_so(tmp_path):
    _write(tmp_path, zero=(T_S >= CONTACT_S).astype(float))  # switch closes at contact
    record = read_crash_file(tmp_path)
    assert record.metadata.extra["time_zero_channel"] == "002"
    assert any("time-zero channel 002 marks T0 at 1.950 ms" in w for w in record.warnings), record.warnings
    sig = record.signal(record.default_channel)
    assert sig.time_s[0] == pytest.approx(T_FIRST_S - 0.00195)  # half-way between the samples at 1.9 and 2.0 ms
    analysis = analyze_record(record, fit_models=False)
    assert analysis.pulse.contact_source == "channel" and analysis.pulse.contact_time_s == 0.0
    assert analysis.to_dict()["contact_source"] == "channel"
    # the pulse starts at the channel's t = 0: the peak of the half-sine 30 ms after contact
    assert analysis.metrics.peak_time_s == pytest.approx(0.030, abs=1e-3)


def test_without_a_zero_channel_t0_is_the_files_own(tmp_path):
    _write(tmp_path, zero=None)
    record = read_crash_file(tmp_path)
    assert "time_zero_channel" not in record.metadata.extra
    analysis = analyze_record(record, fit_models=False)
    assert analysis.pulse.contact_source == "file"
    assert analysis.metrics.peak_time_s == pytest.approx(0.032, abs=1e-3)  # the recorder's t = 0, 2 ms early


def test_a_flat_zero_channel_is_ignored_with_a_warning(tmp_path):
    _write(tmp_path, zero=np.zeros(N))
    record = read_crash_file(tmp_path)
    assert "time_zero_channel" not in record.metadata.extra
    assert any("never changes" in w for w in record.warnings)
    assert analyze_record(record, fit_models=False).pulse.contact_source == "file"
