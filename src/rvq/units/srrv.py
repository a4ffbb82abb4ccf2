"""The stochastic recording real-valued (SRRV) unit, eq. (16) and its two phases (eq. 22).

Unlike the SRV unit, which follows the reinforcement with an LMS rule and can drift away
from a good action it once found, the SRRV unit *records* the best action seen so far
(``mu``) together with the reinforcement it earned (``r_max``), and a recursive ``v`` sets
the exploration width through sigma = 1 - sigmoid(v).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.rule import rule


class SRRVState(NamedTuple):
    """The recorded triple of one unit: best action, its reinforcement, and v."""

    mu: float
    r_max: float
    v: float


@rule(reach="called")
def srrv_sigma(v: float) -> float:
    """sigma = 1 - 1 / (1 + exp(-v)), eq. (16) (and eq. 18 for the RVQ unit).

    Written as 1 / (1 + exp(v)), the same number without the cancellation of 1 - (1 - e)
    when v is very negative; the exponent is clamped so it cannot overflow. Below -40,
    exp(v) < 2**-54 and 1 + exp(v) rounds to 1.0, so the answer is 1.0 to the bit without
    calling exp (whose slow path a converged unit's large v would hit every step).
    """
    if v < -40.0:
        return 1.0
    return 1.0 / (1.0 + math.exp(min(700.0, v)))


@rule
def srrv_learn(mu: np.ndarray, v: np.ndarray, r_max: float, action: np.ndarray, r: float, alpha: float,
               beta: float, r_max_decay: float, r_max_refresh: float, record_step: float = 1.0) -> float:
    """One update of an SRRV unit after trying ``action`` and receiving ``r``; returns the new r_max.

    ``mu`` and ``v`` hold one entry per action dimension and are updated in place.

    Phase 1 (r > r_max, a better solution), eq. (22):
        v <- v + (alpha |r - r_max| - beta |action - mu|);  mu <- action;  r_max <- r
    Phase 2 (otherwise):
        v <- v + alpha |r - r_max|

    ``alpha`` is the convergence rate and ``beta`` the divergence rate (the paper writes
    alpha for both this and the Q-learning rate). A unit that has never been tried has
    ``r_max = -inf``: its first trial is recorded as the best so far and leaves v as it
    is, since |r - r_max| would be infinite.

    Two remedies for a stale record, both 0 in the paper, for when the reinforcement is a
    moving value estimate: ``r_max_decay`` pulls r_max toward a worse r by that fraction;
    ``r_max_refresh`` re-measures the record, r_max <- r, when the worse trial lies within
    that distance of the recorded action (the largest over dimensions).

    ``record_step`` (1 in the paper) is how far a better trial moves the record:
    mu <- mu + record_step (action - mu) and r_max <- r_max + record_step (r - r_max). When r is
    noisy (a trial's reinforcement depends on more than its action), jumping to every better
    trial keeps the luckiest one; a step below 1 makes the record an average of the trials
    that beat it, which leans toward the actions that beat it most often.
    """
    d = action.shape[0]
    if r_max == -math.inf:
        for j in range(d):
            mu[j] = action[j]
        return r
    gap = abs(r - r_max)
    if r > r_max:
        jump = record_step >= 1.0  # the paper's rule exactly: mu + (a - mu) need not round to a
        for j in range(d):
            v[j] += alpha * gap - beta * abs(action[j] - mu[j])
            mu[j] = action[j] if jump else mu[j] + record_step * (action[j] - mu[j])
        return r if jump else r_max + record_step * (r - r_max)
    distance = 0.0
    for j in range(d):
        v[j] += alpha * gap
        distance = max(distance, abs(action[j] - mu[j]))
    if r_max_refresh > 0.0 and distance <= r_max_refresh:
        return r
    return r_max - r_max_decay * (r_max - r)


@rule
def gate_learn(gate: np.ndarray, mu: np.ndarray, offset: np.ndarray, r: float, step: float) -> None:
    """A trial's reinforcement ``r`` joins the running mean of where it was tried, into ``gate``.

    ``gate[0]`` is the mean r of the trials at the command's centre (offset 0), ``gate[1]`` of those at
    the record ``mu`` (the record before this trial's update): each moves by ``step`` times its error,
    and the first trial sets it (-inf: never tried there). A trial anywhere else leaves both; one at a
    record that sits on the centre counts for both. The record's mean follows the record as it moves,
    so a record that jumped to a lucky trial keeps the mean of the record it left until re-measured.
    """
    at_centre, at_record = True, True
    for j in range(offset.shape[0]):
        at_centre = at_centre and offset[j] == 0.0
        at_record = at_record and offset[j] == mu[j]
    if at_centre:
        gate[0] = r if gate[0] == -math.inf else gate[0] + step * (r - gate[0])
    if at_record:
        gate[1] = r if gate[1] == -math.inf else gate[1] + step * (r - gate[1])


@rule
def record_beats_centre(gate: np.ndarray) -> bool:
    """Whether the greedy policy may act at the record: both were tried and the record's mean r is higher."""
    return gate[0] > -math.inf and gate[1] > gate[0]


def srrv_update(state: SRRVState, action: float, r: float, alpha: float, beta: float, r_max_decay: float = 0.0,
                r_max_refresh: float = 0.0, record_step: float = 1.0) -> SRRVState:
    """:func:`srrv_learn` for a lone unit with a one-dimensional action, as a new state."""
    mu, v = np.array([state.mu]), np.array([state.v])
    r_max = srrv_learn(mu, v, state.r_max, np.array([action]), r, alpha, beta, r_max_decay, r_max_refresh,
                       record_step)
    return SRRVState(float(mu[0]), float(r_max), float(v[0]))
