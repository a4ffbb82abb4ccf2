"""The stochastic recording real-valued (SRRV) unit, eq. (16) and its two phases (eq. 22).

Unlike the SRV unit, which follows the reinforcement with an LMS rule and can drift away
from a good action it once found, the SRRV unit *records* the best action seen so far
(``mu``) together with the reinforcement it earned (``r_max``), and a recursive ``v`` sets
the exploration width through sigma = 1 - sigmoid(v).
"""

from __future__ import annotations

import math
from typing import NamedTuple


class SRRVState(NamedTuple):
    """The recorded triple of one unit: best action, its reinforcement, and v."""

    mu: float
    r_max: float
    v: float


def srrv_sigma(v: float) -> float:
    """sigma = 1 - 1 / (1 + exp(-v)), eq. (16) (and eq. 18 for the RVQ unit).

    Written as 1 / (1 + exp(v)), the same number without the cancellation of 1 - (1 - e)
    when v is very negative; the exponent is clamped so it cannot overflow.
    """
    return 1.0 / (1.0 + math.exp(min(700.0, v)))


def srrv_update(
    state: SRRVState, action: float, r: float, alpha: float, beta: float, r_max_decay: float = 0.0
) -> SRRVState:
    """One update of the SRRV unit after trying ``action`` and receiving ``r``.

    Phase 1 (r > r_max, a better solution):
        v <- v + alpha |r - r_max| - beta |action - mu|;  mu <- action;  r_max <- r
    Phase 2 (otherwise):
        v <- v + alpha |r - r_max|

    ``alpha`` is the convergence rate and ``beta`` the divergence rate (the paper writes
    alpha for both this and the Q-learning rate). A unit that has never been tried has
    ``r_max = -inf``: its first trial is recorded as the best so far and leaves v as it
    is, since |r - r_max| would be infinite.

    ``r_max_decay`` (0 in the paper) is rvq's remedy for a stale record: when the
    reinforcement is a moving value estimate, a phase-2 step pulls r_max toward r by this
    fraction, so a record measured against old values can be beaten again.
    """
    mu, r_max, v = state
    if r_max == -math.inf:
        return SRRVState(action, r, v)
    gap = abs(r - r_max)
    if r > r_max:
        return SRRVState(action, r, v + alpha * gap - beta * abs(action - mu))
    return SRRVState(mu, r_max - r_max_decay * (r_max - r), v + alpha * gap)
