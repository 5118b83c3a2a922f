"""The shipped NHTSA test 7292 (samples/nhtsa-7292-taurus, see its SOURCE.md) as the field processes it.

Facts used, all from the files themselves: the EV5 INSTRUMENTATION lines ``1|145|AC|NA|DSLF|XG|…|AM|P|`` and
``1|147|AC|NA|DSRF|XG|…|AM|P|`` (vehicle 1's left and right front door sill X, as measured, primary); NHTSA EV5
time bases start at first contact (t = 0); SOURCE.md: a car-to-car oblique test (the bullet car does not stop
within the record, so there is no t_m or C), no barrier load cells and no engine channel among the 28 curves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crashdash.analysis import analyze_record
from crashdash.channels import process_record
from crashdash.pulse import PulseSettings
from crashdash.readers import read_crash_file

TAURUS = Path(__file__).resolve().parents[1] / "samples" / "nhtsa-7292-taurus"
V0 = 113.4 / 3.6  # EV5 VEHICLE line 1, field 42 (and SOURCE.md) [m/s]


@pytest.fixture(scope="module")
def record():
    return read_crash_file(TAURUS)


@pytest.fixture(scope="module")
def default(record):
    return analyze_record(record, fit_models=False).to_dict()


def test_defaults_time_zero_from_the_file_and_the_sill_mean(default):
    assert default["contact_source"] == "file" and default["contact_time_s"] == 0.0
    assert default["channels_used"] == ["145", "147"]
    assert default["channel"] == "145 + 147 mean"
    # the sills start to decelerate a little after first contact (the front structure crushes first)
    assert 0.0 < default["onset_time_s"] < 0.005
    for key in ("barrier_peak_force_n", "barrier_energy_ratio", "impulse_ratio", "engine_channel",
                "time_of_max_crush_s", "max_crush_m"):
        assert default[key] is None, key
    assert any("never reaches zero" in w for w in default["warnings"])


def test_the_mean_is_the_mean_of_the_two_sills(record, default):
    left = analyze_record(record, channel="145", fit_models=False).to_dict()
    right = analyze_record(record, channel="147", fit_models=False).to_dict()
    # filter, offset and integration are linear and use the same t = 0: ΔV (to the end of the record) averages
    assert default["delta_v_mps"] == pytest.approx(0.5 * (left["delta_v_mps"] + right["delta_v_mps"]), rel=1e-9)
    assert default["channel_spread"]["peak_decel_g"] == pytest.approx(abs(left["peak_decel_g"]
                                                                          - right["peak_decel_g"]), rel=1e-9)
    assert default["channel_spread"]["max_crush_m"] is None  # neither sill stops the car: no C to compare
    # a 7° no-overlap impact yaws the car: the sills read very differently and crashdash says so
    assert any("disagree" in w for w in default["warnings"])


def test_detection_shifts_the_crush_by_v0_times_the_onset(record, default):
    settings_file = PulseSettings()
    settings_detect = PulseSettings(detect_contact=True)
    file_zero, _ = process_record(record, v0_mps=V0, mass_kg=1735.0, settings=settings_file)
    detected, _ = process_record(record, v0_mps=V0, mass_kg=1735.0, settings=settings_detect)
    assert detected.contact_source == "detected"
    lag = detected.contact_time_s
    assert lag == pytest.approx(default["onset_time_s"])
    # at one instant of the file's time base (100 ms), the crush counted from the file's t = 0 exceeds the crush
    # counted from the detected onset by the v0·Δt travelled in between
    x_file = np.interp(0.100, file_zero.time_s + file_zero.contact_time_s, file_zero.crush_m)
    x_det = np.interp(0.100, detected.time_s + detected.contact_time_s, detected.crush_m)
    assert x_file - x_det == pytest.approx(V0 * lag, rel=0.03)


def test_one_channel_and_the_cli_flags(record, capsys):
    from crashdash.cli import main

    single = analyze_record(record, channel="145", fit_models=False).to_dict()
    assert single["channels_used"] == ["145"] and single["channel_spread"] is None
    assert main(["analyze", str(TAURUS), "--no-fit", "--json", "--time-zero", "detect", "--channel", "145"]) == 0
    out = capsys.readouterr().out
    assert '"contact_source": "detected"' in out
