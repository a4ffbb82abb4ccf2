"""Verdicts on the paper's claims, each tied to a confidence interval rvq computes.

A comparative claim ("A takes fewer steps than B") is judged on the probability of
improvement P(A better than B) over seeds (Agarwal et al. 2021) and its 95% bootstrap
interval: no effect is 0.5, the paper's effect lies above it. The claim is reproduced only
when the interval lies wholly above 0.5 (its lower end is above 0.5), and not reproduced only
when it lies wholly below (its upper end is below 0.5: the other agent does better);
otherwise, an interval that holds 0.5 or touches it, the budget did not decide it, and the
report says so with the interval. Under ``MIN_INTERVAL_SEEDS`` seeds on either side there is
no interval to read, so no verdict either: the estimate alone, marked too few seeds. The rule
is symmetric: ties make no verdict either way, so two identical agents come out decisive,
either way, at about the interval's error rate (``python -m rvq.report.false_positives``
measures it; docs/reproduction.md gives the table).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from rvq.stats import MIN_INTERVAL_SEEDS, probability_of_improvement

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
INCONCLUSIVE = "inconclusive at this budget"
TOO_FEW = "too few seeds to judge"

RULE = ("each verdict rests on P(improvement), the chance that a seed of one agent does better than a seed of "
        "the other (ties half), with its 95% bootstrap interval over seeds: reproduced only when the interval lies "
        "above 0.5 (no effect), not reproduced only when it lies below 0.5, otherwise (an interval that holds or "
        f"touches 0.5, as ties do) inconclusive at this budget. Under {MIN_INTERVAL_SEEDS} seeds a side there is no "
        "interval, only the estimate, and no verdict ('too few seeds to judge'). Where a claim cannot be judged, "
        "the table says why.")
"""The rule as the report states it."""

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
        if self.verdict == TOO_FEW:
            return f"{self.p:.2f} (no interval under {MIN_INTERVAL_SEEDS} seeds)"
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
    if high < 0.5:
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
    if min(len(x), len(y)) < MIN_INTERVAL_SEEDS:
        return Verdict(TOO_FEW, p, math.nan, math.nan)
    return Verdict(judge(low, high), p, low, high)
