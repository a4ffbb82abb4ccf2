"""Robust aggregates of a set of run scores.

Agarwal, Schwarzer, Castro, Courville and Bellemare (2021), "Deep Reinforcement Learning at
the Edge of the Statistical Precipice", NeurIPS, recommend the interquartile mean over the
plain mean (outlier-prone) and the median (high variance with few runs).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rvq.stats._checks import as_float_array, finite_sample, require_finite


def _middle_half_weights(n: int) -> np.ndarray:
    # Sorted sample i holds the probability mass [i/n, (i+1)/n); its weight is the part of
    # that mass inside [1/4, 3/4]. Scaled by 4n the bounds are integers, so the weights are
    # exact and sum to one without rounding drift.
    starts = 4 * np.arange(n)
    overlap = np.clip(np.minimum(starts + 4, 3 * n) - np.maximum(starts, n), 0, None)
    return overlap / (2.0 * n)


def iqm(x: Any, *, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean: the mean of the middle 50% of the sample's probability mass.

    Agarwal et al. (2021), Sec. 4. Each of the ``n`` sorted values carries mass ``1/n``; the
    values straddling the 25th and 75th percentiles count with the fraction of their mass
    that lies inside, e.g. for ``n = 10`` the 3rd and 8th smallest values count half. When
    ``n`` is a multiple of 4 this equals ``scipy.stats.trim_mean(x, 0.25)``, which otherwise
    drops ``floor(n / 4)`` whole values from each end.

    ``axis=None`` aggregates all values; an integer axis returns one IQM per remaining index
    (used by the bootstrap to evaluate many resamples at once).
    """
    values = as_float_array(x, "iqm")
    if axis is None:
        values = values.ravel()
        axis = -1
    values = np.moveaxis(values, axis, -1)
    require_finite(values, "iqm")
    weights = _middle_half_weights(values.shape[-1])
    result = np.sort(values, axis=-1) @ weights
    return float(result) if np.ndim(result) == 0 else result


def median_iqr(x: Any) -> tuple[float, float, float]:
    """``(median, 25th percentile, 75th percentile)`` of all values, linearly interpolated.

    Percentiles follow Hyndman and Fan (1996) definition 7, numpy's default.
    """
    values = as_float_array(x, "median_iqr").ravel()
    values = finite_sample(values, "median_iqr")
    q25, median, q75 = np.percentile(values, [25, 50, 75])
    return float(median), float(q25), float(q75)
