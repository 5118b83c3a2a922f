"""The paper's route to a smooth pulse: approximate the raw acceleration by a sum of Gaussians.

Pawlus et al., section 6.2 and Fig. 14: the unfiltered pulse is approximated with Gaussians (MATLAB Curve Fitting
Toolbox) and the approximation is integrated. Here the fit is a bounded nonlinear least-squares problem
(``scipy.optimize.least_squares``) started from the most prominent peaks of a smoothed copy of the pulse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from crashdash.errors import CrashDataError
from crashdash.preprocess import validate_series

MAX_GAUSSIANS: int = 12
"""Most Gaussians :func:`fit_gaussian_sum` accepts."""


def gaussian_sum(
    t_s: ArrayLike, *, amplitudes_mps2: ArrayLike, centers_s: ArrayLike, widths_s: ArrayLike
) -> NDArray[np.float64]:
    """Sum of Gaussians a(t) = Σ A_i exp(−(t − μ_i)² / (2 σ_i²)).

    Parameters
    ----------
    t_s : times [s]
    amplitudes_mps2 : peak values A_i [m/s²] (negative for an SAE deceleration pulse)
    centers_s : centres μ_i [s]
    widths_s : standard deviations σ_i [s], > 0
    """
    t = np.asarray(t_s, dtype=np.float64)
    amp = np.asarray(amplitudes_mps2, dtype=np.float64)
    mu = np.asarray(centers_s, dtype=np.float64)
    sig = np.asarray(widths_s, dtype=np.float64)
    if not (amp.shape == mu.shape == sig.shape) or amp.ndim != 1:
        raise CrashDataError("Gaussian amplitudes, centres and widths must be 1-D arrays of the same length.")
    if np.any(~np.isfinite(sig)) or np.any(sig <= 0):
        raise CrashDataError("Gaussian widths must be finite and > 0 s.")
    z = (t[..., None] - mu) / sig
    return np.sum(amp * np.exp(-0.5 * z * z), axis=-1)


@dataclass(frozen=True)
class GaussianSum:
    """A fitted sum of Gaussians.

    Attributes
    ----------
    amplitudes_mps2 : peak values A_i [m/s²]
    centers_s : centres μ_i [s], in the time base of the fitted data
    widths_s : standard deviations σ_i [s]
    rmse_mps2 : root-mean-square residual of the fit [m/s²]
    """

    amplitudes_mps2: NDArray[np.float64]
    centers_s: NDArray[np.float64]
    widths_s: NDArray[np.float64]
    rmse_mps2: float

    def __call__(self, t_s: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the sum at ``t_s`` [s]; returns acceleration [m/s²]."""
        return gaussian_sum(t_s, amplitudes_mps2=self.amplitudes_mps2, centers_s=self.centers_s,
                            widths_s=self.widths_s)

    @property
    def n(self) -> int:
        """Number of Gaussians."""
        return int(self.amplitudes_mps2.size)


def _initial_guess(t: NDArray[np.float64], y: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """Amplitudes, centres, widths from the n most prominent peaks of y (a pulse made positive)."""
    from scipy.signal import find_peaks, peak_widths  # heavy import, needed only on the Gaussian route

    dt = float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    width = max(1, min(int(round(0.002 / dt)), y.size))
    ys = np.convolve(y, np.ones(width) / width, mode="same") if width > 1 else y
    ymax = float(ys.max())
    peaks, props = find_peaks(ys, prominence=0.05 * ymax if ymax > 0 else None)
    order = np.argsort(props["prominences"])[::-1][:n] if peaks.size else np.zeros(0, dtype=int)
    chosen = np.sort(peaks[order])
    amps, centers, sigmas = [], [], []
    if chosen.size:
        fwhm = peak_widths(ys, chosen, rel_height=0.5)[0] * dt
        for idx, w in zip(chosen, fwhm, strict=True):
            amps.append(max(float(ys[idx]), 1e-9))
            centers.append(float(t[idx]))
            sigmas.append(float(np.clip(w / (2.0 * math.sqrt(2.0 * math.log(2.0))), 2 * dt, span)))
    support = t[ys > 0.1 * ymax] if ymax > 0 else t
    lo, hi = float(support[0]), float(support[-1])
    extra = n - len(amps)
    for i in range(extra):
        c = lo + (i + 0.5) * (hi - lo) / extra
        amps.append(max(float(np.interp(c, t, ys)), 0.1 * ymax, 1e-9))
        centers.append(c)
        sigmas.append(max((hi - lo) / (2.0 * extra), 2 * dt))
    return np.concatenate((amps, centers, sigmas))


FIT_POINTS: int = 400
"""Longer records are block-averaged to about this many points before fitting (the Gaussians are far wider than
the blocks; the residual is reported on every sample)."""


def _block_average(t: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    block = int(math.ceil(t.size / FIT_POINTS))
    if block <= 1:
        return t, y
    m = t.size // block
    return (t[: m * block].reshape(m, block).mean(axis=1), y[: m * block].reshape(m, block).mean(axis=1))


def fit_gaussian_sum(t_s: ArrayLike, a_mps2: ArrayLike, n: int = 3) -> GaussianSum:
    """Least-squares approximation of a pulse by a sum of ``n`` Gaussians (the paper's route).

    Parameters
    ----------
    t_s : sample times [s] (usually from the contact instant on)
    a_mps2 : acceleration [m/s²], offset removed, either sign (all Gaussians take the sign of the net pulse area)
    n : number of Gaussians [-], 1 … :data:`MAX_GAUSSIANS`

    Returns
    -------
    GaussianSum

    Notes
    -----
    Bounds: 0 ≤ |A_i| ≤ 5·max|a|, t_0 − span/2 ≤ μ_i ≤ t_end, 2Δt ≤ σ_i ≤ span (Δt of the fitted points). Records
    longer than :data:`FIT_POINTS` samples are fitted on block averages (e.g. 5 samples = 0.25 ms at 20 kHz). The
    Jacobian is analytic.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_GAUSSIANS:
        raise CrashDataError(f"n (number of Gaussians) must be an integer from 1 to {MAX_GAUSSIANS}, got {n!r}.")
    t, a = validate_series(t_s, a_mps2)
    if t.size < 3 * n + 1:
        raise CrashDataError(f"{t.size} samples are too few to fit {n} Gaussians; use fewer Gaussians or more data.")
    n = int(n)
    sign = -1.0 if np.trapezoid(a, t) < 0 else 1.0
    y = sign * a
    scale = float(np.max(np.abs(y)))
    if scale == 0.0:
        raise CrashDataError("The pulse is all zeros; there is nothing to approximate with Gaussians.")
    yn_full = y / scale
    t_full = t
    t, yn = _block_average(t_full, yn_full)
    dt = float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    p0 = _initial_guess(t, yn, n)
    lower = np.concatenate((np.zeros(n), np.full(n, t[0] - 0.5 * span), np.full(n, 2 * dt)))
    upper = np.concatenate((np.full(n, 5.0), np.full(n, t[-1]), np.full(n, span)))
    p0 = np.clip(p0, lower + 1e-12 * (upper - lower), upper - 1e-12 * (upper - lower))

    def parts(p: NDArray[np.float64]):
        amp, mu, sig = p[:n], p[n : 2 * n], p[2 * n :]
        z = (t[:, None] - mu) / sig
        e = np.exp(-0.5 * z * z)
        return amp, sig, z, e

    def residual(p: NDArray[np.float64]) -> NDArray[np.float64]:
        amp, _, _, e = parts(p)
        return e @ amp - yn

    def jacobian(p: NDArray[np.float64]) -> NDArray[np.float64]:
        amp, sig, z, e = parts(p)
        d_amp = e
        d_mu = amp * e * z / sig
        d_sig = amp * e * z * z / sig
        return np.hstack((d_amp, d_mu, d_sig))

    result = least_squares(residual, p0, jac=jacobian, bounds=(lower, upper), method="trf", x_scale="jac",
                           max_nfev=400)
    p = result.x
    order = np.argsort(p[n : 2 * n])
    amp = sign * scale * p[:n][order]
    mu = p[n : 2 * n][order]
    sig = p[2 * n :][order]
    fitted = GaussianSum(amplitudes_mps2=amp, centers_s=mu, widths_s=sig, rmse_mps2=0.0)
    rmse = float(np.sqrt(np.mean((fitted(t_full) - a) ** 2)))
    return GaussianSum(amplitudes_mps2=amp, centers_s=mu, widths_s=sig, rmse_mps2=rmse)
