"""A confidence interval for a rate: how often something happened in ``n`` independent tries.

Wilson (1927), "Probable inference, the law of succession, and statistical inference", JASA
22: the score interval, which stays inside [0, 1] and keeps its coverage near 0 and 1, where
the normal approximation's interval does not (Brown, Cai and DasGupta 2001).
"""

from __future__ import annotations

import math
from statistics import NormalDist


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """``(low, high)``: the Wilson score interval of the rate ``successes / n``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"wilson_interval: n must be a positive integer, got {n!r}")
    if isinstance(successes, bool) or not isinstance(successes, int) or not 0 <= successes <= n:
        raise ValueError(f"wilson_interval: successes must be an integer in [0, {n}], got {successes!r}")
    if not (isinstance(confidence, (int, float)) and 0 < confidence < 1):
        raise ValueError(f"wilson_interval: confidence must lie in (0, 1), got {confidence!r}")
    z = NormalDist().inv_cdf((1 + confidence) / 2)
    rate = successes / n
    centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n))
    # at 0 and n the interval's end is the bound itself, which the arithmetic misses by a rounding
    return (0.0 if successes == 0 else centre - half), (1.0 if successes == n else centre + half)
