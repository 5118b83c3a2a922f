"""Tests of the live model trials behind the app's sliders (crashdash.live)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crashdash import live
from crashdash.errors import CrashDataError
from crashdash.models.kelvin import kelvin_parameters, kelvin_response
from crashdash.models.fit import fit_kelvin, fit_maxwell
from crashdash.models.maxwell import maxwell_parameters, maxwell_response
from crashdash.pulse import PulseSettings, process_pulse, pulse_metrics
from crashdash.record import Signal

MASS_KG, V0_MPS = 873.0, 11.0
RAW = PulseSettings(cfc=None, remove_offset=False, detect_contact=False, sign="sae")


def _pulse_from(response_fn, *, fs_hz=10_000.0, duration_s=0.4, settings=RAW):
    t = np.arange(0.0, duration_s, 1.0 / fs_hz)
    accel = response_fn(t).accel_mps2
    signal = Signal(name="model", time_s=t, accel_mps2=accel, sample_rate_hz=fs_hz, unit_in_file="m/s^2")
    pulse = process_pulse(signal, v0_mps=V0_MPS, mass_kg=MASS_KG, settings=settings)
    return pulse, pulse_metrics(pulse)


def _kelvin(zeta, f_hz):
    k, c = kelvin_parameters(zeta=zeta, f_hz=f_hz, mass_kg=MASS_KG)
    return lambda t: kelvin_response(t, v0_mps=V0_MPS, k_n_per_m=k, c_ns_per_m=c, mass_kg=MASS_KG)


def test_kelvin_trial_at_the_true_parameters_matches():
    pulse, metrics = _pulse_from(_kelvin(0.2, 5.0))
    trial = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0)
    # k = 4π²f²m, c = 4πfζm (Pawlus et al. eqs. 29-30), checked by hand for f = 5 Hz, ζ = 0.2, m = 873 kg
    assert trial.k_n_per_m == pytest.approx(4 * math.pi**2 * 25 * 873)
    assert trial.c_ns_per_m == pytest.approx(4 * math.pi * 5 * 0.2 * 873)
    e = trial.errors
    # the pulse is the model integrated numerically: only discretisation error remains
    assert e.nrmse_accel < 1e-3 and e.nrmse_velocity < 1e-3 and e.nrmse_crush < 1e-3
    assert abs(e.crush_error) < 1e-3 and abs(e.tm_error) < 1e-3
    assert e.filtered_cfc is None


def test_kelvin_trial_errors_grow_away_from_the_truth():
    pulse, metrics = _pulse_from(_kelvin(0.2, 5.0))
    near = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0).errors
    stiff = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=6.0).errors
    damped = live.kelvin_trial(pulse, metrics, zeta=0.4, f_hz=5.0).errors
    assert stiff.nrmse_accel > 10 * near.nrmse_accel and damped.nrmse_accel > 10 * near.nrmse_accel
    # a stiffer spring peaks earlier and crushes less
    assert stiff.tm_error < 0 and stiff.crush_error < 0
    # f → 6/5 f: the Kelvin t_m scales with 1/f at fixed ζ
    assert stiff.model_tm_s == pytest.approx(metrics.time_of_max_crush_s * 5.0 / 6.0, rel=1e-3)


def test_kelvin_trial_filters_the_model_like_the_measurement():
    pulse, metrics = _pulse_from(_kelvin(0.2, 5.0), settings=PulseSettings(cfc=60, remove_offset=False,
                                                                             detect_contact=False, sign="sae"))
    trial = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0)
    assert trial.errors.filtered_cfc == 60
    # both sides see the same CFC 60 smoothing of the contact step, so the match stays close
    assert trial.errors.nrmse_accel < 0.01
    window = live.contact_window(pulse, metrics)
    assert trial.response.t_s.size == np.count_nonzero(window)


def test_maxwell_trial_at_the_true_parameters_matches():
    k, c = maxwell_parameters(zeta=0.3, f_hz=3.0, mass_kg=MASS_KG)
    pulse, metrics = _pulse_from(lambda t: maxwell_response(t, v0_mps=V0_MPS, k_n_per_m=k, c_ns_per_m=c,
                                                            mass_kg=MASS_KG))
    e = live.maxwell_trial(pulse, metrics, zeta=0.3, f_hz=3.0).errors
    assert e.nrmse_accel < 1e-3 and abs(e.crush_error) < 1e-3 and abs(e.tm_error) < 1e-3
    beyond = live.maxwell_trial(pulse, metrics, zeta=1.5, f_hz=3.0).errors
    assert beyond.model_tm_s == math.inf and beyond.tm_error is None


def test_transition_curve():
    k = MASS_KG * (2 * math.pi * 3.0) ** 2
    curve = live.maxwell_transition_curve(k_n_per_m=k, mass_kg=MASS_KG)
    c_t = curve.transition_c_ns_per_m
    assert c_t == pytest.approx(math.sqrt(k * MASS_KG) / 2)
    tm = curve.time_of_max_crush_s
    assert np.all(np.isinf(tm[curve.c_ns_per_m <= c_t]))
    finite = curve.c_ns_per_m > c_t
    assert np.all(np.isfinite(tm[finite])) and np.all(np.diff(tm[finite]) < 0)
    # very large damping: a pure spring, t_m = quarter period π/(2ω) = 1/(4f)
    assert tm[-1] == pytest.approx(1 / (4 * 3.0), rel=0.02)


def test_contact_window_needs_samples():
    pulse, metrics = _pulse_from(_kelvin(0.2, 5.0), fs_hz=40.0, duration_s=0.05)
    with pytest.raises(CrashDataError, match="fewer than 3 samples"):
        live.contact_window(pulse, metrics)


def test_contact_shift_moves_the_model_onset():
    true_shift = 0.002
    pulse, metrics = _pulse_from(lambda t: _kelvin(0.2, 5.0)(t - true_shift))
    unshifted = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0)
    shifted = live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0, contact_shift_s=true_shift)
    assert shifted.errors.nrmse_accel < 0.1 * unshifted.errors.nrmse_accel
    assert shifted.response.t_s[0] == 0.0  # drawn on the pulse's own time axis
    # t_m of the shifted model: the closed-form t_m plus the shift
    assert shifted.errors.model_tm_s == pytest.approx(unshifted.errors.model_tm_s + true_shift)
    with pytest.raises(CrashDataError, match="contact_shift_s"):
        live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0, contact_shift_s=0.05)


@pytest.mark.parametrize("model", ["kelvin", "maxwell"])
def test_snapping_to_the_fit_reproduces_its_nrmse(model):
    # the trial and the fit score with the one function (crashdash.models.fit.score_model): a trial at the fitted
    # (ζ, f, contact shift) must show the fit's own NRMSE, not a near value
    if model == "kelvin":
        truth = _kelvin(0.2, 5.0)
    else:
        k, c = maxwell_parameters(zeta=0.3, f_hz=3.0, mass_kg=MASS_KG)
        truth = lambda t: maxwell_response(t, v0_mps=V0_MPS, k_n_per_m=k, c_ns_per_m=c, mass_kg=MASS_KG)  # noqa: E731
    rng = np.random.default_rng(3)
    fs_hz = 10_000.0
    t = np.arange(-0.02, 0.4, 1.0 / fs_hz)
    accel = np.where(t >= 0, truth(np.clip(t, 0.0, None)).accel_mps2, 0.0) + 2.0 * rng.standard_normal(t.size)
    signal = Signal(name="model", time_s=t, accel_mps2=accel, sample_rate_hz=fs_hz, unit_in_file="m/s^2")
    pulse = process_pulse(signal, v0_mps=V0_MPS, mass_kg=MASS_KG, settings=PulseSettings(cfc=60))
    metrics = pulse_metrics(pulse)
    fit = (fit_kelvin if model == "kelvin" else fit_maxwell)(pulse)
    trial_fn = live.kelvin_trial if model == "kelvin" else live.maxwell_trial
    trial = trial_fn(pulse, metrics, zeta=fit.zeta, f_hz=fit.f_hz, contact_shift_s=fit.contact_shift_s)
    assert trial.errors.nrmse_accel == pytest.approx(fit.nrmse, rel=1e-12)
