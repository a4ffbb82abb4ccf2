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


# Resamples are scored in blocks of about this many value counts, so memory stays bounded.
_BLOCK_ENTRIES = 1 << 20


def _replicates(xs: np.ndarray, ys: np.ndarray, rng: np.random.Generator, n_resamples: int) -> np.ndarray:
    """``_improvement`` of each bootstrap resample, bit for bit, from one pass over value counts.

    The draws are the per-resample pair of ``rng.integers`` calls (x's indices, then y's), so
    a seed gives the intervals it always gave. A resample only repeats the data's values, so
    it is scored on the sorted distinct values: twice its wins are
    sum_u count_x(u) * (2 * count_y(below u) + count_y(u)), an integer, and halving it in the
    final division rounds exactly as ``_improvement``'s half-integer sum does.
    """
    n, m = len(xs), len(ys)
    distinct, codes = np.unique(np.concatenate([xs, ys]), return_inverse=True)
    k = len(distinct)
    x_codes, y_codes = codes[:n], codes[n:]
    rows = max(1, _BLOCK_ENTRIES // (n + m + 2 * k))
    out = np.empty(n_resamples)
    for start in range(0, n_resamples, rows):
        count = min(rows, n_resamples - start)
        drawn_x, drawn_y = np.empty((count, n), dtype=np.intp), np.empty((count, m), dtype=np.intp)
        for r in range(count):
            drawn_x[r] = rng.integers(0, n, size=n)
            drawn_y[r] = rng.integers(0, m, size=m)
        offsets = (k * np.arange(count))[:, None]
        count_x = np.bincount((x_codes[drawn_x] + offsets).ravel(), minlength=count * k).reshape(count, k)
        count_y = np.bincount((y_codes[drawn_y] + offsets).ravel(), minlength=count * k).reshape(count, k)
        below = np.cumsum(count_y, axis=1) - count_y
        doubled_wins = (count_x * (2 * below + count_y)).sum(axis=1)
        out[start:start + count] = doubled_wins / (2 * n * m)
    return out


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
    replicates = _replicates(xs, ys, rng, n_resamples)
    low, high = np.quantile(replicates, [(1 - confidence) / 2, (1 + confidence) / 2])
    return point, float(low), float(high)
