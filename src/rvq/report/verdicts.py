"""Verdicts on the paper's claims, each tied to a confidence interval rvq computes.

A comparative claim ("A takes fewer steps than B") is judged on the probability of
improvement P(A better than B) over seeds (Agarwal et al. 2021) and its 95% bootstrap
interval: no effect is 0.5, the paper's effect lies above it. The claim is reproduced only
when the interval excludes no effect (its lower end is above 0.5); not reproduced when it
excludes the paper's effect (its upper end is at most 0.5, so ties count against the claim);
otherwise the budget did not decide it, and the report says so with the interval.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from rvq.stats import probability_of_improvement

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
INCONCLUSIVE = "inconclusive at this budget"

FAILED = 1e9
"""A seed that never got there counts as later / longer than any seed that did."""


@dataclass(frozen=True)
class Verdict:
    verdict: str
    p: float
    low: float
    high: float

    @property
    def estimate(self) -> str:
        return f"{self.p:.2f} [{self.low:.2f}, {self.high:.2f}]"

    @property
    def interval(self) -> str:
        return f"P(improvement) {self.estimate}"

    @property
    def marked(self) -> str:
        """The verdict as the report's table shows it: anything but reproduced in bold."""
        return self.verdict if self.verdict == REPRODUCED else f"**{self.verdict}**"


def judge(low: float, high: float) -> str:
    """The verdict of a 95% interval of P(improvement), whose no-effect value is 0.5."""
    if low > 0.5:
        return REPRODUCED
    if high <= 0.5:
        return NOT_REPRODUCED
    return INCONCLUSIVE


def _costs(values: Iterable[float | None]) -> list[float]:
    return [FAILED if v is None or not np.isfinite(v) else float(v) for v in values]


def fewer(a: Sequence[float | None], b: Sequence[float | None], *, seed: int = 0) -> Verdict:
    """Does ``a`` (per-seed steps, episodes, ...) come out lower than ``b``? ``None``/NaN: failed."""
    x = [-v for v in _costs(a)]
    y = [-v for v in _costs(b)]
    return _verdict(x, y, seed)


def higher(a: Sequence[float], b: Sequence[float], *, seed: int = 0) -> Verdict:
    """Does ``a`` (per-seed scores, e.g. 0/1 successes) come out higher than ``b``?"""
    return _verdict([float(v) for v in a], [float(v) for v in b], seed)


def _verdict(x: list[float], y: list[float], seed: int) -> Verdict:
    p, low, high = probability_of_improvement(x, y, rng=np.random.default_rng(seed))
    return Verdict(judge(low, high), p, low, high)


def combine(verdicts: Sequence[Verdict]) -> str:
    """A claim made of parts: reproduced when every part is, not reproduced when any part is not."""
    kinds = {v.verdict for v in verdicts}
    if kinds == {REPRODUCED}:
        return REPRODUCED
    if NOT_REPRODUCED in kinds:
        return NOT_REPRODUCED
    return INCONCLUSIVE
