"""Percentile bootstrap confidence intervals, optionally stratified.

Efron and Tibshirani (1993), "An Introduction to the Bootstrap", ch. 13 (percentile
interval). The stratified variant resamples within each stratum (e.g. the runs of one task)
so that every resample keeps the design's stratum sizes, as in Agarwal et al. (2021).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from rvq.stats._checks import check_confidence, check_generator, check_resamples, finite_sample
from rvq.stats.aggregate import iqm

MIN_INTERVAL_SEEDS = 5
"""The fewest values a report gives an interval for. Below it a percentile bootstrap resamples a
handful of distinct samples (2 values have 3, 4 have 35), so its 95% interval is little more than
the values' range, and any interval-based verdict on it would read as a finding it is not."""

# Resample indices are drawn in blocks of about this many entries so that memory stays
# bounded for large samples. Fixed, so a seed always gives the same draws.
_BLOCK_ENTRIES = 1 << 20


def _strata_members(strata: Any, n: int, who: str) -> list[np.ndarray]:
    labels = np.asarray(strata)
    if labels.shape != (n,):
        raise ValueError(f"{who}: strata needs one label per sample ({n}), got shape {labels.shape}")
    _, codes = np.unique(labels, return_inverse=True)
    return [np.flatnonzero(codes == k) for k in range(codes.max() + 1)]


def resample_indices(
    n: int, *, rng: np.random.Generator, n_resamples: int, strata: Any = None
) -> Iterator[np.ndarray]:
    """Blocks of bootstrap index rows, shape ``(rows, n)``, ``n_resamples`` rows in all.

    With ``strata``, position ``j`` of every row is drawn from the members of sample ``j``'s
    stratum, so each row holds exactly as many samples of each stratum as the data.
    """
    members = None if strata is None else _strata_members(strata, n, "bootstrap")
    rows_per_block = max(1, _BLOCK_ENTRIES // max(n, 1))
    remaining = n_resamples
    while remaining > 0:
        rows = min(rows_per_block, remaining)
        remaining -= rows
        if members is None:
            yield rng.integers(0, n, size=(rows, n))
            continue
        block = np.empty((rows, n), dtype=np.intp)
        for group in members:
            block[:, group] = group[rng.integers(0, len(group), size=(rows, len(group)))]
        yield block


def _takes_axis(statistic: Callable[..., Any]) -> bool:
    try:
        return "axis" in inspect.signature(statistic).parameters
    except (TypeError, ValueError):
        return False


def _replicates(statistic: Callable[..., Any], resampled: np.ndarray) -> np.ndarray:
    if _takes_axis(statistic):
        out = np.asarray(statistic(resampled, axis=-1), dtype=float)
        if out.shape != resampled.shape[:1]:
            raise ValueError(f"bootstrap_ci: statistic(x, axis=-1) must give one number per resample, got shape {out.shape}")
        return out
    return np.array([float(statistic(row)) for row in resampled])


def bootstrap_ci(
    samples: Any,
    statistic: Callable[..., Any] = iqm,
    *,
    rng: np.random.Generator,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    strata: Any = None,
) -> tuple[float, float, float]:
    """``(statistic(samples), low, high)``: a percentile bootstrap confidence interval.

    Efron and Tibshirani (1993), ch. 13: the interval's ends are the ``(1 - confidence) / 2``
    and ``(1 + confidence) / 2`` quantiles of the statistic over ``n_resamples`` resamples
    drawn with replacement. ``strata`` (one label per sample) resamples within each stratum
    (Agarwal et al. 2021). A ``statistic`` accepting an ``axis`` keyword (``np.mean``,
    ``np.median``, :func:`iqm`) is evaluated on a block of resamples at once; others once per
    resample. The draws depend only on ``rng``, so a seeded Generator gives the same interval.
    """
    values = finite_sample(samples, "bootstrap_ci")
    check_generator(rng, "bootstrap_ci")
    check_resamples(n_resamples, "bootstrap_ci")
    check_confidence(confidence, "bootstrap_ci")
    point = float(statistic(values))
    replicates = np.concatenate([
        _replicates(statistic, values[block])
        for block in resample_indices(len(values), rng=rng, n_resamples=n_resamples, strata=strata)
    ])
    low, high = np.quantile(replicates, [(1 - confidence) / 2, (1 + confidence) / 2])
    return point, float(low), float(high)
