"""Severity criteria against their closed forms (docs/theory/severity.md derives each expected value)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crashdash.errors import CrashDataError
from crashdash.pulse import cumulative_trapezoid
from crashdash.severity.asi import asi, asi_class
from crashdash.severity.chest import clip
from crashdash.severity.flail import flail_space
from crashdash.severity.hic import hic, hic_windows
from crashdash.severity.nij import nij
from crashdash.severity.olc import olc
from crashdash.severity.thiv import head_flight
from crashdash.units import G_MPS2, KMH_PER_MPS

FS = 10_000.0


def grid(duration_s: float, fs: float = FS) -> np.ndarray:
    return np.arange(int(round(duration_s * fs)) + 1) / fs


# ---------------------------------------------------------------- OIV, THIV (closed form √(2·A·D))
@pytest.mark.parametrize("a_g", [5.0, 10.0, 20.0])
def test_constant_deceleration_oiv_equals_thiv_closed_form(a_g):
    t = grid(0.5)
    a = np.full_like(t, -a_g * G_MPS2)
    expected = math.sqrt(2.0 * a_g * G_MPS2 * 0.6)  # free flight over 0.6 m at constant relative acceleration A
    flail = flail_space(t, a)
    assert flail is not None
    assert flail["oiv_x_mps"] == pytest.approx(expected, rel=1e-5)
    assert flail["oiv_y_mps"] == 0.0
    assert flail["impact_time_s"] == pytest.approx(math.sqrt(2 * 0.6 / (a_g * G_MPS2)), rel=1e-5)
    head = head_flight(t, a)
    assert head.vx_at_impact_mps is not None
    assert math.hypot(head.vx_at_impact_mps, head.vy_at_impact_mps) == pytest.approx(expected, rel=1e-5)
    assert head.impact_side == "front"
    # a zero yaw-rate channel is the same as none
    with_yaw = head_flight(t, a, np.zeros_like(t), np.zeros_like(t))
    assert with_yaw.vx_at_impact_mps == pytest.approx(head.vx_at_impact_mps, rel=1e-12)
    assert expected * KMH_PER_MPS == pytest.approx(3.6 * expected)


def test_lateral_flail_reaches_side_first():
    t = grid(0.5)
    ax = np.full_like(t, -2 * G_MPS2)
    ay = np.full_like(t, 8 * G_MPS2)  # y reaches 0.3 m at √(0.6/(8g)), long before x reaches 0.6 m
    r = flail_space(t, ax, ay)
    assert r is not None and r["impact_side"] == "side"
    assert r["oiv_y_mps"] == pytest.approx(math.sqrt(2 * 8 * G_MPS2 * 0.3), rel=1e-5)
    assert r["oiv_x_mps"] == pytest.approx(2 * G_MPS2 * math.sqrt(2 * 0.3 / (8 * G_MPS2)), rel=1e-4)


def test_head_never_reaching_the_interior_is_none():
    t = grid(0.2)
    assert flail_space(t, np.full_like(t, -0.1 * G_MPS2)) is None
    assert head_flight(t, np.full_like(t, -0.1 * G_MPS2)).impact_time_s is None


def test_yaw_turns_the_head_sideways():
    """With yaw the vehicle turns under the head: its path relative to the vehicle gains a lateral part."""
    t = grid(0.4)
    a = np.full_like(t, -10 * G_MPS2)
    no_yaw = head_flight(t, a)
    yawing = head_flight(t, a, None, np.full_like(t, 2.0))
    assert no_yaw.y_m.max() == 0.0
    assert np.abs(yawing.y_m).max() > 1e-3


# ---------------------------------------------------------------- ASI (1998 exactly 1; 2010 the step overshoot)
def test_asi_long_12g_plateau():
    t = grid(3.0)
    a = np.where((t >= 0.5) & (t <= 2.5), -12 * G_MPS2, 0.0)
    assert asi(t, a, edition="1998").value == pytest.approx(1.0, abs=1e-9)
    # four-pole phaseless 13 Hz Butterworth: S(t) = 1 − ½e^(−s)cos s, s = ω_c t/√2, max overshoot at s = 3π/4
    expected_2010 = 1.0 + math.exp(-3 * math.pi / 4) / (2 * math.sqrt(2))
    assert expected_2010 == pytest.approx(1.0335, abs=1e-4)
    assert asi(t, a, edition="2010").value == pytest.approx(expected_2010, abs=2e-4)


def test_asi_2010_ignores_a_noisy_first_sample_and_sees_the_quiet_pre_trigger():
    t = grid(1.0) - 0.02  # 20 ms of pre-trigger, as NHTSA records have
    a = np.where((t >= 0.0) & (t <= 0.08), -20 * G_MPS2 * np.sin(np.pi * np.clip(t, 0, 0.08) / 0.08), 0.0)
    clean = asi(t, a, edition="2010", from_s=0.0)
    noisy = a.copy()
    noisy[0] = -15 * G_MPS2  # one bad end sample (a filtered record's first sample can be one)
    assert asi(t, noisy, edition="2010", from_s=0.0).value == pytest.approx(clean.value, rel=2e-3)
    assert clean.asi_curve[0] < 0.02  # quiet before contact: no mirrored pulse in the extension


def test_asi_three_axes_and_classes():
    t = grid(0.5)
    ax, ay, az = (np.full_like(t, -6 * G_MPS2), np.full_like(t, 4.5 * G_MPS2), np.full_like(t, 5 * G_MPS2))
    r = asi(t, ax, ay, az, edition="1998")
    assert r.value == pytest.approx(math.sqrt(0.25 + 0.25 + 0.25), rel=1e-9)
    assert r.axes == "xyz"
    assert [asi_class(v) for v in (0.9, 1.0, 1.2, 1.9, 2.0)] == ["A", "A", "B", "C", "above C"]


def test_asi_rejects_a_record_shorter_than_its_window():
    t = grid(0.03)
    with pytest.raises(CrashDataError, match="shorter than the 0.05 s"):
        asi(t, np.zeros_like(t), edition="1998")


# ---------------------------------------------------------------- OLC (A·0.6/0.47)
@pytest.mark.parametrize("a_g", [10.0, 20.0, 35.0])
def test_olc_constant_deceleration_closed_form(a_g):
    t = grid(0.3)
    r = olc(t, np.full_like(t, -a_g * G_MPS2))
    assert r is not None
    value, t1, t2 = r
    assert value / G_MPS2 == pytest.approx(a_g * 0.6 / 0.47, rel=1e-4)
    assert t1 == pytest.approx(math.sqrt(2 * 0.065 / (a_g * G_MPS2)), rel=1e-4)
    assert t2 == pytest.approx(0.6 / (a_g * G_MPS2 * t1), rel=1e-3)


def test_olc_needs_the_full_travel():
    t = grid(0.05)
    assert olc(t, np.full_like(t, -5 * G_MPS2)) is None


# ---------------------------------------------------------------- HIC
def test_hic_of_a_60g_10ms_rectangle_is_the_shorter_window():
    t = grid(0.1)
    a = np.where((t >= 0.02 - 1e-9) & (t <= 0.03 + 1e-9), 60.0, 0.0)
    h15, h36 = hic_windows(t, a, windows_s=(0.015, 0.036))
    assert h15.value == pytest.approx(0.01 * 60**2.5, rel=1e-3)  # 278.9
    assert h15.t1_s == pytest.approx(0.02, abs=1.5e-4) and h15.t2_s == pytest.approx(0.03, abs=1.5e-4)
    assert h36.value == pytest.approx(h15.value, rel=1e-9)
    full_15ms = 0.015 * (0.6 / 0.015) ** 2.5  # the whole 15 ms window around it: ≈ 152
    assert h15.value > 1.8 * full_15ms


def test_hic_half_sine_against_a_fine_brute_force():
    t = grid(0.05, fs=2000.0)
    a = np.where(t < 0.02, 80.0 * np.sin(np.pi * t / 0.02), 0.0)
    cum = cumulative_trapezoid(t, a)
    brute = max((t[j] - t[i]) * ((cum[j] - cum[i]) / (t[j] - t[i])) ** 2.5
                for i in range(t.size) for j in range(i + 1, t.size) if t[j] - t[i] <= 0.015 + 1e-12)
    assert hic(t, a, window_s=0.015).value == pytest.approx(brute, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(values=st.lists(st.floats(0.0, 200.0), min_size=20, max_size=120), i=st.integers(0, 200),
       k=st.integers(1, 200), window_ms=st.sampled_from([15.0, 36.0]), fs=st.sampled_from([1000.0, 2500.0]))
def test_hic_never_below_any_single_window(values, i, k, window_ms, fs):
    a = np.asarray(values)
    t = np.arange(a.size) / fs
    i = i % (a.size - 1)
    j = min(a.size - 1, i + 1 + k % (a.size - 1))
    w = window_ms / 1000.0
    if t[j] - t[i] > w:
        j = i + max(1, int(math.floor(w * fs + 1e-9)))
        j = min(j, a.size - 1)
    cum = cumulative_trapezoid(t, a)
    duration = t[j] - t[i]
    one = duration * (max(cum[j] - cum[i], 0.0) / duration) ** 2.5
    assert hic(t, a, window_s=w).value >= one * (1 - 1e-12)


def test_hic_nonuniform_time_base_matches_uniform():
    t = grid(0.06)
    a = 50 * np.exp(-(((t - 0.03) / 0.006) ** 2))
    uniform = hic(t, a, window_s=0.015)
    t2 = t.copy()
    t2[1:-1] += 1e-7 * np.sin(np.arange(1, t.size - 1))  # tiny jitter: the general search
    jittered = hic(t2, a, window_s=0.015)
    assert jittered.value == pytest.approx(uniform.value, rel=1e-3)


# ---------------------------------------------------------------- chest 3 ms clip (cumulative)
def test_clip_triangle_and_rectangle():
    t = grid(0.05)
    tri = np.interp(t, [0.0, 0.01, 0.02, 0.05], [0.0, 50.0, 0.0, 0.0])
    assert clip(t, tri).value == pytest.approx(50.0 * (1 - 0.003 / 0.02), rel=1e-6)  # L = P(1 − 3 ms / D)
    rect = np.where((t >= 0.01) & (t <= 0.015), 60.0, 0.0)
    assert clip(t, rect).value == pytest.approx(60.0, rel=1e-9)


def test_clip_is_cumulative_over_separate_peaks():
    """Two 2 ms rectangles of 40 g: together 4 ms above 40 g, so the cumulative clip is 40 g."""
    t = grid(0.05)
    a = np.where(((t >= 0.010) & (t <= 0.012)) | ((t >= 0.030) & (t <= 0.032)), 40.0, 0.0)
    r = clip(t, a)
    assert r.value == pytest.approx(40.0, rel=1e-6)
    assert len(r.intervals_s) == 2


# ---------------------------------------------------------------- Nij
def test_nij_intercepts_and_condyle_moment():
    t = grid(0.01)
    fz = np.full_like(t, 6806.0 / 2)
    my = np.full_like(t, 310.0 / 2)
    value, _, mode = nij(t, np.zeros_like(t), fz, my)
    assert value == pytest.approx(1.0) and mode == "NTF"
    # shear force moves the moment to the occipital condyle: M_oc = M_y − 0.01778·F_x
    value, _, mode = nij(t, np.full_like(t, 1000.0), -np.full_like(t, 6160.0 / 2), np.zeros_like(t))
    assert mode == "NCE"
    assert value == pytest.approx(0.5 + 17.78 / 135.0)


def test_thiv_with_yaw_matches_a_ground_frame_ode_solution():
    """THIV with yaw against an independent route: the vehicle integrated in ground axes by an ODE solver, the head
    flying straight at v0, their difference turned into vehicle axes and differentiated numerically."""
    from scipy.integrate import solve_ivp

    v0, decel, yaw_rate = 20.0, 8 * G_MPS2, 1.5
    t = grid(0.3, fs=20_000.0)

    def rhs(_t, s):
        psi = s[4]
        ax, ay = -decel, 0.0
        return [s[2], s[3], math.cos(psi) * ax - math.sin(psi) * ay, math.sin(psi) * ax + math.cos(psi) * ay,
                yaw_rate]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0, v0, 0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-12)
    px, py, psi = v0 * t - sol.y[0], -sol.y[1], sol.y[4]
    x = np.cos(psi) * px + np.sin(psi) * py
    y = -np.sin(psi) * px + np.cos(psi) * py
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    hit = int(np.flatnonzero((np.abs(x) >= 0.6) | (np.abs(y) >= 0.3))[0])
    f = (0.6 - abs(x[hit - 1])) / (abs(x[hit]) - abs(x[hit - 1])) if abs(x[hit]) >= 0.6 else \
        (0.3 - abs(y[hit - 1])) / (abs(y[hit]) - abs(y[hit - 1]))
    expected = math.hypot(vx[hit - 1] + f * (vx[hit] - vx[hit - 1]), vy[hit - 1] + f * (vy[hit] - vy[hit - 1]))
    ours = head_flight(t, np.full_like(t, -decel), None, np.full_like(t, yaw_rate))
    assert ours.impact_time_s == pytest.approx(t[hit - 1] + f * (t[hit] - t[hit - 1]), rel=1e-4)
    assert math.hypot(ours.vx_at_impact_mps, ours.vy_at_impact_mps) == pytest.approx(expected, rel=1e-4)
    no_yaw = head_flight(t, np.full_like(t, -decel))
    assert abs(math.hypot(ours.vx_at_impact_mps, ours.vy_at_impact_mps) - no_yaw.vx_at_impact_mps) > 0.01
