"""Bands around learning curves: median and percentile envelope across seeds."""

from __future__ import annotations

from typing import Any

import numpy as np

from rvq.stats._checks import as_float_array


def curve_band(curves: Any, low: float = 25, high: float = 75) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(median, low percentile, high percentile)`` across seeds at every point of a curve.

    ``curves`` has shape ``(seeds, points)``. NaN marks a point a seed did not reach (a run
    stopped early) and is left out of that point's statistics; a point no seed reached gives
    NaN. Percentiles as in numpy (Hyndman and Fan 1996, definition 7). The interquartile band
    (25, 75) is the default, as in Agarwal et al. (2021)'s curve plots of the median.
    """
    values = as_float_array(curves, "curve_band")
    if values.ndim != 2:
        raise ValueError(f"curve_band: curves must have shape (seeds, points), got {values.shape}")
    if values.size == 0:
        raise ValueError(f"curve_band: needs at least one seed and one point, got shape {values.shape}")
    if np.isinf(values).any():
        raise ValueError("curve_band: curves contain infinite values")
    if not (0 <= low <= high <= 100):
        raise ValueError(f"curve_band: need 0 <= low <= high <= 100, got low={low!r}, high={high!r}")
    reached = ~np.isnan(values).all(axis=0)
    median, lower, upper = (np.full(values.shape[1], np.nan) for _ in range(3))
    # Only points some seed reached are passed on, so numpy never warns about all-NaN slices.
    seen = values[:, reached]
    median[reached] = np.nanmedian(seen, axis=0)
    lower[reached], upper[reached] = np.nanpercentile(seen, [low, high], axis=0)
    return median, lower, upper
