"""Kelvin model: closed forms against numerical ODE solutions, the paper's numbers, method 1 and its feasibility."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from crashdash.errors import CrashDataError
from crashdash.models.kelvin import (
    TC_OVER_TM_MAX,
    kelvin_centroid_ratio,
    kelvin_design_chart,
    kelvin_f_tm,
    kelvin_method1,
    kelvin_parameters,
    kelvin_properties,
    kelvin_response,
    kelvin_restitution,
    kelvin_separation_time,
    kelvin_tau_m,
    kelvin_timing_chart,
    kelvin_zeta_from_ratio,
    kelvin_zeta_omega,
)

M, V0 = 873.0, 11.0


def ode_kelvin(k: float, c: float, m: float, v0: float, t_end: float):
    """Numerical m ẍ + c ẋ + k x = 0 (no separation logic), dense output; plus events ẋ = 0 and ẍ = 0."""

    def rhs(t, y):
        return [y[1], -(k * y[0] + c * y[1]) / m]

    def vzero(t, y):
        return y[1]

    def azero(t, y):
        return k * y[0] + c * y[1]

    vzero.direction = -1
    azero.direction = -1
    return solve_ivp(rhs, (0.0, t_end), [0.0, v0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True,
                     events=(vzero, azero))


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.3, 0.9, 1.0, 1.7, 6.0])
def test_closed_form_matches_ode_all_regimes(zeta):
    k, c = kelvin_parameters(zeta=zeta, f_hz=2.2, mass_kg=M)
    t_f = kelvin_separation_time(zeta=zeta, omega_rad_s=math.sqrt(k / M))
    t = np.linspace(0.0, t_f, 400)
    sol = ode_kelvin(k, c, M, V0, t_f)
    x_num, v_num = sol.sol(t)
    a_num = -(k * x_num + c * v_num) / M
    resp = kelvin_response(t, v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M)
    for model, ref in ((resp.crush_m, x_num), (resp.velocity_mps, v_num), (resp.accel_mps2, a_num)):
        assert np.max(np.abs(model - ref)) < 1e-6 * np.max(np.abs(ref))


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.4, 0.999, 1.0, 1.001, 2.5, 40.0])
def test_tm_tf_crush_cor_match_ode_events(zeta):
    k, c = kelvin_parameters(zeta=zeta, f_hz=1.0, mass_kg=M)
    props = kelvin_properties(v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M)
    sol = ode_kelvin(k, c, M, V0, 3.0 * props.separation_time_s)
    t_m_num = sol.t_events[0][0]
    t_f_num = sol.t_events[1][0]
    x_m_num = sol.y_events[0][0][0]
    v_f_num = sol.y_events[1][0][1]
    assert props.time_of_max_crush_s == pytest.approx(t_m_num, rel=1e-7)
    assert props.separation_time_s == pytest.approx(t_f_num, rel=1e-7)
    assert props.max_crush_m == pytest.approx(x_m_num, rel=1e-7)
    assert props.restitution == pytest.approx(-v_f_num / V0, rel=1e-6, abs=1e-12)
    assert props.tc_over_tm == pytest.approx(x_m_num / V0 / t_m_num, rel=1e-7)


def test_cor_special_cases_paper_section_2_2():
    # Pawlus et al. section 2.2: zeta = 0 -> COR = 1; zeta = 1 -> 0.135; zeta -> infinity -> 0
    assert kelvin_restitution(0.0) == pytest.approx(1.0)
    assert kelvin_restitution(1.0) == pytest.approx(0.135, abs=5e-4)
    assert kelvin_restitution(1e6) < 1e-3
    # continuity through critical damping
    assert kelvin_restitution(1.0 - 1e-9) == pytest.approx(kelvin_restitution(1.0 + 1e-9), rel=1e-6)


def test_cor_eq7_underdamped():
    # eq. 7 written out independently: exp(-zeta/sqrt(1-zeta^2) * arccos(2 zeta^2 - 1))
    for z in (0.1, 0.3, 0.7):
        expected = math.exp(-z / math.sqrt(1 - z * z) * math.acos(2 * z * z - 1))
        assert kelvin_restitution(z) == pytest.approx(expected, rel=1e-12)


def test_tf_is_twice_tm_for_zeta_zero_paper_section_2_3():
    # Pawlus et al. section 2.3: zeta = 0 -> t_f = 1/(2f) = 2 t_m
    omega = 2 * math.pi * 2.0
    assert kelvin_separation_time(zeta=0.0, omega_rad_s=omega) == pytest.approx(1 / (2 * 2.0))
    assert kelvin_tau_m(0.0) == pytest.approx(math.pi / 2)


def test_ratio_endpoints_2_over_pi_and_1_over_e():
    # Pawlus et al. eq. 27 at its ends: tau_m -> pi/2, tau_c -> 1 as zeta -> 0 (2/pi); tau_m -> 1, tau_c -> 1/e at 1
    assert kelvin_centroid_ratio(0.0) == pytest.approx(2 / math.pi)
    assert kelvin_centroid_ratio(1.0) == pytest.approx(math.exp(-1))
    assert kelvin_centroid_ratio(1.0 - 1e-7) == pytest.approx(math.exp(-1), rel=1e-6)


def test_eq27_written_out():
    # eq. 27: sqrt(1-z^2)/atan(sqrt(1-z^2)/z) * exp(-z/sqrt(1-z^2) atan(sqrt(1-z^2)/z))
    for z in (0.05, 0.2, 0.5, 0.8):
        r = math.sqrt(1 - z * z)
        at = math.atan(r / z)
        assert kelvin_centroid_ratio(z) == pytest.approx(r / at * math.exp(-z / r * at), rel=1e-12)
        assert kelvin_f_tm(z) == pytest.approx(at / (2 * math.pi * r), rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 50.0), st.floats(1e-4, 5.0))
def test_ratio_strictly_decreasing(z, dz):
    assert kelvin_centroid_ratio(z + dz) < kelvin_centroid_ratio(z)


def test_paper_fiesta_ft_m_and_f():
    # Pawlus et al. section 6.3 (eq. 28, Fig. 11): zeta = 0.05 -> f t_m = 0.2423 -> f = 2.2 Hz at t_m = 0.11 s
    assert kelvin_f_tm(0.05) == pytest.approx(0.2423, abs=5e-5)
    assert kelvin_f_tm(0.05) / 0.11 == pytest.approx(2.2, abs=0.005)


def test_paper_fiesta_rounded_f_k_c():
    # Pawlus et al. 6.3: f = 2.2 Hz, zeta = 0.05, m = 873 kg -> k = 166,809 N/m, c = 1,207 N s/m
    k, c = kelvin_parameters(zeta=0.05, f_hz=2.2, mass_kg=873.0)
    assert k == pytest.approx(166809, abs=1)
    assert c == pytest.approx(1207, abs=0.5)
    # ... and that model gives t_m = 0.110 s, C = 0.737 m (paper: 0.74 m, "about 12 % less" than 0.84 m)
    props = kelvin_properties(v0_mps=11.0, k_n_per_m=k, c_ns_per_m=c, mass_kg=873.0)
    assert props.time_of_max_crush_s == pytest.approx(0.110, abs=5e-4)
    assert props.max_crush_m == pytest.approx(0.737, abs=5e-4)


def test_method1_fiesta_is_infeasible_and_explains():
    # Pawlus et al. section 6.3 data: t_c/t_m = (0.84/11)/0.11 = 0.694 > 2/pi -> no Kelvin solution (the paper's
    # erratum, docs/theory/models.md)
    r = kelvin_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0)
    assert r.ratio == pytest.approx(0.694, abs=5e-4)
    assert r.feasible is False
    assert r.nearest_feasible
    assert r.zeta == 0.0
    assert "back-loaded" in r.message and "inconsistent" in r.message
    # nearest feasible: undamped spring with t_m = pi/(2 omega) -> f = 1/(4 t_m)
    assert r.f_hz == pytest.approx(1 / (4 * 0.11))
    assert r.model_crush_m == pytest.approx(11.0 / (2 * math.pi / (4 * 0.11)))
    assert r.to_dict()["feasible"] is False


def test_method1_fiesta_with_paper_chart_reading():
    # Pawlus et al. 6.3 with the unrounded f: zeta = 0.05 -> f t_m = 0.2423 -> f = 2.2031 Hz
    r = kelvin_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0, zeta=0.05)
    assert r.zeta_source == "forced" and r.feasible is False
    assert r.f_hz == pytest.approx(0.2423 / 0.11, rel=2e-4)
    f = 0.24234205 / 0.11  # eq. 28 evaluated by hand: atan(sqrt(1-.0025)/.05)/(2 pi sqrt(1-.0025))
    assert r.k_n_per_m == pytest.approx(4 * math.pi**2 * f**2 * 873, rel=1e-6)  # ≈ 167,281 (paper rounds f: 166,809)
    assert r.c_ns_per_m == pytest.approx(4 * math.pi * f * 0.05 * 873, rel=1e-6)  # ≈ 1,208 (paper: 1,207)
    # paper: model C = 0.74 m, about 12 % less than 0.84 m, at the same t_m
    assert r.model_crush_m == pytest.approx(0.737, abs=1e-3)
    assert r.crush_error == pytest.approx(-0.12, abs=0.005)
    assert r.model_tm_s == pytest.approx(0.11)


@pytest.mark.parametrize("zeta_true", [0.02, 0.25, 0.6, 0.95, 1.5, 4.0])
def test_method1_recovers_k_c_from_ode_measurements(zeta_true):
    k, c = kelvin_parameters(zeta=zeta_true, f_hz=3.1, mass_kg=M)
    sol = ode_kelvin(k, c, M, V0, 5.0)
    tm, crush = sol.t_events[0][0], sol.y_events[0][0][0]
    r = kelvin_method1(v0_mps=V0, tm_s=tm, crush_m=crush, mass_kg=M)
    assert r.feasible and r.zeta_source == "solved"
    assert r.zeta == pytest.approx(zeta_true, rel=1e-6)
    assert r.k_n_per_m == pytest.approx(k, rel=1e-6)
    assert r.c_ns_per_m == pytest.approx(c, rel=1e-6)
    assert r.crush_error == pytest.approx(0.0, abs=1e-9)
    assert r.regime == ("overdamped" if zeta_true > 1 else "underdamped")


def test_zeta_from_ratio_square_wave():
    # a square wave has t_c/t_m = 0.5 (constant A: t_m = v0/A, C = v0²/(2A), t_c = C/v0 = t_m/2); compare with an independent brentq on eq. 27
    def eq27(z):
        r = math.sqrt(1 - z * z)
        at = math.atan(r / z)
        return r / at * math.exp(-z / r * at) - 0.5

    assert kelvin_zeta_from_ratio(0.5) == pytest.approx(brentq(eq27, 1e-6, 1 - 1e-9, xtol=1e-14), abs=1e-10)
    with pytest.raises(CrashDataError):
        kelvin_zeta_from_ratio(0.7)
    assert kelvin_zeta_from_ratio(TC_OVER_TM_MAX) == 0.0


@pytest.mark.parametrize("kw", [dict(mass_kg=-1.0), dict(tm_s=0.0), dict(crush_m=float("nan")), dict(v0_mps=0.0)])
def test_method1_bad_input(kw):
    args = dict(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0) | kw
    with pytest.raises(CrashDataError):
        kelvin_method1(**args)
    with pytest.raises(CrashDataError):
        kelvin_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0, zeta=-0.1)


def test_zeta_omega_round_trip_with_parameters():
    zeta, omega, f = kelvin_zeta_omega(k_n_per_m=166809.0, c_ns_per_m=1207.0, mass_kg=873.0)
    assert omega == pytest.approx(math.sqrt(166809.0 / 873.0))
    assert zeta == pytest.approx(1207.0 / (2 * 873.0 * omega))
    assert f == pytest.approx(2.2, abs=1e-4)
    k, c = kelvin_parameters(zeta=zeta, f_hz=f, mass_kg=873.0)
    assert (k, c) == pytest.approx((166809.0, 1207.0))


def test_design_chart_arrays():
    ch = kelvin_design_chart(np.linspace(0.0, 1.0, 11))
    assert ch.zeta.shape == ch.tc_over_tm.shape == ch.f_tm.shape == ch.cor.shape == (11,)
    assert ch.tc_over_tm[0] == pytest.approx(2 / math.pi) and ch.tc_over_tm[-1] == pytest.approx(math.exp(-1))
    assert ch.f_tm[0] == pytest.approx(0.25) and ch.f_tm[-1] == pytest.approx(1 / (2 * math.pi))
    assert ch.cor[0] == pytest.approx(1.0) and ch.cor[-1] == pytest.approx(math.exp(-2))
    assert np.all(np.diff(ch.tc_over_tm) < 0)
    assert kelvin_design_chart().zeta.size == 201


def test_timing_chart_marks_tm_tf():
    # paper Fig. 2: velocity zero at t_m, acceleration zero at t_f (= 2 t_m)
    ch = kelvin_timing_chart(0.2, n_points=2001)
    i_m = np.argmin(np.abs(ch.tau - ch.tau_m))
    assert abs(ch.velocity[i_m]) < 5e-3
    assert np.max(ch.crush) == pytest.approx(1.0)
    inside = ch.tau < ch.tau_f
    assert np.max(np.abs(ch.accel[inside])) == pytest.approx(1.0)
    assert np.all(ch.accel[ch.tau > ch.tau_f] == 0.0)
    assert ch.tau_f == pytest.approx(2 * ch.tau_m)


def test_response_pre_contact_and_free_flight():
    k, c = kelvin_parameters(zeta=0.2, f_hz=2.0, mass_kg=M)
    # Pawlus et al. eqs. 7-8, written out: t_f = arccos(2ζ²−1)/(ω√(1−ζ²)),
    # COR = exp(−ζ/√(1−ζ²)·arccos(2ζ²−1)); ζ = 0.2 gives COR = 0.5717
    zeta, omega = 0.2, 2 * math.pi * 2.0
    t_f = math.acos(2 * zeta**2 - 1) / (omega * math.sqrt(1 - zeta**2))
    cor = math.exp(-zeta / math.sqrt(1 - zeta**2) * math.acos(2 * zeta**2 - 1))
    assert cor == pytest.approx(0.5717, abs=1e-4)
    r = kelvin_response(np.array([-0.01, t_f + 0.1]), v0_mps=V0, k_n_per_m=k, c_ns_per_m=c, mass_kg=M)
    assert r.crush_m[0] == pytest.approx(-0.11) and r.accel_mps2[0] == 0.0
    assert r.accel_mps2[1] == 0.0 and r.velocity_mps[1] == pytest.approx(-V0 * cor, rel=1e-12)
    assert r.separation_time_s == pytest.approx(t_f, rel=1e-12)


def test_method1_with_paper_rounded_f():
    # Pawlus et al. 6.3 with both chart readings (zeta = 0.05, f = 2.2 Hz): k = 166,809 N/m, c = 1,207 N s/m,
    # model t_m = 0.11 s, C = 0.74 m
    r = kelvin_method1(v0_mps=11.0, tm_s=0.11, crush_m=0.84, mass_kg=873.0, zeta=0.05, f_hz=2.2)
    assert r.k_n_per_m == pytest.approx(166809, abs=1)
    assert r.c_ns_per_m == pytest.approx(1207, abs=0.5)
    assert r.model_tm_s == pytest.approx(0.110, abs=5e-4)
    assert r.model_crush_m == pytest.approx(0.737, abs=5e-4)
    assert "f given" in r.message


@pytest.mark.parametrize("zeta", [-1.0, float("nan"), float("inf")])
def test_separation_time_refuses_a_bad_damping_ratio(zeta):
    # a negative ζ used to divide by zero and a NaN returned NaN: bad input must raise CrashDataError naming zeta
    with pytest.raises(CrashDataError, match="zeta"):
        kelvin_separation_time(zeta=zeta, omega_rad_s=10.0)

