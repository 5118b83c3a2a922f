"""ISO/TS 18571 objective rating of a model curve against a test curve (corridor, phase, magnitude, slope).

ISO/TS 18571:2014 ("Road vehicles — Objective rating metric for non-ambiguous signals") is the metric the crash
simulation community uses to compare a CAE curve with a test curve. Both curves are resampled to 10 kHz over the same
interval; the reference is the test. Scores are in [0, 1]:

- corridor Z: an inner corridor of half-width a₀·max|ref| (score 1) and an outer one of b₀·max|ref| (score 0), with
  ((b₀ − |δ|)/(b₀ − a₀))^k_z between, averaged over the samples (a₀ = 0.05, b₀ = 0.5, k_z = 2);
- phase E_p: the time shift (up to ε_p = 20 % of the interval) that maximises the cross-correlation of the overlapping
  parts; E_p = ((ε_p·N − n_shift)/(ε_p·N))^k_p (k_p = 1);
- magnitude E_M: on the time-shifted curves, dynamic time warping (Sakoe–Chiba band of 10 %, squared-difference cost,
  symmetric steps of weight 1) aligns the curves; ε* = ‖warped CAE − warped test‖₁/‖warped test‖₁,
  E_M = ((ε_m − ε*)/ε_m)^k_m (ε_m = 0.5, k_m = 1);
- slope E_S: derivatives of the time-shifted curves (central differences, then a 9-point moving average, 1/3/5/7-point
  at the ends); ε* = ‖Δ derivative‖₁/‖test derivative‖₁, E_S = (ε_s − ε*)/ε_s (ε_s = 2);
- overall R = 0.4·Z + 0.2·E_p + 0.2·E_M + 0.2·E_S; grade excellent (R > 0.94), good (> 0.80), fair (> 0.58), poor.

This is our own NumPy implementation, checked against the MIT-licensed reference implementation
``objective-rating-metrics`` 1.3 (VSI TU Graz) in the tests. We do not call that package at run time: its DTW comes from
``dtwalign``, which JIT-compiles with numba on first use (≈ 9 s per process, too slow for the CLI and the app).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError

ISO_RATE_HZ: float = 10_000.0
"""Sample rate ISO/TS 18571 prescribes for both curves [Hz]."""
A0, B0, K_Z = 0.05, 0.5, 2.0
EPS_P, K_P = 0.2, 1.0
EPS_M, K_M, DTW_WINDOW = 0.5, 1.0, 0.1
EPS_S = 2.0
WEIGHTS = (0.4, 0.2, 0.2, 0.2)


@dataclass(frozen=True)
class ObjectiveRating:
    """ISO/TS 18571 scores of a model curve against the test curve, each in [0, 1].

    Attributes
    ----------
    corridor, phase, magnitude, slope : the four sub-scores [-]
    overall : weighted overall rating R [-]
    grade : ``"excellent"`` (R > 0.94), ``"good"`` (> 0.80), ``"fair"`` (> 0.58) or ``"poor"``
    phase_shift_s : the time shift found by the phase metric [s]
    """

    corridor: float
    phase: float
    magnitude: float
    slope: float
    overall: float
    grade: str
    phase_shift_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-able scores."""
        return {"corridor": self.corridor, "phase": self.phase, "magnitude": self.magnitude, "slope": self.slope,
                "overall": self.overall, "grade": self.grade, "phase_shift_s": self.phase_shift_s}


def grade(overall: float) -> str:
    """ISO/TS 18571 grade of an overall rating R [-]."""
    if overall > 0.94:
        return "excellent"
    if overall > 0.80:
        return "good"
    if overall > 0.58:
        return "fair"
    return "poor"


def _corridor(ref: NDArray[np.float64], cae: NDArray[np.float64]) -> float:
    norm = float(np.max(np.abs(ref)))
    inner, outer = A0 * norm, B0 * norm
    diff = np.abs(ref - cae)
    score = np.clip((outer - diff) / (outer - inner), 0.0, None) ** K_Z
    score = np.where(diff < inner, 1.0, np.where(diff > outer, 0.0, score))
    return float(np.mean(score))


def _best_shift(ref: NDArray[np.float64], cae: NDArray[np.float64]) -> tuple[int, float]:
    """Signed shift n (CAE moved left for n > 0) maximising the correlation coefficient; ties keep the smaller |n|,
    left before right (ISO/TS 18571)."""
    n = ref.size
    window = int(np.floor(n * EPS_P) + 1)

    def corr(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
        a = a - a.mean()
        b = b - b.mean()
        den = np.sqrt(np.dot(a, a) * np.dot(b, b))
        return float(np.dot(a, b) / den) if den > 0 else 0.0

    best, best_n = corr(ref, cae), 0
    for m in range(1, window):
        left = corr(ref[:-m], cae[m:])
        if left > best:
            best, best_n = left, m
        right = corr(ref[m:], cae[:-m])
        if right > best:
            best, best_n = right, -m
    return best_n, best


def _shifted_pair(ref: NDArray[np.float64], cae: NDArray[np.float64], shift: int):
    if shift > 0:
        return ref[:-shift], cae[shift:]
    if shift < 0:
        return ref[-shift:], cae[:shift]
    return ref, cae


def dtw_path(x: ArrayLike, y: ArrayLike, *, window_fraction: float = DTW_WINDOW) -> tuple[NDArray[np.intp], ...]:
    """Dynamic time warping of two equal-length curves: squared-difference cost, steps (1,0), (0,1), (1,1) of weight 1,
    Sakoe–Chiba band |i − j| < ceil(window_fraction·N).

    Parameters
    ----------
    x, y : curves of equal length (any unit)
    window_fraction : band half-width as a fraction of the length [-]

    Returns
    -------
    (i, j) : index pairs of the optimal warping path, from (0, 0) to (N − 1, N − 1)
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = x.size
    w = max(1, int(np.ceil(window_fraction * n)) - 1)
    inf = np.inf
    # cumulative cost on a banded array: D[i, w + (j - i)]
    width = 2 * w + 1
    offsets = np.arange(-w, w + 1)
    jgrid = np.arange(n)[:, None] + offsets[None, :]
    ok = (jgrid >= 0) & (jgrid < n)
    cost = np.where(ok, (x[:, None] - y[np.clip(jgrid, 0, n - 1)]) ** 2, inf)
    acc = np.full((n, width), inf)
    first = np.where(offsets >= 0, np.cumsum(np.where(offsets >= 0, cost[0], 0.0)), inf)
    acc[0] = first  # first row: only horizontal steps from (0, 0)
    for i in range(1, n):
        up = np.full(width, inf)
        up[:-1] = acc[i - 1, 1:]  # from (i-1, j): one band index up
        best = np.minimum(up, acc[i - 1]) + cost[i]  # or from (i-1, j-1): same band index
        # horizontal steps from (i, j-1): row[j] = S[j] + min_{l<=j}(best[l] - S[l]), S the running sum of the costs
        c_row = np.where(np.isfinite(cost[i]), cost[i], 0.0)
        run = np.cumsum(c_row)
        acc[i] = run + np.minimum.accumulate(best - run)
    # backtrack
    i, jj = n - 1, w
    path_i, path_j = [i], [i + jj - w]
    while i > 0 or jj != w:
        j = i + jj - w
        options = []
        if i > 0:
            options.append((acc[i - 1, jj], i - 1, jj))  # diagonal (i-1, j-1)
            if jj + 1 < width:
                options.append((acc[i - 1, jj + 1], i - 1, jj + 1))  # vertical (i-1, j)
        if j > 0 and jj > 0:
            options.append((acc[i, jj - 1], i, jj - 1))  # horizontal (i, j-1)
        _, i, jj = min(options, key=lambda o: o[0])
        path_i.append(i)
        path_j.append(i + jj - w)
    return np.array(path_i[::-1]), np.array(path_j[::-1])


def _magnitude(ref: NDArray[np.float64], cae: NDArray[np.float64]) -> float:
    i, j = dtw_path(cae, ref)
    cw, rw = cae[i], ref[j]
    den = float(np.sum(np.abs(rw)))
    err = float(np.sum(np.abs(cw - rw))) / den if den > 0 else 0.0
    if err == 0:
        return 1.0
    if err > EPS_M:
        return 0.0
    return ((EPS_M - err) / EPS_M) ** K_M


def _smoothed_derivative(y: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    d0 = np.gradient(y, dt)
    d = np.zeros_like(d0)
    for idx, nr in enumerate((1, 3, 5, 7)):
        d[idx] = np.mean(d0[:nr])
        d[-idx - 1] = np.mean(d0[-nr:])
    d[4:-4] = np.convolve(d0, np.ones(9) / 9.0, mode="valid")
    return d


def _slope(ref: NDArray[np.float64], cae: NDArray[np.float64], dt: float) -> float:
    dr, dc = _smoothed_derivative(ref, dt), _smoothed_derivative(cae, dt)
    den = float(np.sum(np.abs(dr)))
    err = float(np.sum(np.abs(dc - dr))) / den if den > 0 else 0.0
    if err <= 0:
        return 1.0
    if err >= EPS_S:
        return 0.0
    return (EPS_S - err) / EPS_S


def iso18571_rating(t_s: ArrayLike, reference: ArrayLike, comparison: ArrayLike) -> ObjectiveRating:
    """ISO/TS 18571 rating of ``comparison`` (the model) against ``reference`` (the test).

    Parameters
    ----------
    t_s : common sample times of both curves, increasing [s]; resampled to 10 kHz over [t_s[0], t_s[-1]]
    reference : test curve (any unit, e.g. m/s²)
    comparison : model curve, same unit

    Returns
    -------
    ObjectiveRating

    Raises
    ------
    CrashDataError
        When the curves differ in length, are shorter than 10 ms, or the reference is all zero.
    """
    t = np.asarray(t_s, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    cae = np.asarray(comparison, dtype=np.float64)
    if not (t.shape == ref.shape == cae.shape) or t.ndim != 1:
        raise CrashDataError("ISO/TS 18571 needs the test and model curves on the same time samples.")
    if t.size < 2 or t[-1] - t[0] < 0.010:
        raise CrashDataError("ISO/TS 18571 needs at least 10 ms of curve to rate.")
    dt = 1.0 / ISO_RATE_HZ
    grid = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    grid = grid[grid <= t[-1] + 1e-12]
    r = np.interp(grid, t, ref)
    c = np.interp(grid, t, cae)
    if not np.any(r != 0):
        raise CrashDataError("The test curve is zero over the rating interval; ISO/TS 18571 cannot rate it.")
    corridor = _corridor(r, c)
    shift, _ = _best_shift(r, c)
    max_shift = r.size * EPS_P
    phase = 1.0 if shift == 0 else (0.0 if abs(shift) >= max_shift else ((max_shift - abs(shift)) / max_shift) ** K_P)
    rs, cs = _shifted_pair(r, c, shift)
    magnitude = _magnitude(rs, cs)
    slope = _slope(rs, cs, dt)
    overall = WEIGHTS[0] * corridor + WEIGHTS[1] * phase + WEIGHTS[2] * magnitude + WEIGHTS[3] * slope
    return ObjectiveRating(corridor=corridor, phase=phase, magnitude=magnitude, slope=slope, overall=overall,
                           grade=grade(overall), phase_shift_s=shift * dt)
