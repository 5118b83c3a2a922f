"""Method 2: identification of the second-order element from simulated input/output (Pawlus et al. section 5.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from crashdash.errors import CrashDataError
from crashdash.models.identify import identify_second_order

# Pawlus et al. 5.2: F = 300 N, k = 100 N/m, c = 5 N s/m, m = 3 kg, zero initial conditions
F, K, C, M = 300.0, 100.0, 5.0, 3.0


def simulate(t, force):
    """m y'' + c y' + k y = F(t), y(0) = y'(0) = 0, by solve_ivp (independent of the identifier's lsim)."""
    sol = solve_ivp(lambda tt, s: [s[1], (force(tt) - C * s[1] - K * s[0]) / M], (t[0], t[-1]), [0.0, 0.0],
                    t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13, max_step=(t[1] - t[0]))
    return sol.y[0]


def test_paper_example_acceleration_input():
    # the paper's set-up: the input is F/m (an acceleration step); expected K = m/k = 0.03, T = sqrt(m/k) = 0.17321 s,
    # zeta = c/(2 m omega) = 0.14434 (paper section 5.2, Fig. 12)
    t = np.linspace(0.0, 5.0, 2001)
    y = simulate(t, lambda tt: F)
    u = np.full_like(t, F / M)
    r = identify_second_order(t, u, y, input_kind="acceleration", mass_kg=M)
    assert r.gain == pytest.approx(0.03, rel=1e-5)
    assert r.time_constant_s == pytest.approx(0.17321, abs=1e-5)
    assert r.zeta == pytest.approx(0.14434, abs=1e-5)
    assert r.k_n_per_m == pytest.approx(K, rel=1e-5)
    assert r.c_ns_per_m == pytest.approx(C, rel=1e-4)
    assert r.gain_m_per_n is None and r.success


def test_force_input_gives_k_c_m():
    # force input: K = 1/k = 0.01 m/N, and m = T^2/K = 3 kg, c = 2 zeta T / K = 5 N s/m
    t = np.linspace(0.0, 5.0, 2001)
    y = simulate(t, lambda tt: F)
    r = identify_second_order(t, np.full_like(t, F), y, input_kind="force")
    assert r.gain_m_per_n == pytest.approx(0.01, rel=1e-5)
    assert r.time_constant_s == pytest.approx(math.sqrt(M / K), rel=1e-5)
    assert r.zeta == pytest.approx(C / (2 * math.sqrt(K * M)), rel=1e-4)
    assert (r.k_n_per_m, r.mass_kg, r.c_ns_per_m) == pytest.approx((K, M, C), rel=1e-4)


def test_noisy_output_and_pulse_input():
    # a half-sine force pulse, output with 1 % (of peak) white noise: parameters within 2 %
    t = np.linspace(0.0, 4.0, 4001)
    force = lambda tt: F * math.sin(math.pi * tt / 0.5) if tt < 0.5 else 0.0  # noqa: E731
    y = simulate(t, force)
    rng = np.random.default_rng(7)
    y_noisy = y + 0.01 * np.max(np.abs(y)) * rng.standard_normal(t.size)
    u = np.array([force(tt) for tt in t])
    r = identify_second_order(t, u, y_noisy, input_kind="force")
    assert r.k_n_per_m == pytest.approx(K, rel=0.02)
    assert r.c_ns_per_m == pytest.approx(C, rel=0.05)
    assert r.mass_kg == pytest.approx(M, rel=0.02)
    assert r.nrmse == pytest.approx(0.01, rel=0.2)  # the residual is the noise


def test_bad_input():
    t = np.linspace(0, 1, 100)
    with pytest.raises(CrashDataError):
        identify_second_order(t, np.zeros(100), np.zeros(100))
    with pytest.raises(CrashDataError):
        identify_second_order(t, np.ones(99), np.ones(100))
    with pytest.raises(CrashDataError):
        identify_second_order(t, np.ones(100), np.ones(100), input_kind="velocity")
