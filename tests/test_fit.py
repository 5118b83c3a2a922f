"""Least-squares model fits on synthetic, DAQ-like pulses run through the real processing chain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crashdash.errors import CrashDataError
from crashdash.filters import cfc_filter
from crashdash.models.fit import compare_models, fit_kelvin, fit_maxwell, fit_model_to_pulse, nrmse
from crashdash.models.kelvin import kelvin_parameters, kelvin_response
from crashdash.models.maxwell import maxwell_response
from crashdash.pulse import PulseSettings, process_pulse

# The DAQ-like pulses come from the bank's realistic channel (tests/conftest.py, daq_1200kg): m = 1200 kg, v0 = 15.6 m/s
M, V0 = 1200.0, 15.6
CFC60 = PulseSettings(cfc=60)


@pytest.mark.parametrize("zeta,f_hz", [(0.15, 4.0), (0.35, 6.0)])
def test_fit_kelvin_recovers_k_c_within_2_percent(zeta, f_hz, daq_1200kg):
    # acceptance: a synthetic Kelvin test with realistic noise (0.3 g) and ringing (2 g at 300 Hz)
    k, c = kelvin_parameters(zeta=zeta, f_hz=f_hz, mass_kg=M)
    fit = fit_kelvin(daq_1200kg("kelvin", zeta, f_hz).process(CFC60))
    assert fit.model == "kelvin" and fit.success
    assert fit.k_n_per_m == pytest.approx(k, rel=0.02)
    assert fit.c_ns_per_m == pytest.approx(c, rel=0.02)
    assert fit.filtered_cfc == 60
    assert fit.nrmse < 0.05
    d = fit.to_dict()
    assert set(d) >= {"k_n_per_m", "c_ns_per_m", "zeta", "f_hz", "nrmse", "max_crush_m", "time_of_max_crush_s",
                      "restitution"}


def test_fit_kelvin_decel_positive_file(daq_1200kg):
    k, c = kelvin_parameters(zeta=0.2, f_hz=5.0, mass_kg=M)
    fit = fit_kelvin(daq_1200kg("kelvin", 0.2, 5.0, sign=-1.0, seed=11).process(CFC60))
    assert fit.k_n_per_m == pytest.approx(k, rel=0.02) and fit.c_ns_per_m == pytest.approx(c, rel=0.02)


def maxwell_k_c(zeta, f_hz):
    omega = 2 * math.pi * f_hz
    k = M * omega**2
    return k, k / (2 * zeta * omega)  # zeta = k/(2 c omega)


def test_fit_maxwell_recovers_k_c_and_comparison_prefers_it(daq_1200kg):
    k, c = maxwell_k_c(0.3, 5.0)
    pulse = daq_1200kg("maxwell", 0.3, 5.0).process(CFC60)
    fit = fit_maxwell(pulse)
    assert fit.k_n_per_m == pytest.approx(k, rel=0.02)
    assert fit.c_ns_per_m == pytest.approx(c, rel=0.02)
    cmp_ = compare_models(pulse)
    assert cmp_.better_overall == "maxwell"
    assert cmp_.maxwell.nrmse < cmp_.kelvin.nrmse
    assert set(cmp_.loading_nrmse) == {"kelvin", "maxwell"} and cmp_.unloading_nrmse is not None
    assert "Maxwell fits better overall" in cmp_.summary


def test_comparison_prefers_kelvin_on_kelvin_pulse(daq_1200kg):
    cmp_ = compare_models(daq_1200kg("kelvin", 0.3, 5.0).process(CFC60))
    assert cmp_.better_overall == "kelvin"
    assert cmp_.better_loading == "kelvin"


def test_exact_fit_on_clean_arrays_without_filter():
    # no noise, no filter: the closed form is recovered to optimiser precision
    k, c = kelvin_parameters(zeta=0.4, f_hz=3.0, mass_kg=M)
    t = np.arange(-0.01, 0.4, 1e-4)
    a = kelvin_response(t, v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M).accel_mps2
    fit = fit_model_to_pulse(t, a, v0_mps=V0, mass_kg=M, model="kelvin")  # no t_m/C: grid start
    assert fit.start == "grid"
    assert fit.k_n_per_m == pytest.approx(k, rel=1e-6)
    assert fit.c_ns_per_m == pytest.approx(c, rel=1e-6)
    assert fit.nrmse < 1e-6
    assert fit.crush_error is None and fit.tm_error is None


def test_exact_maxwell_overdamped_on_clean_arrays():
    k, c = maxwell_k_c(1.5, 6.0)  # beyond transition damping: no t_m, no separation
    t = np.arange(0.0, 0.3, 1e-4)
    a = maxwell_response(t, v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M).accel_mps2
    fit = fit_model_to_pulse(t, a, v0_mps=V0, mass_kg=M, model="maxwell")
    assert fit.k_n_per_m == pytest.approx(k, rel=1e-5) and fit.c_ns_per_m == pytest.approx(c, rel=1e-5)
    assert fit.time_of_max_crush_s == math.inf and fit.to_dict()["time_of_max_crush_s"] is None


def test_nrmse_definition():
    # RMS([1, -1, 0, 0]) = sqrt(0.5); max|measured| = 4
    assert nrmse([1.0, 1.0, 3.0, 4.0], [0.0, 2.0, 3.0, 4.0]) == pytest.approx(math.sqrt(0.5) / 4)
    with pytest.raises(CrashDataError):
        nrmse([1.0], [0.0])


def test_errors(kelvin_daq_1200kg):
    pulse = kelvin_daq_1200kg.process(CFC60, mass_kg=None)
    with pytest.raises(CrashDataError, match="mass"):
        fit_kelvin(pulse)
    with pytest.raises(CrashDataError):
        fit_model_to_pulse([0.0, 1.0], [0.0, 1.0], v0_mps=V0, mass_kg=M)
    with pytest.raises(CrashDataError):
        fit_model_to_pulse(np.arange(20.0), np.ones(20), v0_mps=V0, mass_kg=M, model="voigt")


@pytest.mark.parametrize("seed", [1, 3])
def test_fit_maxwell_over_seeds(seed, daq_1200kg):
    k, c = maxwell_k_c(0.3, 5.0)
    fit = fit_maxwell(daq_1200kg("maxwell", 0.3, 5.0, seed=seed).process(CFC60))
    assert fit.k_n_per_m == pytest.approx(k, rel=0.02) and fit.c_ns_per_m == pytest.approx(c, rel=0.02)
    assert abs(fit.contact_shift_s) < 1e-3


def test_contact_shift_recovered_on_clean_arrays():
    # the model's contact 1.5 ms after t = 0 of the axis: the shift is fitted, k and c recovered
    k, c = kelvin_parameters(zeta=0.3, f_hz=4.0, mass_kg=M)
    t = np.arange(-0.02, 0.3, 1e-4)
    a = kelvin_response(t - 0.0015, v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M).accel_mps2
    a = cfc_filter(a, fs_hz=1e4, cfc=60)  # measured like a DAQ channel: CFC 60
    fit = fit_model_to_pulse(t, a, v0_mps=V0, mass_kg=M, model="kelvin", fit_shift=True, cfc=60, sample_rate_hz=1e4)
    assert fit.contact_shift_s == pytest.approx(0.0015, abs=1e-4)  # within a sample (a point-sampled step vs cell averages)
    assert fit.k_n_per_m == pytest.approx(k, rel=2e-3) and fit.c_ns_per_m == pytest.approx(c, rel=2e-3)


@pytest.mark.parametrize("zeta,f_hz,seed", [(0.2, 5.0, 0), (0.4, 7.0, 5)])
def test_acceptance_synth_file_to_fit(zeta, f_hz, seed):
    # acceptance (issue 3): crashdash.synth file (0.3 g noise, 2 g ringing at 300 Hz, 20 kHz) -> reader ->
    # process_pulse (CFC 60) -> fit_kelvin recovers k and c within 2 %
    from crashdash.readers import read_crash_bytes
    from crashdash.synth import kelvin_test_file

    text = kelvin_test_file(mass_kg=873.0, impact_speed_kmh=35.0, zeta=zeta, f_hz=f_hz, seed=seed)
    record = read_crash_bytes({"synthetic.csv": text.encode()})
    v0 = 35.0 / 3.6
    pulse = process_pulse(record.signal(), v0_mps=v0, mass_kg=873.0, settings=PulseSettings(cfc=60))
    k, c = kelvin_parameters(zeta=zeta, f_hz=f_hz, mass_kg=873.0)
    fit = fit_kelvin(pulse)
    assert fit.k_n_per_m == pytest.approx(k, rel=0.02)
    assert fit.c_ns_per_m == pytest.approx(c, rel=0.02)


def test_a_fit_builds_its_full_length_histories_only_when_read(daq_1200kg):
    """The fitted response and the compared acceleration over the whole time axis are evaluated when read (a command
    that reports only the fitted values never holds them): the closed form at the fitted values, shifted by the
    fitted contact shift, the filtered comparison on the scored segment; they survive pickling (batch workers)."""
    import pickle

    pulse = daq_1200kg("maxwell", 0.3, 5.0).process(CFC60)
    fit = fit_maxwell(pulse)
    assert "response" not in vars(fit) and "compared_accel_mps2" not in vars(fit)
    t = pulse.time_s
    expected = maxwell_response(t - fit.contact_shift_s, v0_mps=pulse.v0_mps, k_n_per_m=fit.k_n_per_m,
                                c_ns_per_m=fit.c_ns_per_m, mass_kg=pulse.mass_kg)
    np.testing.assert_allclose(fit.response.accel_mps2, expected.accel_mps2, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(fit.response.crush_m, expected.crush_m, rtol=1e-12, atol=1e-12)
    assert fit.response.time_s is t or np.array_equal(fit.response.time_s, t)
    assert fit.separation_time_s == pytest.approx(expected.separation_time_s + fit.contact_shift_s, rel=1e-12)
    seg = fit.score.segment
    np.testing.assert_array_equal(fit.compared_accel_mps2[seg], fit.score.segment_accel_mps2)
    np.testing.assert_array_equal(fit.compared_accel_mps2[~seg], fit.response.accel_mps2[~seg])
    win = fit.score.window
    assert nrmse(fit.compared_accel_mps2[win], pulse.accel_mps2[win]) == pytest.approx(fit.nrmse, rel=1e-12)
    back = pickle.loads(pickle.dumps(fit))
    assert back == fit and np.array_equal(back.response.accel_mps2, fit.response.accel_mps2)
    assert set(fit.to_dict()) == {"model", "k_n_per_m", "c_ns_per_m", "zeta", "f_hz", "nrmse", "max_crush_m",
                                  "time_of_max_crush_s", "restitution", "separation_time_s", "crush_error",
                                  "tm_error", "success", "message", "filtered_cfc", "window_s", "contact_shift_s"}
