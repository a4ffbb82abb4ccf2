"""Robust aggregates of a set of run scores.

Agarwal, Schwarzer, Castro, Courville and Bellemare (2021), "Deep Reinforcement Learning at
the Edge of the Statistical Precipice", NeurIPS, recommend the interquartile mean over the
plain mean (outlier-prone) and the median (high variance with few runs).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rvq.stats._checks import as_float_array, finite_sample, require_finite


def iqm(x: Any, *, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean as rliable computes it: ``scipy.stats.trim_mean(x, 0.25)``.

    Agarwal et al. (2021), Sec. 4; rliable's ``aggregate_iqm``. The ``n // 4`` smallest and
    ``n // 4`` largest values are dropped whole and the rest averaged, so for
    ``[40, 43, 44, 46, 50, 90]`` it is ``(43 + 44 + 46 + 50) / 4 = 45.75``. Users compare
    IQMs across papers, so rvq keeps rliable's definition rather than a mass-weighted one
    that counts the values straddling the quartiles in part.

    ``axis=None`` aggregates all values; an integer axis returns one IQM per remaining index
    (used by the bootstrap to evaluate many resamples at once).
    """
    values = as_float_array(x, "iqm")
    if axis is None:
        values = values.ravel()
        axis = -1
    values = np.moveaxis(values, axis, -1)
    require_finite(values, "iqm")
    n = values.shape[-1]
    # scipy's trim_mean cuts int(0.25 * n) values from each end; 0.25 * n is exact in floating point
    cut = n // 4
    result = np.sort(values, axis=-1)[..., cut:n - cut].mean(axis=-1)
    return float(result) if np.ndim(result) == 0 else result


def median_iqr(x: Any) -> tuple[float, float, float]:
    """``(median, 25th percentile, 75th percentile)`` of all values, linearly interpolated.

    Percentiles follow Hyndman and Fan (1996) definition 7, numpy's default.
    """
    values = as_float_array(x, "median_iqr").ravel()
    values = finite_sample(values, "median_iqr")
    q25, median, q75 = np.percentile(values, [25, 50, 75])
    return float(median), float(q25), float(q75)
