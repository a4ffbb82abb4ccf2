"""The sojourn-time (semi-Markov) Q update: the paper's Section V proposal (its ref. [10]).

With aggregated states, one cell holds the agent for several steps while its command is
kept. Eq. (20) bootstraps each of those steps from the same cell's value, so the cell's Q
mostly learns from itself. Here Q learns once per sojourn instead: when the cell changes,
the command changes, or the episode terminates, the (entry state, command) of the sojourn
moves toward the discounted reward gathered over its tau steps plus gamma^tau V(x'):

    Q(x_0, a) <- Q(x_0, a) + alpha (r_1 + gamma r_2 + ... + gamma^(tau-1) r_tau + gamma^tau V(x') - Q(x_0, a))

(Q over memberships spreads the error along x_0's memberships, as eq. 20 does). The open
sojourn lives in the workspace, as per-episode memory: a new episode (reset_greedy_memory)
drops it (rvq.units.qlearning.reset_greedy_memory clears OPEN), so a sojourn cut by a time limit is not learnt from.
"""

from __future__ import annotations

from rvq.rule import rule
from rvq.units.numerics import copy_into
from rvq.units.qlearning import learn_q_toward

OPEN, HOME, COMMAND = 0, 1, 2
"""Positions in Workspace.sojourn_memory."""
GATHERED, DISCOUNT = 0, 1
"""Positions in Workspace.sojourn_sums: the discounted reward so far, and gamma^tau."""


@rule(reach="called")
def sojourn_learn(p, tables, ws, home, indices, weights, command, reward, next_home, next_indices, next_weights,
                  terminated):
    """Add one transition to the open sojourn, and learn from the sojourn when it ends."""
    memory, sums = ws.sojourn_memory, ws.sojourn_sums
    n = indices.shape[0]
    if memory[OPEN] == 1 and (memory[HOME] != home or memory[COMMAND] != command):
        # a new decision inside the cell (or a step that did not follow on): the sojourn ended at x
        learn_q_toward(p, tables, memory[HOME], ws.sojourn_indices, ws.sojourn_weights, memory[COMMAND],
                       sums[GATHERED], sums[DISCOUNT], home, indices, weights, False, ws)
        memory[OPEN] = 0
    if memory[OPEN] == 0:
        memory[OPEN], memory[HOME], memory[COMMAND] = 1, home, command
        copy_into(ws.sojourn_indices, indices, n)
        copy_into(ws.sojourn_weights, weights, n)
        sums[GATHERED], sums[DISCOUNT] = 0.0, 1.0
    sums[GATHERED] += sums[DISCOUNT] * reward
    sums[DISCOUNT] *= p.gamma
    if terminated or next_home != home:
        learn_q_toward(p, tables, home, ws.sojourn_indices, ws.sojourn_weights, command, sums[GATHERED],
                       sums[DISCOUNT], next_home, next_indices, next_weights, terminated, ws)
        memory[OPEN] = 0

