"""Input checks shared by the statistics: one-line ``ValueError`` messages naming the caller."""

from __future__ import annotations

from typing import Any

import numpy as np


def as_float_array(x: Any, who: str) -> np.ndarray:
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{who}: expected an array of numbers, got {type(x).__name__}") from None


def finite_sample(x: Any, who: str) -> np.ndarray:
    """``x`` as a non-empty 1-D float array without NaN or infinities."""
    values = as_float_array(x, who)
    if values.ndim != 1:
        raise ValueError(f"{who}: expected a 1-D sample, got shape {values.shape}")
    require_finite(values, who)
    return values


def require_finite(values: np.ndarray, who: str) -> None:
    if values.size == 0:
        raise ValueError(f"{who}: needs at least one value, got an empty array")
    if not np.isfinite(values).all():
        raise ValueError(f"{who}: input contains NaN or infinite values")


def check_confidence(confidence: float, who: str) -> None:
    if not (isinstance(confidence, (int, float)) and 0 < confidence < 1):
        raise ValueError(f"{who}: confidence must lie in (0, 1), got {confidence!r}")


def check_resamples(n_resamples: int, who: str) -> None:
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, (int, np.integer)) or n_resamples < 1:
        raise ValueError(f"{who}: n_resamples must be a positive integer, got {n_resamples!r}")


def check_generator(rng: Any, who: str) -> None:
    # A seed or the legacy RandomState would make results depend on hidden global state or
    # a different stream; rvq passes explicit Generators everywhere.
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"{who}: rng must be a numpy.random.Generator, got {type(rng).__name__}")
