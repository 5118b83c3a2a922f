"""Maxwell model: closed forms against a numerical solution of the zero-mass EOM, transition damping, inversion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from crashdash.errors import CrashDataError
from crashdash.models.maxwell import (
    MAXWELL_TC_OVER_TM_MAX,
    maxwell_centroid_ratio,
    maxwell_damping_ratio,
    maxwell_method1,
    maxwell_parameters,
    maxwell_properties,
    maxwell_response,
    maxwell_restitution,
    maxwell_separation_time,
    maxwell_tau_m,
    maxwell_transition_damping,
)

M, V0, K = 873.0, 11.0, 4.0e5


def c_for_zeta(zeta: float, k: float = K, m: float = M) -> float:
    # zeta = k / (2 c omega)  ->  c = k / (2 zeta omega)
    return k / (2.0 * zeta * math.sqrt(k / m))


def ode_maxwell(k, c, m, v0, t_end):
    """Series spring-damper by the zero-mass method as a first-order system in (x, v, f):
    m v' = -f, f = k x_s = c (v - x_s')  ->  f' = k (v - f/c). Events: v = 0 (max crush), f = 0 (separation)."""

    def rhs(t, y):
        x, v, f = y
        return [v, -f / m, k * (v - f / c)]

    def vzero(t, y):
        return y[1]

    def fzero(t, y):
        return y[2]

    vzero.direction = -1
    fzero.direction = -1
    return solve_ivp(rhs, (0.0, t_end), [0.0, v0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                     dense_output=True, events=(vzero, fzero))


@pytest.mark.parametrize("zeta", [0.05, 0.4, 0.9, 1.0, 1.6, 5.0])
def test_closed_form_matches_ode_all_regimes(zeta):
    c = c_for_zeta(zeta)
    props = maxwell_properties(v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)
    t_end = props.separation_time_s if math.isfinite(props.separation_time_s) else 0.5
    t = np.linspace(0.0, t_end, 500)
    sol = ode_maxwell(K, c, M, V0, t_end)
    x_num, v_num, f_num = sol.sol(t)
    r = maxwell_response(t, v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)
    for model, ref in ((r.crush_m, x_num), (r.velocity_mps, v_num), (r.accel_mps2, -f_num / M)):
        assert np.max(np.abs(model - ref)) < 1e-6 * np.max(np.abs(ref))


@pytest.mark.parametrize("zeta", [0.02, 0.3, 0.7, 0.95])
def test_tm_crush_separation_cor_match_ode_events(zeta):
    c = c_for_zeta(zeta)
    p = maxwell_properties(v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)
    sol = ode_maxwell(K, c, M, V0, 2.0 * p.separation_time_s)
    assert p.time_of_max_crush_s == pytest.approx(sol.t_events[0][0], rel=1e-7)
    assert p.max_crush_m == pytest.approx(sol.y_events[0][0][0], rel=1e-7)
    assert p.separation_time_s == pytest.approx(sol.t_events[1][0], rel=1e-7)
    assert p.restitution == pytest.approx(-sol.y_events[1][0][1] / V0, rel=1e-6)
    assert p.tc_over_tm == pytest.approx(sol.y_events[0][0][0] / V0 / sol.t_events[0][0], rel=1e-7)


def test_tm_formula_paper_section_3():
    # Pawlus et al. section 3 (eq. 14 solved for zeta < 1): omega sqrt(1-zeta^2) t_m = pi - arctan(sqrt(1-zeta^2)/zeta)
    for z in (0.1, 0.5, 0.9):
        r = math.sqrt(1 - z * z)
        assert maxwell_tau_m(z) == pytest.approx((math.pi - math.atan(r / z)) / r, rel=1e-12)
    assert maxwell_tau_m(0.0) == pytest.approx(math.pi / 2)
    assert maxwell_tau_m(1.0) == math.inf


def test_transition_damping_and_asymptote():
    # Pawlus et al. section 3: transition damping c = sqrt(k m)/2 gives zeta = 1, t_m -> infinity, crush -> m v0 / c
    c_t = maxwell_transition_damping(k_n_per_m=K, mass_kg=M)
    assert c_t == pytest.approx(math.sqrt(K * M) / 2)
    assert maxwell_damping_ratio(k_n_per_m=K, c_ns_per_m=c_t, mass_kg=M) == pytest.approx(1.0)
    assert maxwell_tau_m(1.0 - 1e-6) > 1e3
    for c in (c_t, 0.5 * c_t):  # zeta = 1 and zeta = 2: no maximum, creeps to the asymptote, never separates
        p = maxwell_properties(v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)
        assert p.time_of_max_crush_s == math.inf and p.separation_time_s == math.inf
        assert p.crush_asymptote_m == pytest.approx(M * V0 / c)
        sol = ode_maxwell(K, c, M, V0, 20.0)
        assert sol.y[0][-1] == pytest.approx(M * V0 / c, rel=1e-6)
        r = maxwell_response(np.linspace(0, 5, 2000), v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)
        assert np.all(np.diff(r.crush_m) >= -1e-12) and np.all(r.crush_m < M * V0 / c + 1e-12)


def test_ratio_decreasing_to_zero_and_bounded_by_2_over_pi():
    z = np.linspace(0.0, 0.99999, 100001)
    r = maxwell_centroid_ratio(z)
    assert r[0] == pytest.approx(2 / math.pi)
    assert np.all(np.diff(r) < 0)
    assert r[-1] < 0.01
    assert maxwell_centroid_ratio(1.5) == 0.0


@settings(max_examples=30, deadline=None)
@given(st.floats(0.01, 0.98), st.floats(0.5, 20.0), st.floats(100.0, 3000.0))
def test_method1_round_trip_from_ode(zeta, f_hz, mass):
    k = mass * (2 * math.pi * f_hz) ** 2
    c = c_for_zeta(zeta, k, mass)
    p_t = maxwell_tau_m(zeta) / (2 * math.pi * f_hz)
    sol = ode_maxwell(k, c, mass, V0, 3 * p_t)
    tm, crush = sol.t_events[0][0], sol.y_events[0][0][0]
    r = maxwell_method1(v0_mps=V0, tm_s=tm, crush_m=crush, mass_kg=mass)
    assert r.feasible
    assert r.zeta == pytest.approx(zeta, rel=1e-5)
    assert r.k_n_per_m == pytest.approx(k, rel=1e-5)
    assert r.c_ns_per_m == pytest.approx(c, rel=1e-5)


def test_method1_fiesta_infeasible():
    # The Maxwell model cannot reach t_c/t_m above 2/pi either (docs/theory/models.md); the Fiesta ratio of Pawlus
    # et al. section 6.3 is 0.694
    r = maxwell_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0)
    assert r.feasible is False and r.zeta == 0.0 and r.c_ns_per_m == math.inf
    assert r.ratio > MAXWELL_TC_OVER_TM_MAX
    assert "back-loaded" in r.message


def test_restitution():
    assert maxwell_restitution(0.0) == 1.0
    assert maxwell_restitution(0.5) == pytest.approx(math.exp(-0.5 * math.pi / math.sqrt(0.75)))
    assert maxwell_restitution(1.0) == 0.0


def test_pure_spring_limit_equals_undamped_kelvin():
    # c -> inf: a spring alone; x = v0/omega sin(omega t)
    t = np.linspace(0, 0.1, 50)
    r = maxwell_response(t, v0_mps=V0, k_n_per_m=K, c_ns_per_m=math.inf, mass_kg=M)
    w = math.sqrt(K / M)
    assert np.allclose(r.crush_m, V0 / w * np.sin(w * t), rtol=0, atol=1e-12)


@pytest.mark.parametrize("c", [0.0, -5.0, float("nan")])
def test_bad_damping(c):
    with pytest.raises(CrashDataError):
        maxwell_response([0.0], v0_mps=V0, k_n_per_m=K, c_ns_per_m=c, mass_kg=M)


def test_maxwell_parameters_round_trip_and_transition():
    # k = m ω², ω = 2πf; ζ = k/(2cω) -> c = k/(2ζω) (paper section 3), written out here
    omega = 2 * math.pi * 4.0
    k, c = maxwell_parameters(zeta=0.3, f_hz=4.0, mass_kg=M)
    assert k == pytest.approx(M * omega**2)
    assert c == pytest.approx(M * omega**2 / (2 * 0.3 * omega))
    assert maxwell_damping_ratio(k_n_per_m=k, c_ns_per_m=c, mass_kg=M) == pytest.approx(0.3)
    k1, c1 = maxwell_parameters(zeta=1.0, f_hz=4.0, mass_kg=M)
    # ζ = 1 is the transition damping c = √(km)/2 (paper section 3)
    assert c1 == pytest.approx(math.sqrt(k1 * M) / 2)
    assert maxwell_parameters(zeta=0.0, f_hz=4.0, mass_kg=M)[1] == math.inf
    with pytest.raises(CrashDataError, match="zeta"):
        maxwell_parameters(zeta=-0.1, f_hz=4.0, mass_kg=M)
    with pytest.raises(CrashDataError, match="f_hz"):
        maxwell_parameters(zeta=0.1, f_hz=0.0, mass_kg=M)


@pytest.mark.parametrize("zeta", [-1.0, float("nan"), float("inf")])
def test_separation_time_refuses_a_bad_damping_ratio(zeta):
    # a negative ζ used to divide by zero and a NaN returned inf: bad input must raise CrashDataError naming zeta
    with pytest.raises(CrashDataError, match="zeta"):
        maxwell_separation_time(zeta=zeta, omega_rad_s=10.0)

