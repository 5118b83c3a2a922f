"""crashdash.live.trial_payload: the JSON-able trial the app's live chart draws (curves, parameters, errors)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from crashdash import live
from crashdash.errors import CrashDataError
from crashdash.units import G_MPS2

MASS_KG, V0_MPS = 873.0, 11.0  # the bank's pole pulses (tests/conftest.py): m = 873 kg, v0 = 11 m/s


def _kelvin_closed_form(t: np.ndarray, zeta: float, f_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Crush and acceleration of m ẍ + c ẋ + k x = 0, x(0) = 0, ẋ(0) = v0, 0 < ζ < 1, written out here from the
    textbook solution x = v0 e^(−ζωt) sin(ω_d t)/ω_d (Pawlus et al., eqs. 2–4), ẍ = −2ζω ẋ − ω² x."""
    w = 2.0 * math.pi * f_hz
    wd = w * math.sqrt(1.0 - zeta**2)
    e = np.exp(-zeta * w * t)
    x = V0_MPS * e * np.sin(wd * t) / wd
    v = V0_MPS * e * (np.cos(wd * t) - zeta * w / wd * np.sin(wd * t))
    return x, -2.0 * zeta * w * v - w**2 * x


def test_kelvin_payload_curves_and_parameters_follow_the_closed_form(kelvin_pole_11mps_pulse):
    pulse, metrics = kelvin_pole_11mps_pulse
    zeta, f_hz = 0.25, 4.5
    payload = live.trial_payload(live.kelvin_trial(pulse, metrics, zeta=zeta, f_hz=f_hz), max_points=300)
    json.dumps(payload, allow_nan=False)  # JSON-able, no NaN or infinity
    # k = 4π²f²m, c = 4πfζm (Pawlus et al., eqs. 29-30)
    assert payload["k_n_per_m"] == pytest.approx(4 * math.pi**2 * f_hz**2 * MASS_KG, rel=1e-12)
    assert payload["c_ns_per_m"] == pytest.approx(4 * math.pi * f_hz * zeta * MASS_KG, rel=1e-12)
    # t_m = arccos(ζ) / (ω √(1−ζ²)) (ẋ = 0; eq. 27's arctan form), t_f = 2 t_m (eq. 8)
    w = 2 * math.pi * f_hz
    tm = math.acos(zeta) / (w * math.sqrt(1 - zeta**2))
    assert payload["errors"]["model_tm_s"] == pytest.approx(tm, rel=1e-9)
    assert payload["separation_time_s"] == pytest.approx(2 * tm, rel=1e-9)
    accel, velocity, crush = payload["curves"]
    assert [c["quantity"] for c in payload["curves"]] == ["accel_g", "velocity_mps", "crush_m"]
    for curve in payload["curves"]:
        assert len(curve["x"]) == len(curve["y"]) <= 300
        assert curve["x"] == sorted(curve["x"])
    for curve, scale, tol in ((crush, 1.0, 1e-6), (accel, 1.0 / G_MPS2, 1e-4)):
        t = np.array(curve["x"])
        during = (t >= 0) & (t <= 2 * tm)
        x, a = _kelvin_closed_form(t[during], zeta, f_hz)
        expected = x if curve is crush else a * scale
        np.testing.assert_allclose(np.array(curve["y"])[during], expected, atol=tol)  # rounding: PAYLOAD_DIGITS
    # the crush peak survives the decimation: C = x(t_m)
    peak = _kelvin_closed_form(np.array([tm]), zeta, f_hz)[0][0]
    assert max(crush["y"]) == pytest.approx(peak, abs=2e-4)


def test_payload_errors_are_the_trials_and_infinite_figures_are_null(maxwell_pole_11mps):
    pulse, metrics = maxwell_pole_11mps.processed()
    trial = live.maxwell_trial(pulse, metrics, zeta=1.5, f_hz=3.0)  # beyond the transition: the crush never peaks
    assert math.isinf(trial.errors.model_tm_s)
    payload = live.trial_payload(trial, max_points=200)
    json.dumps(payload, allow_nan=False)
    e = payload["errors"]
    assert e["model_tm_s"] is None and e["tm_error"] is None and payload["separation_time_s"] is None
    assert e["nrmse_accel"] == trial.errors.nrmse_accel and e["crush_error"] == trial.errors.crush_error
    assert payload["model"] == "maxwell" and payload["zeta"] == 1.5


def test_payload_refuses_too_few_points(kelvin_pole_11mps_pulse):
    pulse, metrics = kelvin_pole_11mps_pulse
    with pytest.raises(CrashDataError, match="max_points"):
        live.trial_payload(live.kelvin_trial(pulse, metrics, zeta=0.2, f_hz=5.0), max_points=3)
