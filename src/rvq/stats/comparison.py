"""Probability of improvement between two sets of runs.

Agarwal et al. (2021), Sec. 4: P(X > Y) for a score X of one algorithm and Y of another,
estimated by the Mann-Whitney U statistic (Mann and Whitney 1947) divided by ``n * m``, with
ties counting one half.
"""

from __future__ import annotations

from typing import Any, overload

import numpy as np

from rvq.stats._checks import check_confidence, check_generator, check_resamples, finite_sample


def _improvement(x: np.ndarray, y: np.ndarray) -> float:
    # Counting y below / tied with each x through a sorted y is O((n + m) log m) instead of
    # comparing all n * m pairs.
    sorted_y = np.sort(y)
    below = np.searchsorted(sorted_y, x, side="left")
    not_above = np.searchsorted(sorted_y, x, side="right")
    wins = below.sum() + 0.5 * (not_above - below).sum()
    return float(wins) / (len(x) * len(y))


@overload
def probability_of_improvement(x: Any, y: Any) -> float: ...


@overload
def probability_of_improvement(
    x: Any, y: Any, *, rng: np.random.Generator, n_resamples: int = ..., confidence: float = ...
) -> tuple[float, float, float]: ...


def probability_of_improvement(
    x: Any,
    y: Any,
    *,
    rng: np.random.Generator | None = None,
    n_resamples: int = 2000,
    confidence: float = 0.95,
) -> float | tuple[float, float, float]:
    """P(X > Y) + 0.5 P(X = Y) over all pairs of a score of ``x`` and a score of ``y``.

    Equals ``U / (n m)`` with ``U`` the Mann-Whitney statistic of ``x`` (Agarwal et al. 2021).
    Without ``rng`` returns the estimate; with ``rng`` returns ``(estimate, low, high)``, a
    percentile bootstrap interval (Efron and Tibshirani 1993) that resamples ``x`` and ``y``
    independently, since the two sets of runs are independent.
    """
    xs = finite_sample(x, "probability_of_improvement")
    ys = finite_sample(y, "probability_of_improvement")
    point = _improvement(xs, ys)
    if rng is None:
        return point
    check_generator(rng, "probability_of_improvement")
    check_resamples(n_resamples, "probability_of_improvement")
    check_confidence(confidence, "probability_of_improvement")
    replicates = np.empty(n_resamples)
    for b in range(n_resamples):
        resampled_x = xs[rng.integers(0, len(xs), size=len(xs))]
        resampled_y = ys[rng.integers(0, len(ys), size=len(ys))]
        replicates[b] = _improvement(resampled_x, resampled_y)
    low, high = np.quantile(replicates, [(1 - confidence) / 2, (1 + confidence) / 2])
    return point, float(low), float(high)
