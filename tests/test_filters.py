"""SAE J211-1 CFC filter: coefficients, gain on sinusoids, the J211 corridor, refusal, properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import butter, lfilter, lfilter_zi

from crashdash.errors import CrashDataError
from crashdash.filters import CFC_CLASSES, cfc_coefficients, cfc_filter, cfc_frequency_response, j211_pass

# SAE J211-1 nominal -3 dB frequencies of the classes [Hz] (SAE J211-1 table 1).
NOMINAL_3DB_HZ = {60: 100.0, 180: 300.0, 600: 1000.0, 1000: 1650.0}


def _db(gain):
    return 20.0 * np.log10(gain)


def _measured_gain(f_hz: float, fs_hz: float, cfc: int) -> float:
    """Amplitude ratio of a sinusoid through cfc_filter, by a least-squares sine/cosine fit in the middle."""
    n_cycles = max(40, int(math.ceil(0.2 * f_hz)))
    n = int(round(n_cycles / f_hz * fs_hz))
    t = np.arange(n) / fs_hz
    x = np.sin(2 * np.pi * f_hz * t + 0.3)
    y = cfc_filter(x, fs_hz=fs_hz, cfc=cfc)
    mid = slice(n // 4, 3 * n // 4)
    basis = np.column_stack((np.sin(2 * np.pi * f_hz * t[mid]), np.cos(2 * np.pi * f_hz * t[mid])))
    coef, *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
    return float(np.hypot(*coef))


@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("fs_hz", [10_000.0, 20_000.0, 50_000.0])
def test_coefficients_equal_an_independent_bilinear_butterworth(cfc, fs_hz):
    # J211's equations are the bilinear transform of a 2-pole Butterworth pre-warped at 2.0775*CFC, which is what
    # scipy.signal.butter designs for a digital cut-off of 2.0775*CFC (independent implementation).
    if fs_hz < 9.9 * cfc:
        pytest.skip("class not allowed at this rate")
    b, a = cfc_coefficients(fs_hz=fs_hz, cfc=cfc)
    b_ref, a_ref = butter(2, 2.0775 * cfc, fs=fs_hz)
    np.testing.assert_allclose(b, b_ref, rtol=1e-10)
    np.testing.assert_allclose(a, a_ref, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("fs_hz, cfc", [(20_000.0, 60), (10_000.0, 1000), (100_000.0, 180), (1_000.0, 60)])
@pytest.mark.parametrize("n", [1, 2, 127, 128, 129, 9000])
def test_pass_is_the_difference_equation_as_scipy_lfilter_runs_it(fs_hz, cfc, n):
    # independent implementation of the same recursion: scipy.signal.lfilter from the steady state of x[0]
    b, a = cfc_coefficients(fs_hz=fs_hz, cfc=cfc)
    x = 3.0 + 10.0 * np.random.default_rng(n).standard_normal(n)
    ref, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
    np.testing.assert_allclose(j211_pass(x, b, a), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_coefficients_by_hand_cfc60_10khz():
    # The J211-1 formulas evaluated by hand for CFC 60 at T = 1e-4 s:
    # wd = 2*pi*60*2.0775 = 783.17 rad/s, wa = tan(wd*T/2) = tan(0.0391586) = 0.0391786, wa^2 = 0.00153496,
    # D = 1 + 0.0554071 + 0.0015350 = 1.0569421, a0 = wa^2 / D = 0.0014523
    wa = math.tan(2 * math.pi * 60 * 2.0775 * 1e-4 / 2)
    d = 1 + math.sqrt(2) * wa + wa**2
    b, a = cfc_coefficients(fs_hz=10_000.0, cfc=60)
    assert b[0] == pytest.approx(wa**2 / d, rel=1e-12)
    assert a[1] == pytest.approx(2 * (wa**2 - 1) / d, rel=1e-12)  # a = [1, -b1, -b2]
    assert a[2] == pytest.approx(-(-1 + math.sqrt(2) * wa - wa**2) / d, rel=1e-12)
    assert b[0] == pytest.approx(0.0014523, rel=1e-4)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("fs", [10_000.0, 20_000.0])
def test_gain_on_sinusoids_matches_the_analytic_response(cfc, fs):
    for ratio in (0.1, 0.5, 1.0, 1.65, 2.0775, 3.0):
        f = ratio * cfc
        measured = _measured_gain(f, fs, cfc)
        analytic = float(cfc_frequency_response(f, fs_hz=fs, cfc=cfc))
        assert measured == pytest.approx(analytic, rel=2e-3, abs=1e-4), (cfc, f)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_gain_inside_the_j211_corridor(cfc):
    # SAE J211-1 corridor: flat band (0.1 Hz ... CFC) within +0.5/-1 dB; at F_H (the nominal -3 dB frequency)
    # within +0.5/-4 dB.
    fs = 20_000.0
    for f in (0.1 * cfc, 0.5 * cfc, float(cfc)):
        g = _db(_measured_gain(f, fs, cfc))
        assert -1.0 <= g <= 0.5, (cfc, f, g)
    g_h = _db(_measured_gain(NOMINAL_3DB_HZ[cfc], fs, cfc))
    assert -4.0 <= g_h <= 0.5
    assert g_h == pytest.approx(-3.0, abs=0.5)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_two_passes_give_minus_6db_at_the_design_frequency(cfc):
    # Each pass is -3.01 dB at its pre-warped design frequency 2.0775*CFC, so the forward-backward filter is -6.02 dB.
    g = cfc_frequency_response(2.0775 * cfc, fs_hz=20_000.0, cfc=cfc)
    assert _db(g) == pytest.approx(20 * math.log10(0.5), abs=1e-6)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_minus_3db_point_is_at_the_nominal_class_frequency(cfc):
    f = np.linspace(0.5 * cfc, 3.0 * cfc, 20001)
    g = cfc_frequency_response(f, fs_hz=50_000.0, cfc=cfc)
    f3 = f[np.argmin(np.abs(g - 1 / math.sqrt(2)))]
    assert f3 == pytest.approx(NOMINAL_3DB_HZ[cfc], rel=0.03)


def test_not_designed_as_butter_at_165_cfc():
    # The common public mistake (butter(2, 1.65*CFC) run twice) is -6 dB at 1.65*CFC; J211 is about -3 dB there.
    g = _db(cfc_frequency_response(165.0 * 0.6, fs_hz=20_000.0, cfc=60))
    assert g > -3.5


def test_zero_phase_keeps_a_symmetric_pulse_in_place():
    fs = 10_000.0
    t = np.arange(2000) / fs
    x = np.exp(-0.5 * ((t - 0.1) / 0.005) ** 2)
    y = cfc_filter(x, fs_hz=fs, cfc=60)
    assert np.argmax(y) == np.argmax(x)
    np.testing.assert_allclose(y[999:0:-1], y[1001:2000], atol=1e-9)  # mirror image about t = 0.1 s


def test_linear_ramp_passes_unchanged_thanks_to_odd_extension():
    # A phaseless filter with unit DC gain passes a straight line unchanged; the point-reflected ends keep it straight.
    fs = 20_000.0
    t = np.arange(4000) / fs
    x = 3.0 + 250.0 * t
    y = cfc_filter(x, fs_hz=fs, cfc=60)
    # with J211's 10 ms the start-up transient of the passes has decayed to < 1e-4 of the span at CFC 60 ...
    np.testing.assert_allclose(y, x, rtol=0, atol=1e-4 * np.ptp(x))
    # ... and with a longer extension it is gone
    y_long = cfc_filter(x, fs_hz=fs, cfc=60, extend_s=0.05)
    np.testing.assert_allclose(y_long, x, rtol=0, atol=1e-8 * np.ptp(x))


def test_refuses_a_class_too_close_to_nyquist():
    with pytest.raises(CrashDataError, match="sample rate"):
        cfc_filter(np.zeros(100), fs_hz=5_000.0, cfc=1000)
    with pytest.raises(CrashDataError, match="CFC 600"):
        cfc_filter(np.zeros(100), fs_hz=9_000.0, cfc=1000)
    cfc_filter(np.zeros(100), fs_hz=9_900.0, cfc=1000)  # 6 x 1650 Hz is allowed


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((10, 2)), np.array([1.0, np.nan] * 10), ["a", "b"] * 5])
def test_refuses_unusable_input(bad):
    with pytest.raises(CrashDataError):
        cfc_filter(bad, fs_hz=10_000.0, cfc=60)


@pytest.mark.parametrize("kwargs", [dict(fs_hz=0.0, cfc=60), dict(fs_hz=10_000.0, cfc=-60), dict(fs_hz=1e4, cfc=None)])
def test_refuses_bad_rate_or_class(kwargs):
    with pytest.raises(CrashDataError):
        cfc_filter(np.zeros(50), **kwargs)


def test_extension_length_is_honoured():
    with pytest.raises(CrashDataError):
        cfc_filter(np.zeros(50), fs_hz=10_000.0, cfc=60, extend_s=-0.01)
    x = np.random.default_rng(0).standard_normal(500)
    assert cfc_filter(x, fs_hz=10_000.0, cfc=60, extend_s=0.0).shape == x.shape


_classes = st.sampled_from(CFC_CLASSES)
_signals = st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=8, max_size=300)


@settings(max_examples=40, deadline=None)
@given(value=st.floats(-1e4, 1e4, allow_nan=False), n=st.integers(8, 500), cfc=_classes)
def test_property_dc_gain_is_one(value, n, cfc):
    y = cfc_filter(np.full(n, value), fs_hz=20_000.0, cfc=cfc)
    np.testing.assert_allclose(y, value, rtol=1e-9, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(x=_signals, alpha=st.floats(-10, 10), beta=st.floats(-10, 10), cfc=_classes)
def test_property_linear_and_length_preserving(x, alpha, beta, cfc):
    x = np.asarray(x)
    y = np.roll(x, 3) * 0.5
    fx = cfc_filter(x, fs_hz=20_000.0, cfc=cfc)
    fy = cfc_filter(y, fs_hz=20_000.0, cfc=cfc)
    fxy = cfc_filter(alpha * x + beta * y, fs_hz=20_000.0, cfc=cfc)
    assert fx.shape == x.shape
    scale = 1.0 + np.abs(alpha * x).max() + np.abs(beta * y).max()
    np.testing.assert_allclose(fxy, alpha * fx + beta * fy, rtol=0, atol=1e-9 * scale)


@settings(max_examples=80, deadline=None)
@given(
    x=st.one_of(
        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=40),
        st.lists(st.integers(-10**6, 10**6), max_size=40),
        st.just([]),
        st.just([[1.0, 2.0]] * 9),
    ),
    fs=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10**6)),
    cfc=st.one_of(st.sampled_from(CFC_CLASSES), st.floats(allow_nan=True), st.integers(-5, 5000)),
    extend=st.floats(allow_nan=True, allow_infinity=True),
)
def test_property_odd_input_raises_only_crashdataerror(x, fs, cfc, extend):
    try:
        y = cfc_filter(x, fs_hz=fs, cfc=cfc, extend_s=extend)
    except CrashDataError:
        return
    assert y.shape == np.asarray(x, dtype=float).shape
