"""Watkins's Q(lambda) over the FCMAC's memberships, with replacing traces kept as a sparse list.

An eligibility trace e(i, c) says how much of the current TD error cell i's Q value for
command c takes. Only the entries touched in the last few steps are non-zero, so they are
kept as a list of live (cell, command, value) entries in the Workspace (per-episode memory,
as the greedy record is), and a step costs the list's length, not the table's size
(Sutton and Barto, 2nd ed., sections 12.7 and 12.10).

One transition (x, a, r, x'):

1. Watkins's cut: when a was not greedy at x (by Q before this update), every trace is
   dropped: what follows an exploratory command says nothing of the greedy policy before it.
2. Replacing traces: each active cell i of x gets e(i, a) = max(e(i, a), b_i(x)).
3. delta = r + gamma V(x') - Q(x, a), with V(x') = 0 at a terminal state, and every live
   entry moves: Q(i, c) += alpha delta e(i, c), divided with the normalised step by
   max_k e_k * sum_i b_i(x), the largest live trace times x's total membership. A state y
   moves by the step times sum_k b_k(y) e_k, which is at most that product (every state's
   memberships have the same total), so no state's Q moves by more than alpha delta: the
   bound eq. (20)'s normalised one-step update gives Q(x, a). Dividing by sum_i b_i(x) e_i
   instead, as the one-step step's sum_i b_i^2 generalises, moves Q(x, a) by exactly alpha
   delta but a state on an earlier cell of large trace by up to max_k e_k / sum_i b_i e_i
   times that: with 2^6 corners of small membership (a 6-D observation) tens of times, at
   every step of the trace, and the acrobot's Q diverged under it (docs/gym.md).
4. Every trace decays by gamma lambda, and one that falls below ``trace_cutoff`` is dropped;
   a terminal state drops them all, and so does a new episode (qlearning.reset_greedy_memory).

At lambda = 0 the agent takes the one-step update (rvq.units.qlearning.learn_q), bit for bit.
The refinement units are not traced: each SRRV or SRV unit learns from its own step's
reinforcement (rvq.units.learner.learn_units), and the trace carries only Q.
"""

from __future__ import annotations

import math

import numpy as np

from rvq.rule import rule
from rvq.units.numerics import largest, pairwise_sum
from rvq.units.qlearning import NORMALISED_STEP, q_row, row_value

MAX_TRACE_STEPS = 1000
"""The most steps a trace is kept alive for the list's size, whatever gamma lambda and the cutoff say."""


def trace_capacity(trace_lambda: float, gamma: float, cutoff: float, n_active: int) -> int:
    """How many live entries the list holds: each step adds at most ``n_active``, and an entry added
    with a value of at most 1 falls below ``cutoff`` after log(cutoff) / log(gamma lambda) steps. 0 without traces."""
    if trace_lambda <= 0.0:
        return 0
    decay = gamma * trace_lambda
    steps = MAX_TRACE_STEPS if decay >= 1.0 else min(MAX_TRACE_STEPS, math.ceil(math.log(cutoff) / math.log(decay)))
    return n_active * (steps + 1)


def traces_buffer(capacity: int) -> np.ndarray:
    """The live list of ``capacity`` entries: (1 + capacity, 3) float64, row 0 holding [count, 0, 0] and
    rows 1 to count the entries (cell, command, value). One array, not four: every rule that takes the
    Workspace is handed each of its arrays, and so pays for each one at every call."""
    return np.zeros((1 + capacity, 3))


@rule
def add_trace(ws, row, col, value):
    """e(row, col) = max(e(row, col), value) in the live list; returns the entry's trace after it (0 for a
    zero membership). A new entry is appended, or takes the place of the smallest one when the list is
    full (only a lambda raised after the agent was built fills it)."""
    t = ws.traces
    capacity = t.shape[0] - 1
    if value <= 0.0 or capacity == 0:
        return 0.0
    count = int(t[0, 0])
    r, c = float(row), float(col)
    for k in range(1, count + 1):
        if t[k, 0] == r and t[k, 1] == c:
            if value > t[k, 2]:
                t[k, 2] = value
            return t[k, 2]
    slot = count + 1
    if count < capacity:
        t[0, 0] = count + 1
    else:
        slot = 1
        for k in range(2, count + 1):
            if t[k, 2] < t[slot, 2]:
                slot = k
        if t[slot, 2] >= value:
            return 0.0
    t[slot, 0] = r
    t[slot, 1] = c
    t[slot, 2] = value
    return value


@rule
def bounded_norm(ws, weights, n):
    """The normalised step's divisor (the module's step 3): the largest live trace times sum_i b_i(x)."""
    t = ws.traces
    top = 0.0
    for k in range(1, int(t[0, 0]) + 1):
        if t[k, 2] > top:
            top = t[k, 2]
    return top * pairwise_sum(weights, n)


@rule(reach="called")
def learn_q_traced(p, tables, home, indices, weights, command, reward, next_home, next_indices, next_weights,
                   terminated, ws):
    """Eq. (20)'s error for (x, command), spread over every live trace (the module's steps 1-4)."""
    q = tables.q
    q_row(p, tables, home, indices, weights, ws)
    q_here = ws.q_row[command]
    t = ws.traces
    if q_here < largest(ws.q_row, ws.q_row.shape[0]):
        t[0, 0] = 0.0
    n = indices.shape[0]
    for i in range(n):
        add_trace(ws, indices[i], command, weights[i])
    norm = bounded_norm(ws, weights, n)
    v_next = 0.0
    if not terminated:
        q_row(p, tables, next_home, next_indices, next_weights, ws)
        v_next = row_value(p, ws.q_row, ws)
    step = p.alpha * (reward + p.gamma * v_next - q_here)
    if p.q_step == NORMALISED_STEP and norm > 0.0:
        step /= norm
    count = int(t[0, 0])
    for k in range(1, count + 1):
        q[int(t[k, 0]), int(t[k, 1])] += step * t[k, 2]
    if terminated:
        t[0, 0] = 0.0
        return
    decay = p.gamma * p.trace_lambda
    kept = 0
    for k in range(1, count + 1):
        value = t[k, 2] * decay
        if value >= p.trace_cutoff:
            kept += 1
            t[kept, 0] = t[k, 0]
            t[kept, 1] = t[k, 1]
            t[kept, 2] = value
    t[0, 0] = kept
