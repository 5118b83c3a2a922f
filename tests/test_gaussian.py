"""The paper's Gaussian-sum approximation of a pulse."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.gaussian import fit_gaussian_sum, gaussian_sum

G = 9.80665


def test_gaussian_sum_values():
    # one Gaussian: A at the centre, A e^{-1/2} one sigma away
    t = np.array([0.05, 0.06, 0.04])
    y = gaussian_sum(t, amplitudes_mps2=[-100.0], centers_s=[0.05], widths_s=[0.01])
    np.testing.assert_allclose(y, [-100.0, -100.0 * np.exp(-0.5), -100.0 * np.exp(-0.5)])


@pytest.mark.parametrize("dt, rtol", [(5e-4, 1e-5), (5e-5, 2e-3)])
def test_fit_recovers_an_exact_two_gaussian_pulse(dt, rtol):
    # 400 samples are fitted as they are; 4,000 are block-averaged 10 at a time first (0.5 ms blocks), which widens a
    # Gaussian by about b^2 / (24 sigma^2) = 7e-5 relative for sigma = 12 ms: recovery to 2e-3 then.
    t = np.arange(0, 0.2, dt)
    amp, mu, sig = np.array([-250.0, -120.0]), np.array([0.03, 0.075]), np.array([0.012, 0.02])
    a = gaussian_sum(t, amplitudes_mps2=amp, centers_s=mu, widths_s=sig)
    fit = fit_gaussian_sum(t, a, 2)
    np.testing.assert_allclose(fit.amplitudes_mps2, amp, rtol=rtol)
    np.testing.assert_allclose(fit.centers_s, mu, rtol=rtol)
    np.testing.assert_allclose(fit.widths_s, sig, rtol=rtol)
    assert fit.rmse_mps2 < 1e3 * rtol
    np.testing.assert_allclose(fit(t), a, atol=1e4 * rtol)


def test_fit_of_a_noisy_half_sine_keeps_its_area_and_sign():
    rng = np.random.default_rng(0)
    t = np.arange(0, 0.2, 5e-5)
    a = np.where(t <= 0.1, 30 * G * np.sin(np.pi * t / 0.1), 0.0) + 0.3 * G * rng.standard_normal(t.size)
    fit = fit_gaussian_sum(t, a, 3)
    assert np.all(fit.amplitudes_mps2 >= 0)
    # area of a 30 g, 100 ms half-sine: 2/pi * 30 g * 0.1 s = 18.73 m/s
    assert np.trapezoid(fit(t), t) == pytest.approx(2 / np.pi * 30 * G * 0.1, rel=0.01)
    # the residual is about the noise (0.3 g) plus the misfit of 3 Gaussians to a half-sine
    assert fit.rmse_mps2 < 0.6 * G
    assert np.all(np.diff(fit.centers_s) >= 0)


@pytest.mark.parametrize("n", [0, 13, 2.0, True])
def test_bad_number_of_gaussians(n):
    with pytest.raises(CrashDataError, match="Gaussians"):
        fit_gaussian_sum(np.arange(100) / 100, np.ones(100), n)


def test_refuses_too_few_samples_and_all_zeros():
    with pytest.raises(CrashDataError, match="too few"):
        fit_gaussian_sum(np.arange(5) / 100, np.ones(5), 3)
    with pytest.raises(CrashDataError, match="zeros"):
        fit_gaussian_sum(np.arange(100) / 100, np.zeros(100), 2)


def test_gaussian_sum_refuses_bad_widths():
    with pytest.raises(CrashDataError):
        gaussian_sum([0.0], amplitudes_mps2=[1.0], centers_s=[0.0], widths_s=[0.0])
    with pytest.raises(CrashDataError):
        gaussian_sum([0.0], amplitudes_mps2=[1.0, 2.0], centers_s=[0.0], widths_s=[1.0])


@settings(max_examples=20, deadline=None)
@given(values=st.lists(st.floats(-1e4, 1e4), min_size=2, max_size=200), n=st.integers(1, 4))
def test_property_fit_raises_only_crashdataerror(values, n):
    a = np.asarray(values)
    t = np.arange(a.size) / 1000.0
    try:
        fit = fit_gaussian_sum(t, a, n)
    except CrashDataError:
        return
    assert fit.n == n and np.all(np.isfinite(fit(t)))
