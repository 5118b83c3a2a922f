"""Downsampling of long traces for display: min–max decimation that keeps every peak.

A browser draws at most a few thousand distinct x positions per trace, so a 20 kHz record is decimated before it is
sent: each bucket of samples contributes its minimum and its maximum (in time order), plus the first and last sample.
Peaks (the peak deceleration, the maximum crush) are therefore never lost, unlike plain striding.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crashdash.errors import CrashDataError

DEFAULT_MAX_POINTS: int = 5000
"""Default number of points per trace sent to the browser."""


def minmax_indices(y: ArrayLike, *, max_points: int = DEFAULT_MAX_POINTS) -> NDArray[np.intp]:
    """Indices of the samples a min–max decimation keeps, sorted, at most ``max_points`` of them.

    Parameters
    ----------
    y : samples [any unit], one-dimensional
    max_points : largest number of indices returned [-], ≥ 4

    Returns
    -------
    NDArray[np.intp]
        Strictly increasing indices into ``y``: the first and last sample and, for each bucket of consecutive
        interior samples, the index of its minimum and of its maximum. All indices when ``len(y) <= max_points``.
        Non-finite samples are never chosen as a bucket's minimum or maximum unless the whole bucket is non-finite.
    """
    values = np.asarray(y, dtype=np.float64)
    if values.ndim != 1:
        raise CrashDataError(f"Downsampling needs a one-dimensional trace, got shape {values.shape}.")
    if not isinstance(max_points, (int, np.integer)) or max_points < 4:
        raise CrashDataError(f"max_points must be an integer >= 4, got {max_points!r}.")
    n = values.size
    if n <= max_points:
        return np.arange(n, dtype=np.intp)
    interior = values[1:-1]
    m = interior.size
    n_buckets_wanted = (max_points - 2) // 2
    size = math.ceil(m / n_buckets_wanted)
    n_buckets = math.ceil(m / size)
    pad = n_buckets * size - m
    finite = np.isfinite(interior)
    lows = np.where(finite, interior, np.inf)
    highs = np.where(finite, interior, -np.inf)
    lows = np.concatenate([lows, np.full(pad, np.inf)]).reshape(n_buckets, size)
    highs = np.concatenate([highs, np.full(pad, -np.inf)]).reshape(n_buckets, size)
    start = np.arange(n_buckets, dtype=np.intp) * size + 1
    i_min = start + np.argmin(lows, axis=1)
    i_max = start + np.argmax(highs, axis=1)
    keep = np.concatenate([[0], i_min, i_max, [n - 1]])
    return np.unique(np.clip(keep, 0, n - 1))


def minmax_downsample(
    x: ArrayLike, y: ArrayLike, *, max_points: int = DEFAULT_MAX_POINTS
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Decimate a trace ``y(x)`` to at most ``max_points`` points, keeping each bucket's minimum and maximum.

    Parameters
    ----------
    x : abscissa [any unit, e.g. s], same length as ``y``
    y : ordinate [any unit, e.g. m/s²]
    max_points : largest number of points returned [-], ≥ 4

    Returns
    -------
    (x, y) : the kept points, in their original order, as float arrays
    """
    xs = np.asarray(x, dtype=np.float64)
    ys = np.asarray(y, dtype=np.float64)
    if xs.shape != ys.shape:
        raise CrashDataError(f"x and y must have the same length to downsample, got {xs.shape} and {ys.shape}.")
    keep = minmax_indices(ys, max_points=max_points)
    return xs[keep], ys[keep]
