"""ISO/TS 18571 rating: pinned to the reference implementation and to the standard's limiting cases."""

from __future__ import annotations

import numpy as np
import pytest

from crashdash.errors import CrashDataError
from crashdash.lab.iso18571 import dtw_path, grade, iso18571_rating

T = np.arange(0.0, 0.15, 1e-4)
REF = -np.sin(np.pi * T / 0.15) * 200.0

# Expected scores (corridor, phase, magnitude, slope, overall) computed with the MIT-licensed reference
# implementation objective-rating-metrics 1.3 (VSI TU Graz, ISO18571(...).corridor_rating(-1) etc.) on the same curves.
PINNED = {
    "shifted": (-np.sin(np.pi * (T - 0.003) / 0.15) * 190.0 * (T > 0.003), (0.95421, 0.9, 0.9822, 0.975, 0.95313)),
    "reshaped": (-200.0 * np.sin(np.pi * T / 0.15) ** 2 * (1 + 0.3 * np.cos(40 * T)),
                 (0.41518, 0.96333, 0.68172, 0.84457, 0.664)),
}


@pytest.mark.parametrize("name", sorted(PINNED))
def test_matches_reference_implementation(name):
    cae, expected = PINNED[name]
    r = iso18571_rating(T, REF, cae)
    assert (r.corridor, r.phase, r.magnitude, r.slope, r.overall) == pytest.approx(expected, abs=6e-5)


def test_kelvin_like_pair_matches_reference_implementation():
    ref = -300 * np.exp(-8 * T) * np.sin(np.pi * T / 0.15)
    cae = -280 * np.exp(-5 * T) * np.sin(np.pi * (T + 0.002) / 0.15)
    r = iso18571_rating(T, ref, cae)
    # objective-rating-metrics 1.3 on the same curves
    assert (r.corridor, r.phase, r.magnitude, r.slope, r.overall) == pytest.approx(
        (0.79849, 0.95667, 0.92689, 0.92622, 0.88135), abs=6e-5)
    assert r.grade == "good"


def test_identical_curves_score_one_and_grades_follow_the_standard():
    r = iso18571_rating(T, REF, REF.copy())
    assert (r.corridor, r.phase, r.magnitude, r.slope, r.overall) == (1.0, 1.0, 1.0, 1.0, 1.0)
    assert r.grade == "excellent" and r.phase_shift_s == 0.0
    assert [grade(x) for x in (0.95, 0.94, 0.81, 0.80, 0.59, 0.58)] == [
        "excellent", "good", "good", "fair", "fair", "poor"]


def test_dtw_path_is_monotone_and_recovers_a_pure_delay():
    x = np.sin(np.linspace(0, 3, 200))
    y = np.concatenate((np.full(5, x[0]), x[:-5]))
    i, j = dtw_path(x, y)
    assert i[0] == j[0] == 0 and i[-1] == j[-1] == 199
    assert np.all(np.diff(i) >= 0) and np.all(np.diff(j) >= 0)
    assert np.median(j - i) == 5


def test_refuses_mismatched_or_short_curves():
    with pytest.raises(CrashDataError):
        iso18571_rating(T, REF, REF[:-1])
    with pytest.raises(CrashDataError):
        iso18571_rating(T[:50], REF[:50], REF[:50])
    with pytest.raises(CrashDataError):
        iso18571_rating(T, np.zeros_like(T), REF)
