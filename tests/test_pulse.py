"""Integration and crash-pulse metrics against closed-form pulses and synthetic DAQ files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.models.kelvin import kelvin_parameters, kelvin_response
from crashdash.pulse import PulseMetrics, PulseSettings, first_stop, integrate, process_pulse, pulse_metrics
from crashdash.readers import read_crash_bytes
from crashdash.record import Signal
from crashdash.synth import kelvin_test_file

G = 9.80665
RAW = PulseSettings(cfc=None)
METRIC_KEYS = ["peak_decel_g", "peak_time_s", "max_crush_m", "time_of_max_crush_s", "separation_time_s",
               "rebound_speed_mps", "restitution", "delta_v_mps", "esw_mps2", "centroid_time_s", "tc_over_tm",
               "barrier_peak_force_n", "barrier_energy_ratio", "impulse_ratio"]


def _signal(t, a, fs):
    return Signal(name="x", time_s=np.asarray(t, float), accel_mps2=np.asarray(a, float), sample_rate_hz=fs,
                  unit_in_file="m/s^2")


def _grid(fs, pre_s=0.02, post_s=0.3):
    return np.arange(-int(round(pre_s * fs)), int(round(post_s * fs)) + 1) / fs


def _kelvin_closed_form(*, zeta, f_hz, v0):
    """t_m, C, t_f, COR of a Kelvin pulse from Pawlus et al. section 2 (eqs. 7, 8 and the t_m, C relations)."""
    omega = 2 * math.pi * f_hz
    r = math.sqrt(1 - zeta**2)
    t_m = math.atan(r / zeta) / r / omega
    crush = v0 / omega * math.exp(-zeta * omega * t_m)
    t_f = math.acos(2 * zeta**2 - 1) / (omega * r)
    cor = math.exp(-zeta / r * math.acos(2 * zeta**2 - 1))
    return t_m, crush, t_f, cor


# ---------------------------------------------------------------------------------------------------- integrate
@settings(max_examples=50, deadline=None)
@given(
    accel=st.floats(-500, 500), v0=st.floats(-50, 50), fs=st.floats(100, 1e5), n=st.integers(2, 2000),
    start=st.floats(-1, 1),
)
def test_property_constant_acceleration_is_integrated_exactly(accel, v0, fs, n, start):
    t = start + np.arange(n) / fs
    v, x = integrate(t, np.full(n, accel), v0)
    tau = t - t[0]
    scale = 1 + abs(v0) + abs(accel) * tau[-1]
    np.testing.assert_allclose(v, v0 + accel * tau, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(x, v0 * tau + 0.5 * accel * tau**2, rtol=0, atol=1e-9 * scale * (1 + tau[-1]))


@settings(max_examples=50, deadline=None)
@given(c=st.lists(st.floats(-100, 100), min_size=4, max_size=4), n=st.integers(50, 3000))
def test_property_integrating_a_polynomials_derivative_gives_the_polynomial(c, n):
    c0, c1, c2, c3 = c
    t = np.linspace(0.0, 0.3, n)
    dt = t[1] - t[0]
    p = c0 + c1 * t + c2 * t**2 + c3 * t**3
    dp = c1 + 2 * c2 * t + 3 * c3 * t**2
    v, _ = integrate(t, dp, c0)
    # trapezoid error of the integral of dp: (dt^2 / 12) * integral of p''' = dt^2 / 12 * 6 c3 t
    bound = dt**2 / 2 * abs(c3) * t + 1e-9 * (1 + np.abs(p).max())
    assert np.all(np.abs(v - p) <= bound)


@settings(max_examples=40, deadline=None)
@given(
    a=st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=300), alpha=st.floats(-5, 5), beta=st.floats(-5, 5),
    v1=st.floats(-20, 20), v2=st.floats(-20, 20),
)
def test_property_integration_is_linear(a, alpha, beta, v1, v2):
    a1 = np.asarray(a)
    a2 = np.cos(np.arange(a1.size)) * 100
    t = np.arange(a1.size) / 1000.0
    va, xa = integrate(t, a1, v1)
    vb, xb = integrate(t, a2, v2)
    vc, xc = integrate(t, alpha * a1 + beta * a2, alpha * v1 + beta * v2)
    tol = 1e-9 * (1 + np.abs(alpha * va).max() + np.abs(beta * vb).max())
    np.testing.assert_allclose(vc, alpha * va + beta * vb, rtol=0, atol=tol)
    np.testing.assert_allclose(xc, alpha * xa + beta * xb, rtol=0, atol=tol)


def test_integrate_refuses_bad_input():
    with pytest.raises(CrashDataError):
        integrate([0.0, 1.0], [1.0], 1.0)
    with pytest.raises(CrashDataError):
        integrate([0.0, 1.0], [1.0, 2.0], float("nan"))


# ------------------------------------------------------------------------------------------ closed-form pulses
@pytest.mark.parametrize("cfc", [None, 60, 180])
def test_half_sine_pulse(cfc):
    # a = -A sin(pi t / T): v = v0 - (A T / pi)(1 - cos(pi t / T)), x = v0 t - (A T / pi)(t - (T / pi) sin(pi t / T))
    amp, length, v0, fs = 30 * G, 0.1, 10.0, 10_000.0
    t = _grid(fs)
    a = np.where((t >= 0) & (t <= length), -amp * np.sin(np.pi * t / length), 0.0)
    t_m = length / np.pi * math.acos(1 - v0 * np.pi / (amp * length))
    crush = v0 * t_m - amp * length / np.pi * (t_m - length / np.pi * math.sin(np.pi * t_m / length))
    v_rebound = 2 * amp * length / np.pi - v0
    m = pulse_metrics(process_pulse(_signal(t, a, fs), v0_mps=v0, settings=PulseSettings(cfc=cfc)))
    assert m.time_of_max_crush_s == pytest.approx(t_m, rel=0.005)
    assert m.max_crush_m == pytest.approx(crush, rel=0.005)
    assert m.peak_decel_g == pytest.approx(30.0, rel=0.005)
    assert m.peak_time_s == pytest.approx(length / 2, abs=0.001)
    assert m.separation_time_s == pytest.approx(length, abs=0.002)
    assert m.rebound_speed_mps == pytest.approx(v_rebound, rel=0.005)
    assert m.restitution == pytest.approx(v_rebound / v0, rel=0.005)
    assert m.delta_v_mps == pytest.approx(v0 + v_rebound, rel=0.005)


@pytest.mark.parametrize("cfc", [None, 180])
def test_square_wave_pulse(cfc):
    # a = -A for 0 <= t < T: t_m = v0 / A, C = v0^2 / (2A), ESW = A, t_c / t_m = 1/2 (constant deceleration; Pawlus et al. eq. 26)
    amp, length, v0, fs = 20 * G, 0.08, 10.0, 10_000.0
    t = _grid(fs)
    a = np.where((t >= 0) & (t < length - 0.5 / fs), -amp, 0.0)
    m = pulse_metrics(process_pulse(_signal(t, a, fs), v0_mps=v0, settings=PulseSettings(cfc=cfc)))
    assert m.time_of_max_crush_s == pytest.approx(v0 / amp, rel=0.005)
    assert m.max_crush_m == pytest.approx(v0**2 / (2 * amp), rel=0.005)
    assert m.esw_mps2 == pytest.approx(amp, rel=0.005)
    assert m.tc_over_tm == pytest.approx(0.5, rel=0.005)
    assert m.separation_time_s == pytest.approx(length, abs=0.002)
    assert m.rebound_speed_mps == pytest.approx(amp * length - v0, rel=0.01)


@pytest.mark.parametrize("zeta, f_hz", [(0.2, 5.0), (0.05, 2.2), (0.5, 8.0)])
@pytest.mark.parametrize("cfc", [None, 60])
def test_kelvin_pulse_against_the_closed_forms(zeta, f_hz, cfc):
    # 20 kHz: a damped Kelvin pulse starts with a step (56 g for zeta = 0.5, f = 8 Hz); once filtered, the sampled step
    # carries half a sample of extra area (a(0) dt / 2), 0.5 % of C at 10 kHz, 0.25 % at 20 kHz.
    v0, mass, fs = 11.0, 873.0, 20_000.0
    k, c = kelvin_parameters(zeta=zeta, f_hz=f_hz, mass_kg=mass)
    t = _grid(fs, post_s=0.6)
    a = kelvin_response(t, v0_mps=v0, k_n_per_m=k, c_ns_per_m=c, mass_kg=mass).accel_mps2
    t_m, crush, t_f, cor = _kelvin_closed_form(zeta=zeta, f_hz=f_hz, v0=v0)
    p = process_pulse(_signal(t, a, fs), v0_mps=v0, mass_kg=mass, settings=PulseSettings(cfc=cfc))
    m = pulse_metrics(p)
    assert p.contact_time_s == pytest.approx(0.0, abs=1.5 / fs)
    assert m.time_of_max_crush_s == pytest.approx(t_m, rel=0.005)
    assert m.max_crush_m == pytest.approx(crush, rel=0.005)
    assert m.separation_time_s == pytest.approx(t_f, abs=0.002)
    assert m.restitution == pytest.approx(cor, rel=0.01)
    assert m.esw_mps2 == pytest.approx(v0**2 / (2 * crush), rel=0.01)
    assert m.centroid_time_s == pytest.approx(crush / v0, rel=0.005)
    assert p.warnings == ()


@pytest.mark.parametrize("cfc", [None, 180])
def test_manual_contact_between_samples(cfc):
    # square pulse starting between two samples; with the contact time given by hand, t_m = v0 / A, C = v0^2 / (2A)
    amp, v0, fs, start = 20 * G, 10.0, 10_000.0, 0.01234
    t = _grid(fs)
    a = np.where((t >= start) & (t < start + 0.08), -amp, 0.0)
    p = process_pulse(_signal(t, a, fs), v0_mps=v0, settings=PulseSettings(cfc=cfc, contact_time_s=start))
    m = pulse_metrics(p)
    assert p.contact_time_s == start
    assert m.time_of_max_crush_s == pytest.approx(v0 / amp, rel=0.005)
    assert m.max_crush_m == pytest.approx(v0**2 / (2 * amp), rel=0.005)


def test_paper_fiesta_kelvin_parameters_reproduce_tm_and_c():
    # Pawlus et al. section 6.3: k = 166,809 N/m, c = 1,207 N s/m, m = 873 kg, v0 = 11 m/s give
    # t_m = 0.110 s and C = 0.737 m.
    fs = 10_000.0
    t = _grid(fs, post_s=0.5)
    a = kelvin_response(t, v0_mps=11.0, k_n_per_m=166_809.0, c_ns_per_m=1_207.0, mass_kg=873.0).accel_mps2
    m = pulse_metrics(process_pulse(_signal(t, a, fs), v0_mps=11.0, settings=RAW))
    assert m.time_of_max_crush_s == pytest.approx(0.110, abs=0.0006)
    assert m.max_crush_m == pytest.approx(0.737, abs=0.0006)


# -------------------------------------------------------------------------------------------- synthetic files
def _from_file(text, **kw):
    record = read_crash_bytes({"synthetic.csv": text.encode()})
    return record, process_pulse(record.signal(), v0_mps=record.metadata.impact_speed_mps,
                                 mass_kg=record.metadata.mass_kg, **kw)


@pytest.mark.parametrize("fs", [10_000.0, 20_000.0])
@pytest.mark.parametrize(
    "variant",
    [
        dict(),
        dict(sign="decel_positive", contact_delay_s=0.0123),
        dict(time_unit="ms", accel_unit="mps2", offset_g=0.8, contact_delay_s=0.004),
        dict(sign="decel_positive", time_unit="ms", offset_g=-0.5, seed=7),
    ],
)
def test_pipeline_on_a_noisy_synthetic_kelvin_test(fs, variant):
    # Acceptance: 0.3 g noise and 2 g ringing at 300 Hz; C and t_m within 2 % of the truth, contact within 1 ms.
    v0 = 35 / 3.6
    text = kelvin_test_file(zeta=0.2, f_hz=5.0, fs_hz=fs, noise_g=0.3, ringing_g=2.0, ringing_hz=300.0, **variant)
    record, pulse = _from_file(text)
    m = pulse_metrics(pulse)
    t_m, crush, t_f, cor = _kelvin_closed_form(zeta=0.2, f_hz=5.0, v0=v0)
    assert abs(pulse.contact_time_s - variant.get("contact_delay_s", 0.0)) < 0.001
    assert pulse.sign_flipped == (variant.get("sign") == "decel_positive")
    assert m.time_of_max_crush_s == pytest.approx(t_m, rel=0.02)
    assert m.max_crush_m == pytest.approx(crush, rel=0.02)
    assert m.separation_time_s == pytest.approx(t_f, abs=0.003)
    assert m.restitution == pytest.approx(cor, abs=0.03)
    polarity = -1 if variant.get("sign") == "decel_positive" else 1
    assert pulse.offset_mps2 == pytest.approx(polarity * variant.get("offset_g", 0.0) * G, abs=0.05 * G)
    assert pulse.warnings == ()
    assert pulse.mass_kg == 873.0


def test_gaussian_route_on_the_synthetic_kelvin_test():
    v0 = 35 / 3.6
    _, pulse = _from_file(kelvin_test_file(seed=3), settings=PulseSettings(route="gaussian", n_gaussians=3))
    m = pulse_metrics(pulse)
    t_m, crush, _, _ = _kelvin_closed_form(zeta=0.2, f_hz=5.0, v0=v0)
    assert pulse.gaussian is not None and pulse.gaussian.n == 3
    assert m.time_of_max_crush_s == pytest.approx(t_m, rel=0.02)
    assert m.max_crush_m == pytest.approx(crush, rel=0.02)
    assert any("Gaussian" in s for s in pulse.steps)


def test_manual_and_disabled_contact_detection():
    _, detected = _from_file(kelvin_test_file(contact_delay_s=0.010))
    _, manual = _from_file(kelvin_test_file(contact_delay_s=0.010), settings=PulseSettings(contact_time_s=0.010))
    _, trigger = _from_file(kelvin_test_file(contact_delay_s=0.010), settings=PulseSettings(detect_contact=False))
    assert manual.contact_time_s == 0.010 and trigger.contact_time_s == 0.0
    tm_detected = pulse_metrics(detected).time_of_max_crush_s
    assert pulse_metrics(manual).time_of_max_crush_s == pytest.approx(tm_detected, abs=2e-4)
    # with contact taken at the trigger, everything happens 10 ms later
    assert pulse_metrics(trigger).time_of_max_crush_s == pytest.approx(tm_detected + 0.010, abs=5e-4)
    with pytest.raises(CrashDataError, match="outside the record"):
        _from_file(kelvin_test_file(), settings=PulseSettings(contact_time_s=5.0))


def test_record_shapes_and_contract_fields():
    record, pulse = _from_file(kelvin_test_file())
    n = record.signal().time_s.size
    for arr in (pulse.time_s, pulse.accel_mps2, pulse.raw_accel_mps2, pulse.velocity_mps, pulse.crush_m):
        assert arr.shape == (n,)
    k = int(np.searchsorted(pulse.time_s, 0.0))
    assert pulse.time_s[k] == pytest.approx(0.0, abs=1e-12) and pulse.crush_m[k] == pytest.approx(0.0, abs=1e-12)
    assert pulse.velocity_mps[k] == pytest.approx(pulse.v0_mps, rel=0.01)
    assert np.all(pulse.velocity_mps[pulse.time_s < -0.0101] == pulse.v0_mps)
    assert pulse.sample_rate_hz == 20_000.0 and pulse.settings == PulseSettings()


# --------------------------------------------------------------------------------------- consistency warnings
def _kelvin_signal(scale=1.0, fs=10_000.0):
    k, c = kelvin_parameters(zeta=0.2, f_hz=5.0, mass_kg=873.0)
    t = _grid(fs)
    a = kelvin_response(t, v0_mps=35 / 3.6, k_n_per_m=k, c_ns_per_m=c, mass_kg=873.0).accel_mps2
    return _signal(t, scale * a, fs)


def test_warning_when_v0_is_too_high_for_the_pulse():
    # the paper's Fiesta data integrated from 40 instead of 35 km/h is the motivating case; here 3 x v0
    pulse = process_pulse(_kelvin_signal(), v0_mps=3 * 35 / 3.6)
    m = pulse_metrics(pulse)
    assert m.time_of_max_crush_s is None and m.max_crush_m is None and m.esw_mps2 is None
    assert m.separation_time_s is None and m.restitution is None
    assert any("never reaches zero" in w for w in pulse.warnings)
    assert m.delta_v_mps == pytest.approx(35 / 3.6 * (1 + 0.5717), rel=0.02)  # v0 (1 + COR(0.2)) of the pulse


def test_warning_when_v0_is_too_low():
    pulse = process_pulse(_kelvin_signal(), v0_mps=2.0)
    assert any("exceeds the impact speed" in w for w in pulse.warnings)


def test_warning_for_an_offset_left_in_the_data():
    text = kelvin_test_file(offset_g=0.5, noise_g=0.0, ringing_g=0.0)
    _, pulse = _from_file(text, settings=PulseSettings(remove_offset=False))
    assert any("+0.50 g" in w and "offset" in w for w in pulse.warnings)
    assert any("drifts" in w for w in pulse.warnings)
    _, cleaned = _from_file(text)
    assert cleaned.warnings == ()


@pytest.mark.parametrize("scale", [1 / 100, 50.0])
def test_warning_for_implausible_units(scale):
    pulse = process_pulse(_kelvin_signal(scale), v0_mps=35 / 3.6 * scale)
    assert any("acceleration unit" in w for w in pulse.warnings)


def test_forced_wrong_sign_warns():
    _, pulse = _from_file(kelvin_test_file(sign="decel_positive"), settings=PulseSettings(sign="sae"))
    assert any("forced" in w for w in pulse.warnings)
    assert any("never reaches zero" in w for w in pulse.warnings)


# ---------------------------------------------------------------------------------------------- result types
def test_metrics_to_dict_is_json_with_the_contract_keys():
    d = pulse_metrics(process_pulse(_kelvin_signal(), v0_mps=35 / 3.6)).to_dict()
    assert list(d) == METRIC_KEYS
    json.dumps(d)
    missing = pulse_metrics(process_pulse(_kelvin_signal(), v0_mps=30.0)).to_dict()
    assert missing["max_crush_m"] is None and missing["restitution"] is None
    assert PulseMetrics(**{**d, "esw_mps2": float("nan")}).to_dict()["esw_mps2"] is None


@pytest.mark.parametrize(
    "kwargs",
    [dict(cfc=0), dict(cfc="60"), dict(sign="up"), dict(route="fft"), dict(n_gaussians=0), dict(n_gaussians=2.5),
     dict(contact_time_s=float("nan")), dict(detect_contact="yes")],
)
def test_settings_validated(kwargs):
    with pytest.raises(CrashDataError):
        PulseSettings(**kwargs)


def test_process_pulse_refuses_bad_arguments():
    with pytest.raises(CrashDataError):
        process_pulse(_kelvin_signal(), v0_mps=0.0)
    with pytest.raises(CrashDataError):
        process_pulse(_kelvin_signal(), v0_mps=10.0, mass_kg=-1.0)
    with pytest.raises(CrashDataError):
        process_pulse("not a signal", v0_mps=10.0)  # type: ignore[arg-type]
    with pytest.raises(CrashDataError, match="sample rate"):
        process_pulse(_kelvin_signal(fs=500.0), v0_mps=10.0)  # CFC 60 needs 594 Hz


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.floats(-1e5, 1e5), min_size=2, max_size=300),
    fs=st.sampled_from([100.0, 1000.0, 10_000.0]),
    start=st.floats(-0.05, 0.05),
    cfc=st.sampled_from([None, 60, 180]),
    v0=st.floats(0.1, 50),
)
def test_property_process_pulse_raises_only_crashdataerror(values, fs, start, cfc, v0):
    a = np.asarray(values)
    t = start + np.arange(a.size) / fs
    try:
        pulse = process_pulse(_signal(t, a, fs), v0_mps=v0, settings=PulseSettings(cfc=cfc))
        pulse_metrics(pulse).to_dict()
    except CrashDataError:
        pass


# ------------------------------------------------------------------------------ time zero and barrier balances
def _late_half_sine(onset=0.004, amp=30 * G, length=0.1, fs=10_000.0):
    t = _grid(fs)
    tau = t - onset
    return t, np.where((tau >= 0) & (tau <= length), -amp * np.sin(np.pi * np.clip(tau, 0, length) / length), 0.0)


def test_time_zero_source_decides_between_the_file_and_detection():
    t, a = _late_half_sine()
    sig = _signal(t, a, 10_000.0)
    auto = process_pulse(sig, v0_mps=10.0)
    assert auto.contact_source == "detected" and auto.contact_time_s == pytest.approx(0.004, abs=0.0006)
    from_file = process_pulse(sig, v0_mps=10.0, time_zero_source="file")
    assert from_file.contact_source == "file" and from_file.contact_time_s == 0.0
    assert from_file.onset_time_s == pytest.approx(auto.contact_time_s)
    assert any("Onset of deceleration" in s for s in from_file.steps)
    meta = process_pulse(sig, v0_mps=10.0, time_zero_source="metadata")
    assert meta.contact_source == "metadata"
    forced = process_pulse(sig, v0_mps=10.0, time_zero_source="file", settings=PulseSettings(detect_contact=True))
    assert forced.contact_source == "detected"
    off = process_pulse(sig, v0_mps=10.0, settings=PulseSettings(detect_contact=False))
    assert off.contact_source == "file" and off.contact_time_s == 0.0
    manual = process_pulse(sig, v0_mps=10.0, settings=PulseSettings(contact_time_s=0.001), time_zero_source="file")
    assert manual.contact_source == "manual"
    # the file's t = 0 keeps the crush of the first 4 ms: C grows by v0·onset (closed form of the shifted half-sine)
    c_file, c_auto = pulse_metrics(from_file).max_crush_m, pulse_metrics(auto).max_crush_m
    assert c_file - c_auto == pytest.approx(10.0 * auto.contact_time_s, rel=0.02)
    with pytest.raises(CrashDataError, match="time_zero_source"):
        process_pulse(sig, v0_mps=10.0, time_zero_source="trigger")


@pytest.mark.parametrize("cfc", [None, 60])
def test_barrier_balances_of_a_rigid_body(cfc):
    # F = −m·a for a rigid vehicle: ∫F dx to t_m = ½·m·v0² and ∫F dt to separation = m·ΔV (work-energy and impulse-momentum of the rigid body)
    from dataclasses import replace

    t, a = _late_half_sine(onset=0.0)
    mass, v0 = 1200.0, 10.0
    pulse = process_pulse(_signal(t, a, 10_000.0), v0_mps=v0, mass_kg=mass, settings=PulseSettings(cfc=cfc),
                          time_zero_source="file")
    with_barrier = replace(pulse, barrier_force_n=-mass * pulse.accel_mps2)
    m = pulse_metrics(with_barrier)
    assert m.barrier_peak_force_n == pytest.approx(mass * 30 * G, rel=0.005)
    assert m.barrier_energy_ratio == pytest.approx(1.0, abs=0.002)
    assert m.impulse_ratio == pytest.approx(1.0, abs=0.002)
    assert pulse_metrics(pulse).barrier_energy_ratio is None
    heavy = pulse_metrics(replace(pulse, barrier_force_n=-1.3 * mass * pulse.accel_mps2))
    from crashdash.pulse import balance_warnings
    assert len(balance_warnings(heavy)) == 2 and not balance_warnings(m)
    no_mass = pulse_metrics(replace(with_barrier, mass_kg=None))
    assert no_mass.barrier_peak_force_n is not None and no_mass.impulse_ratio is None


def test_first_stop_is_the_interpolated_zero_crossing():
    # constant deceleration a from v0: v = v0 - a t is zero at t_m = v0 / a (here 12.5 ms, between samples 12 and 13
    # of a 1 kHz grid), and the straight line between two samples of a linear v is v itself
    t = np.arange(0.0, 0.05, 1e-3)
    stop = first_stop(t, 10.0 - 800.0 * t)
    assert stop is not None and stop.sample == 13
    assert stop.time_s == pytest.approx(10.0 / 800.0, abs=1e-12)
    assert stop.fraction == pytest.approx(0.5, abs=1e-9)
    assert first_stop(t, 10.0 - 100.0 * t) is None  # still moving at the end of the record
    assert first_stop(t, -1.0 - t) is None  # not moving into the barrier at contact
