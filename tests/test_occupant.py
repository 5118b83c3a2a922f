"""Occupant severity: the paper's section 6.4 numbers, eqs. 23-25, Fig. 8 surface, time-domain simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.models.occupant import (
    a0_surface,
    dynamic_amplification,
    equivalent_square_wave,
    occupant_severity,
    simulate_occupant,
)


def test_paper_section_6_4():
    # Pawlus et al. 6.4: v0 = 11, C = 0.84, t_m = 0.11, delta = 0.6, f = 6 Hz
    # -> ESW = 72 m/s^2, t* = sqrt(delta/C) t_m = 0.093 s, DAF = 4.64, a0 = 334 m/s^2 = 34 g
    r = occupant_severity(v0_mps=11.0, crush_m=0.84, tm_s=0.11, slack_m=0.6, restraint_hz=6.0)
    assert r.esw_mps2 == pytest.approx(72.0, abs=0.05)
    assert r.t_star_s == pytest.approx(0.093, abs=5e-4)
    assert r.t_star_method == "ridedown"
    assert r.daf == pytest.approx(4.64, abs=5e-3)
    assert r.a0_mps2 == pytest.approx(334, abs=1.0)
    assert r.a0_g == pytest.approx(34, abs=0.5)
    assert r.ridedown is True
    d = r.to_dict()
    assert set(d) >= {"esw_mps2", "t_star_s", "v_star_mps", "ridedown", "daf", "a0_mps2", "a0_g", "t_star_method"}


def test_square_wave_t_star_eq23():
    # eq. 23: t* = sqrt(2 delta / ESW) = sqrt(1.2 / 72.024) = 0.12908 s
    r = occupant_severity(v0_mps=11.0, crush_m=0.84, tm_s=0.11, slack_m=0.6, restraint_hz=6.0, method="square_wave")
    assert r.t_star_s == pytest.approx(math.sqrt(1.2 / (121 / 1.68)), rel=1e-12)
    assert "eq. 23" in r.t_star_formula


def test_formulas_agree_for_true_square_wave():
    # Pawlus et al. eq. 23 (t* = √(2δ/ESW)) and the ridedown relation of section 6.4 (t* = √(δ/C)·t_m) agree
    # only when t_m = 2C/v0
    a = occupant_severity(v0_mps=10.0, crush_m=0.5, tm_s=0.1, slack_m=0.2, restraint_hz=7.0)
    b = occupant_severity(v0_mps=10.0, crush_m=0.5, tm_s=0.1, slack_m=0.2, restraint_hz=7.0, method="square_wave")
    assert a.t_star_s == pytest.approx(b.t_star_s, rel=1e-12)
    assert a.a0_mps2 == pytest.approx(b.a0_mps2, rel=1e-12)
    # written out: ESW = v0²/(2C) = 100 m/s², t* = √(δ/C)·t_m = √(2δ/ESW) = √0.004 s,
    # a0 = ESW (1 + √(1 + (2π f t*)²)) (eqs. 23-24)
    t_star = math.sqrt(0.004)
    assert a.t_star_s == pytest.approx(t_star, rel=1e-12)
    assert a.a0_mps2 == pytest.approx(100.0 * (1 + math.sqrt(1 + (2 * math.pi * 7.0 * t_star) ** 2)), rel=1e-12)


def test_no_ridedown_when_slack_exceeds_crush():
    r = occupant_severity(v0_mps=11.0, crush_m=0.5, tm_s=0.09, slack_m=0.6, restraint_hz=6.0)
    assert r.ridedown is False


def test_daf_includes_f():
    # eq. 24 with f: f = 1 Hz, t* = 1/(2 pi) -> DAF = 1 + sqrt(2)
    assert dynamic_amplification(t_star_s=1 / (2 * math.pi), restraint_hz=1.0) == pytest.approx(1 + math.sqrt(2))
    assert equivalent_square_wave(v0_mps=11.0, crush_m=0.84) == pytest.approx(121 / 1.68)


@settings(max_examples=30, deadline=None)
@given(st.floats(1.0, 300.0), st.floats(0.0, 15.0), st.floats(2.0, 15.0))
def test_eq25_equals_esw_times_daf(esw, v_star, f):
    # eq. 25 a0 = ESW + sqrt(ESW^2 + (2 pi f v*)^2) with v* = ESW t* equals ESW * DAF(t*)
    s = a0_surface([esw], [v_star], restraint_hz=f)
    t_star = v_star / esw
    expected = esw * (1 + math.sqrt(1 + (2 * math.pi * f * t_star) ** 2))
    assert s.a0_mps2[0, 0] == pytest.approx(expected, rel=1e-12)


def test_a0_surface_grid_and_contour():
    esw = np.linspace(0, 200, 21)
    vs = np.linspace(0, 10, 11)
    s = a0_surface(esw, vs, restraint_hz=7.0, allowable_a0_mps2=60 * 9.80665)
    assert s.a0_mps2.shape == (11, 21)
    assert s.a0_mps2[0, 5] == pytest.approx(2 * esw[5])  # v* = 0: a0 = 2 ESW (square-wave DAF = 2)
    ok = ~np.isnan(s.contour_v_star_mps)
    # on the contour a0 equals the allowable value (eq. 25 evaluated directly)
    a = esw[ok] + np.sqrt(esw[ok] ** 2 + (2 * math.pi * 7.0 * s.contour_v_star_mps[ok]) ** 2)
    assert np.allclose(a, 60 * 9.80665)
    assert np.all(np.isnan(s.contour_v_star_mps[esw > 30 * 9.80665]))


def _square_wave_case(esw, v0, slack, f, n=6000):
    t_stop = v0 / esw
    t = np.linspace(0.0, 1.3 * t_stop, n)
    a = np.where(t < t_stop, -esw, 0.0)
    return t, a


@pytest.mark.parametrize("esw,slack,f", [(72.0, 0.1, 6.0), (150.0, 0.05, 8.0), (100.0, 0.02, 10.0)])
def test_simulation_reproduces_closed_form_for_square_wave(esw, slack, f):
    # eqs. 22-24: for a square wave, a0 = ESW (1 + sqrt(1 + (2 pi f t*)^2)) with t* = sqrt(2 delta/ESW),
    # valid while the vehicle is still decelerating at the occupant's peak
    v0 = 11.0
    t, a = _square_wave_case(esw, v0, slack, f)
    t_star = math.sqrt(2 * slack / esw)
    omega = 2 * math.pi * f
    peak_t = t_star + (math.pi - math.atan(omega * t_star)) / omega  # where tan p = -omega t*
    assert peak_t < v0 / esw
    r = simulate_occupant(t, a, v0_mps=v0, slack_m=slack, restraint_hz=f)
    assert r.engagement_time_s == pytest.approx(t_star, rel=1e-6)
    assert r.contact_velocity_mps == pytest.approx(esw * t_star, rel=1e-6)
    assert r.a0_mps2 == pytest.approx(esw * (1 + math.sqrt(1 + (omega * t_star) ** 2)), rel=1e-5)
    assert r.peak_time_s == pytest.approx(peak_t, abs=2 * (t[1] - t[0]))
    assert np.all(r.accel_mps2[t < t_star - 1e-9] == 0.0)


def test_simulation_never_engages_with_large_slack():
    t, a = _square_wave_case(72.0, 11.0, 0.1, 6.0)
    r = simulate_occupant(t[:100], a[:100], v0_mps=11.0, slack_m=5.0, restraint_hz=6.0)
    assert r.engagement_time_s is None and r.a0_mps2 == 0.0


@pytest.mark.parametrize("kw", [dict(slack_m=0.0), dict(restraint_hz=-6.0), dict(crush_m=0.0), dict(tm_s=float("inf"))])
def test_bad_input(kw):
    args = dict(v0_mps=11.0, crush_m=0.84, tm_s=0.11, slack_m=0.6, restraint_hz=6.0) | kw
    with pytest.raises(CrashDataError):
        occupant_severity(**args)


def test_bad_method_and_arrays():
    with pytest.raises(CrashDataError):
        occupant_severity(v0_mps=11.0, crush_m=0.84, tm_s=0.11, slack_m=0.6, restraint_hz=6.0, method="x")
    with pytest.raises(CrashDataError):
        simulate_occupant([0.0, 0.0, 1.0], [0.0, 1.0, 2.0], v0_mps=1.0, slack_m=0.1, restraint_hz=5.0)
    with pytest.raises(CrashDataError):
        a0_surface([-1.0], [1.0], restraint_hz=7.0)


def test_simulation_matches_solve_ivp_on_kelvin_pulse_with_release():
    # independent reference: scipy DOP853 on d'' = -(2 pi f)^2 max(d - delta, 0) - a_v(t), a_v linear between samples
    from scipy.integrate import solve_ivp

    from crashdash.models.kelvin import kelvin_parameters, kelvin_response

    k, c = kelvin_parameters(zeta=0.2, f_hz=4.0, mass_kg=1200.0)
    t = np.linspace(0.0, 0.4, 4001)
    av = kelvin_response(t, v0_mps=15.0, k_n_per_m=k, c_ns_per_m=c, mass_kg=1200.0).accel_mps2
    slack, f = 0.15, 8.0
    w2 = (2 * math.pi * f) ** 2

    def rhs(tt, y):
        return [y[1], -w2 * max(y[0] - slack, 0.0) - np.interp(tt, t, av)]

    ref = solve_ivp(rhs, (0, 0.4), [0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-10, atol=1e-12, max_step=1e-4)
    r = simulate_occupant(t, av, v0_mps=15.0, slack_m=slack, restraint_hz=f)
    assert np.max(np.abs(r.relative_displacement_m - ref.y[0])) < 1e-6
    assert np.max(np.abs(r.relative_velocity_mps - ref.y[1])) < 1e-5
    assert np.any(np.diff((r.relative_displacement_m > slack).astype(int)) < 0)  # the restraint releases again
