"""Offset removal, contact-instant detection and sign detection."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.preprocess import detect_contact, detect_sign, noise_band, remove_offset, validate_series

G = 9.80665


def _half_sine(t, *, start_s, peak_g=30.0, length_s=0.1):
    tau = t - start_s
    return np.where((tau >= 0) & (tau <= length_s), -peak_g * G * np.sin(np.pi * tau / length_s), 0.0)


def _record(fs=20_000.0, pre_s=0.02, post_s=0.3):
    return (np.arange(-int(round(pre_s * fs)), int(round(post_s * fs))) / fs), fs


def test_offset_is_the_mean_before_contact():
    t, _ = _record()
    rng = np.random.default_rng(1)
    noise = 0.3 * G * rng.standard_normal(t.size)
    a = _half_sine(t, start_s=0.0) + 0.7 * G + noise
    out = remove_offset(t, a, contact_time_s=0.0)
    n_pre = int(np.sum(t < -0.0005))
    assert out.n_samples == n_pre
    # mean of n white-noise samples: standard error 0.3 g / sqrt(n); allow 4 of them
    assert out.offset_mps2 == pytest.approx(0.7 * G, abs=4 * 0.3 * G / np.sqrt(n_pre))
    np.testing.assert_allclose(out.accel_mps2, a - out.offset_mps2)
    assert out.warnings == ()


def test_offset_uses_every_sample_before_a_delayed_contact():
    t, _ = _record()
    a = np.where(t < 0.015, 2.0, -100.0)
    out = remove_offset(t, a, contact_time_s=0.015)
    assert out.offset_mps2 == pytest.approx(2.0)
    assert out.n_samples == int(np.sum(t < 0.015 - 0.0005))


def test_no_pre_contact_samples_means_no_offset_removal_and_a_warning():
    t = np.arange(1000) / 10_000.0
    a = _half_sine(t, start_s=0.0) + 1.0
    out = remove_offset(t, a, contact_time_s=0.0)
    assert out.offset_mps2 == 0.0 and out.n_samples == 0
    np.testing.assert_array_equal(out.accel_mps2, a)
    assert len(out.warnings) == 1 and "not removed" in out.warnings[0]


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("fs", [10_000.0, 20_000.0])
def test_contact_of_a_step_pulse_found_to_a_sample(sign, fs):
    # A Kelvin pulse with damping starts with a step (Pawlus et al. eq. 4 at t = 0: a(0) = -2 zeta omega v0).
    t, _ = _record(fs=fs)
    rng = np.random.default_rng(2)
    contact = 0.0123
    a = sign * np.where(t >= contact, -12.0 * G, 0.0) + 0.3 * G * rng.standard_normal(t.size) + 0.4 * G
    found = detect_contact(t, a)
    assert found.detected
    assert abs(found.contact_time_s - contact) <= 1.5 / fs


@pytest.mark.parametrize("contact", [0.0, 0.0042, 0.030])
def test_contact_of_a_half_sine_with_ringing_within_1ms(contact):
    t, fs = _record()
    rng = np.random.default_rng(3)
    tau = t - contact
    ringing = np.where(tau >= 0, 2.0 * G * np.exp(-tau / 0.03) * np.sin(2 * np.pi * 300 * tau), 0.0)
    a = _half_sine(t, start_s=contact) + ringing + 0.3 * G * rng.standard_normal(t.size)
    found = detect_contact(t, a)
    assert found.detected
    assert found.noise.source == "pre-trigger"
    assert found.noise.sigma_mps2 == pytest.approx(0.3 * G, rel=0.15)
    assert abs(found.contact_time_s - contact) < 0.001


def test_contact_without_pre_trigger_uses_the_difference_noise_estimate():
    t = np.arange(6000) / 20_000.0
    rng = np.random.default_rng(4)
    a = _half_sine(t, start_s=0.020) + 0.3 * G * rng.standard_normal(t.size)
    found = detect_contact(t, a)
    assert found.noise.source == "differences"
    assert found.noise.sigma_mps2 == pytest.approx(0.3 * G, rel=0.15)
    assert abs(found.contact_time_s - 0.020) < 0.001


def test_contact_at_the_first_sample_when_the_record_starts_with_the_pulse():
    t = np.arange(4000) / 20_000.0
    a = np.where(t >= 0, -15.0 * G, 0.0)
    found = detect_contact(t, a)
    assert found.index == 0 and found.contact_time_s == 0.0


def test_no_pulse_means_no_detection_and_a_warning():
    t, _ = _record()
    a = 0.3 * G * np.random.default_rng(5).standard_normal(t.size)
    found = detect_contact(t, a)
    assert not found.detected
    assert found.contact_time_s == pytest.approx(0.0, abs=1e-12)
    assert any("No sustained departure" in w for w in found.warnings)


def test_a_spike_shorter_than_1ms_is_not_contact():
    t, _ = _record()
    a = np.where((t > -0.010) & (t < -0.0097), -20.0 * G, 0.0) + _half_sine(t, start_s=0.050)
    found = detect_contact(t, a)
    assert abs(found.contact_time_s - 0.050) < 0.001


def test_noise_band_from_pre_trigger():
    t, _ = _record()
    a = np.where(t < 0, 1.5, -50.0)
    band = noise_band(t, a)
    assert band.source == "pre-trigger" and band.baseline_mps2 == pytest.approx(1.5) and band.sigma_mps2 == 0.0


def test_sign_sae_and_decel_positive_detected():
    t, _ = _record()
    a = _half_sine(t, start_s=0.0)
    assert detect_sign(t, a).convention == "sae" and not detect_sign(t, a).flip
    flipped = detect_sign(t, -a)
    assert flipped.convention == "decel_positive" and flipped.flip
    # the area of a 30 g, 100 ms half-sine: 2/pi * 30 g * 0.1 s = 18.73 m/s
    assert flipped.area_mps == pytest.approx(2 / np.pi * 30 * G * 0.1, rel=1e-3)
    assert flipped.dominance == pytest.approx(1.0)


def test_forced_sign_overrides_and_warns_when_it_contradicts_the_data():
    t, _ = _record()
    a = _half_sine(t, start_s=0.0)
    forced = detect_sign(t, a, sign="decel_positive")
    assert forced.flip and any("forced" in w for w in forced.warnings)
    agreed = detect_sign(t, a, sign="sae")
    assert not agreed.flip and agreed.warnings == ()


def test_ambiguous_sign_warns():
    t, _ = _record()
    a = np.where((t >= 0) & (t < 0.1), 10.0 * G * np.sin(2 * np.pi * t / 0.1), 0.0)
    out = detect_sign(t, a)
    assert any("ambiguous" in w for w in out.warnings)


def test_sign_choice_validated():
    t, _ = _record()
    with pytest.raises(CrashDataError, match="sign"):
        detect_sign(t, np.zeros_like(t), sign="up")


@pytest.mark.parametrize(
    "t, a",
    [
        ([0.0, 1.0, 2.0], [1.0, 2.0]),
        ([0.0], [1.0]),
        ([0.0, 2.0, 1.0], [1.0, 2.0, 3.0]),
        ([0.0, 1.0, np.nan], [1.0, 2.0, 3.0]),
        ([[0.0, 1.0]], [[1.0, 2.0]]),
        (["a", "b"], [1.0, 2.0]),
    ],
)
def test_validate_series_refuses_bad_series(t, a):
    with pytest.raises(CrashDataError):
        validate_series(t, a)


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=2, max_size=400),
    start=st.floats(-0.05, 0.05),
)
def test_property_preprocessing_never_raises_on_finite_data(values, start):
    a = np.asarray(values)
    t = start + np.arange(a.size) / 10_000.0
    found = detect_contact(t, a)
    assert 0 <= found.index < a.size and found.contact_time_s == t[found.index]
    out = remove_offset(t, a, contact_time_s=found.contact_time_s)
    assert out.accel_mps2.shape == a.shape
    assert detect_sign(t, out.accel_mps2, contact_time_s=found.contact_time_s).convention in ("sae", "decel_positive")
