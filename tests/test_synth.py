"""Synthetic test files: labelled, readable, faithful to their truth, deterministic; the bundled sample."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from crashdash.errors import CrashDataError
from crashdash.models.kelvin import kelvin_parameters, kelvin_response
from crashdash.pulse import process_pulse, pulse_metrics
from crashdash.readers import read_crash_bytes, read_crash_file
from crashdash.synth import kelvin_test_file, kelvin_truth, synthesize_test, synthetic_truth

G = 9.80665
ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "samples" / "synthetic_kelvin_pole_35kmh.csv"


def _read(text):
    return read_crash_bytes({"synthetic.csv": text.encode()})


def _half_sine(t):
    return np.where(t <= 0.1, -30 * G * np.sin(np.pi * np.asarray(t) / 0.1), 0.0)


def test_file_is_labelled_synthetic_with_metadata():
    text = kelvin_test_file()
    head = text.splitlines()[:20]
    assert head[0] == "# synthetic: true"
    assert "# mass_kg: 873" in head and "# impact_speed_kmh: 35" in head
    assert "time_s,accel_x_g,accel_y_g,accel_z_g" in head
    record = _read(text)
    assert record.metadata.mass_kg == 873.0
    assert record.metadata.impact_speed_mps == pytest.approx(35 / 3.6)
    assert record.metadata.extra.get("synthetic") == "true"
    assert "SYNTHETIC" in record.metadata.title
    assert record.channel_names() == ["accel_x_g", "accel_y_g", "accel_z_g"]
    assert record.default_channel == "accel_x_g"


def test_noise_free_file_reproduces_the_truth_through_the_reader():
    text = synthesize_test([0.0, 0.3], _half_sine, fs_hz=10_000.0, noise_g=0.0, ringing_g=0.0,
                           contact_delay_s=0.005, cross_axis_fraction=0.0)
    s = _read(text).signal()
    assert s.sample_rate_hz == pytest.approx(10_000.0)
    expected = _half_sine(np.clip(s.time_s - 0.005, 0, None)) * (s.time_s >= 0.005)
    np.testing.assert_allclose(s.accel_mps2, expected, atol=1e-5 * G)  # 5 decimals of g in the file
    assert s.time_s[0] == pytest.approx(-0.020) and s.time_s[-1] == pytest.approx(0.305)


@pytest.mark.parametrize("time_unit, accel_unit", [("s", "g"), ("ms", "g"), ("s", "mps2"), ("ms", "mps2")])
def test_units_and_sign_round_trip(time_unit, accel_unit):
    base = _read(synthesize_test([0.2], _half_sine, noise_g=0.0, ringing_g=0.0)).signal()
    other = _read(synthesize_test([0.2], _half_sine, noise_g=0.0, ringing_g=0.0, time_unit=time_unit,
                                  accel_unit=accel_unit, sign="decel_positive")).signal()
    np.testing.assert_allclose(other.time_s, base.time_s, atol=1e-7)
    np.testing.assert_allclose(other.accel_mps2, -base.accel_mps2, atol=1e-3)


def test_noise_offset_and_ringing_are_as_requested():
    text = synthesize_test([0.3], _half_sine, noise_g=0.3, ringing_g=2.0, ringing_hz=300.0, offset_g=0.5,
                           pre_trigger_s=0.05, seed=11)
    s = _read(text).signal()
    pre = s.accel_mps2[s.time_s < 0] / G
    assert pre.mean() == pytest.approx(0.5, abs=4 * 0.3 / math.sqrt(pre.size))
    assert pre.std() == pytest.approx(0.3, rel=0.1)
    # the ringing: residual after removing truth and offset, first 5 ms after contact, has ~2 g amplitude at 300 Hz
    post = (s.time_s >= 0) & (s.time_s < 0.02)
    resid = s.accel_mps2[post] / G - 0.5 - _half_sine(s.time_s[post]) / G
    basis = np.column_stack((np.sin(2 * np.pi * 300 * s.time_s[post]) * np.exp(-s.time_s[post] / 0.03),
                             np.cos(2 * np.pi * 300 * s.time_s[post])))
    coef, *_ = np.linalg.lstsq(basis, resid, rcond=None)
    assert coef[0] == pytest.approx(2.0, abs=0.1) and abs(coef[1]) < 0.1


def test_deterministic_by_seed():
    assert kelvin_test_file(seed=4) == kelvin_test_file(seed=4)
    assert kelvin_test_file(seed=4) != kelvin_test_file(seed=5)


def test_kelvin_truth_is_the_closed_form():
    truth = kelvin_truth(fs_hz=10_000.0, contact_delay_s=0.01)
    k, c = kelvin_parameters(zeta=0.2, f_hz=5.0, mass_kg=873.0)
    r = kelvin_response(truth.time_s - 0.01, v0_mps=35 / 3.6, k_n_per_m=k, c_ns_per_m=c, mass_kg=873.0)
    t, a, v, x = truth
    np.testing.assert_array_equal(a, r.accel_mps2)
    np.testing.assert_array_equal(x, r.crush_m)
    assert truth.contact_time_s == 0.01
    assert t.size == int(round(0.02 * 1e4)) + int(round(0.36 * 1e4)) + 1


def test_synthetic_truth_of_a_square_pulse():
    # a = -A for 0 <= t < T: v = v0 - A t, x = v0 t - A t^2 / 2 (closed form)
    amp, length, v0 = 20 * G, 0.08, 10.0
    truth = synthetic_truth([0.0, length, length + 1e-9, 0.2], [-amp, -amp, 0.0, 0.0], v0_mps=v0, fs_hz=1000.0)
    tau = truth.time_s
    inside = (tau >= 0) & (tau < length - 1e-6)
    np.testing.assert_allclose(truth.velocity_mps[inside], v0 - amp * tau[inside], atol=1e-3)
    np.testing.assert_allclose(truth.crush_m[inside], v0 * tau[inside] - 0.5 * amp * tau[inside] ** 2, atol=1e-5)
    assert np.all(truth.velocity_mps[tau < 0] == v0)


@pytest.mark.parametrize(
    "kwargs",
    [dict(sign="up"), dict(time_unit="min"), dict(accel_unit="km/h/s"), dict(fs_hz=0.0), dict(noise_g=-1.0),
     dict(contact_delay_s=-0.1), dict(mass_kg=0.0), dict(offset_g=float("nan"))],
)
def test_bad_arguments(kwargs):
    with pytest.raises(CrashDataError):
        synthesize_test([0.1], _half_sine, **kwargs)


def test_bad_truth():
    with pytest.raises(CrashDataError):
        synthesize_test([0.0, 0.1], [1.0, 2.0, 3.0])
    with pytest.raises(CrashDataError):
        synthesize_test([-0.1], _half_sine)
    with pytest.raises(CrashDataError):
        synthesize_test([0.1], lambda t: np.full_like(t, np.nan))


def test_bundled_sample_is_what_make_samples_writes():
    spec = importlib.util.spec_from_file_location("make_samples", ROOT / "samples" / "make_samples.py")
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    kwargs = module.SAMPLES[SAMPLE.name]
    assert SAMPLE.read_text(encoding="utf-8") == kelvin_test_file(**kwargs)


def test_bundled_sample_analyses_to_its_truth():
    # Kelvin closed forms (Pawlus et al. section 2, eqs. 2-4 and 27) for zeta = 0.2, f = 5 Hz, v0 = 35 km/h
    record = read_crash_file(SAMPLE)
    v0 = record.metadata.impact_speed_mps
    pulse = process_pulse(record.signal(), v0_mps=v0, mass_kg=record.metadata.mass_kg)
    m = pulse_metrics(pulse)
    omega, zeta = 2 * math.pi * 5.0, 0.2
    r = math.sqrt(1 - zeta**2)
    t_m = math.atan(r / zeta) / r / omega
    crush = v0 / omega * math.exp(-zeta * omega * t_m)
    assert m.time_of_max_crush_s == pytest.approx(t_m, rel=0.02)
    assert m.max_crush_m == pytest.approx(crush, rel=0.02)
    assert abs(pulse.contact_time_s) < 0.001
    assert pulse.warnings == ()
