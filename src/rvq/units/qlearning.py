"""Q-learning over aggregated states, eq. (20), its state values and its command choices.

Rows of Q are FCMAC features (cells), columns are commands. Q(x, .) is the home cell's
row (the paper's literal table) or the FCMAC-weighted sum of the active cells' rows. The
functions take the learner's parameters ``p``, tables and workspace as documented in
rvq.units.learner, and write into the workspace's buffers instead of allocating: the
readable agents call them as they are and the compiled engine compiles these same
functions (rvq.compiled.rules).
"""

from __future__ import annotations

from typing import Literal

import math

import numpy as np

from rvq.rule import rule
from rvq.units.numerics import (copy_into, draw_index, largest, pairwise_sum, pairwise_sum4, weighted_column_gathered,
                                weighted_rows_gathered, weighted_sum_gathered)

# Each option a config names by word (CommandAgentConfig's field of the same name) and a step reads as
# the number its code table gives, declared together so that the two cannot drift apart.
Exploration = Literal["epsilon", "boltzmann"]
EPSILON, BOLTZMANN = 0, 1
EXPLORATION_CODES = {"epsilon": EPSILON, "boltzmann": BOLTZMANN}
"""p.exploration: how the behaviour policy picks a command."""
Target = Literal["greedy", "behaviour"]
GREEDY_TARGET, BEHAVIOUR_TARGET = 0, 1
TARGET_CODES = {"greedy": GREEDY_TARGET, "behaviour": BEHAVIOUR_TARGET}
"""p.target: V(X) of eqs. (20)-(21) under the greedy or the behaviour policy."""
QFeatures = Literal["cell", "fcmac"]
CELL, FCMAC = 0, 1
Q_FEATURES_CODES = {"cell": CELL, "fcmac": FCMAC}
"""p.q_features: Q over the home cell or over the memberships."""
QStep = Literal["lms", "normalised"]
LMS_STEP, NORMALISED_STEP = 0, 1
Q_STEP_CODES = {"lms": LMS_STEP, "normalised": NORMALISED_STEP}
"""p.q_step: how eq. (20)'s error is spread over the memberships."""
StuckTarget = Literal["bellman", "switch", "repeat"]
BELLMAN, SWITCH, REPEAT = 0, 1, 2
STUCK_TARGET_CODES = {"bellman": BELLMAN, "switch": SWITCH, "repeat": REPEAT}
"""p.stuck_target: how eq. (20) values the next state of a step that left the observation unchanged."""


@rule(reach="called")
def q_update(q_sa: float, r: float, v_next: float, alpha: float, gamma: float) -> float:
    """Q(X, a) <- (1 - alpha) Q(X, a) + alpha (r + gamma V(X')), eq. (20), as Q + alpha (target - Q)."""
    return q_sa + alpha * ((r + gamma * v_next) - q_sa)


@rule(reach="called")
def boltzmann_value(row, best, temperature, z, zq):
    """sum_a pi(a) Q(a) under the Boltzmann policy, pi(a) ~ exp((Q(a) - best) / temperature)."""
    k = row.shape[0]
    for a in range(k):
        z[a] = math.exp((row[a] - best) / temperature)
        zq[a] = z[a] * row[a]
    return pairwise_sum(zq, k) / pairwise_sum(z, k)


@rule
def row_value(p, row, ws):
    """V(X) = sum_a pi(X, a) Q(X, a) of one row of Q under the target policy (eqs. 20-21).

    The greedy target is the row's maximum; the behaviour target weighs the row by the
    epsilon-greedy or Boltzmann policy that explores.
    """
    k = row.shape[0]
    best = largest(row, k)
    if p.target == GREEDY_TARGET:
        return best
    if p.exploration == EPSILON:
        return (1.0 - p.epsilon) * best + p.epsilon * (pairwise_sum(row, k) / k)
    return boltzmann_value(row, best, p.temperature, ws.boltzmann, ws.boltzmann_q)


@rule
def q_row(p, tables, home, indices, weights, ws):
    """Q(x, .) into ws.q_row: the home cell's row, or the FCMAC-weighted rows.

    (Rules write arrays into the workspace rather than return them: compiled code that
    runs without reference counting may return only arrays it was given.)
    """
    out = ws.q_row
    if p.q_features == CELL:
        copy_into(out, tables.q[home], out.shape[0])
    else:
        weighted_rows_gathered(weights, tables.q, indices, indices.shape[0], out, ws.products)


@rule
def q_row_after_learn_q(tables, indices, weights, command, ws):
    """Q(x, .) into ws.q_row, where :func:`learn_q` left it holding Q(x, .) from before its update.

    The update changed only ``command``'s column, so only that one is summed again.
    """
    ws.q_row[command] = weighted_column_gathered(weights, tables.q, indices, indices.shape[0], command)


@rule
def interpolated_value(p, tables, indices, weights, ws):
    """V_hat(x) = sum_i b_i(x) V(X_i), the FCMAC-weighted value of eq. (21); V(X_i) stays in ws.cell_values.

    With Q on home cells and more than one tiling, only tiling 0's cells hold values:
    their memberships are renormalised to sum to 1.
    """
    n, total, renormalise = interpolated_cells(p, weights, indices.shape[0])
    values, q = ws.cell_values, tables.q
    if n == 4 and not renormalise:
        # the plane's four corners (rvq.features.fcmac.encode_plane_into) in one block: their values are
        # independent, and there the CPU computes them side by side; summed as pairwise_sum sums four terms
        v0, v1 = row_value(p, q[indices[0]], ws), row_value(p, q[indices[1]], ws)
        v2, v3 = row_value(p, q[indices[2]], ws), row_value(p, q[indices[3]], ws)
        values[0], values[1], values[2], values[3] = v0, v1, v2, v3
        return pairwise_sum4(weights[0] * v0, weights[1] * v1, weights[2] * v2, weights[3] * v3)
    for i in range(n):
        values[i] = row_value(p, q[indices[i]], ws)
    weighted_terms(weights, values, n, total, renormalise, ws.products)
    return pairwise_sum(ws.products, n)


@rule
def interpolated_values(p, tables, indices, weights, other_indices, other_weights, ws):
    """:func:`interpolated_value` of two states, ``(V_hat(x), V_hat(x'))``, to the same bits.

    V(X_i) is a function of cell i's row alone, so a cell active in both states (most are:
    a step seldom leaves the cells around the robot) is valued once: the first state's
    values are left in ws.cell_values. Both states are one encoder's, so both have as many
    active cells (eq. 21 sums over the same number of them).
    """
    value = interpolated_value(p, tables, indices, weights, ws)
    n, total, renormalise = interpolated_cells(p, other_weights, other_indices.shape[0])
    w, cells = other_weights, other_indices
    if n == 4 and not renormalise:  # straight-line, as interpolated_value
        t0 = w[0] * shared_value(p, tables, indices, 4, cells[0], 0, ws)
        t1 = w[1] * shared_value(p, tables, indices, 4, cells[1], 1, ws)
        t2 = w[2] * shared_value(p, tables, indices, 4, cells[2], 2, ws)
        t3 = w[3] * shared_value(p, tables, indices, 4, cells[3], 3, ws)
        return value, pairwise_sum4(t0, t1, t2, t3)
    terms = ws.products
    for i in range(n):
        terms[i] = shared_value(p, tables, indices, n, cells[i], i, ws)
    weighted_terms(w, terms, n, total, renormalise, terms)
    return value, pairwise_sum(terms, n)


@rule
def shared_value(p, tables, indices, n, cell, i, ws):
    """V(X) of ``cell``, the second state's active cell ``i``: the value :func:`interpolated_value` left in
    ws.cell_values when the first state's ``n`` cells hold it, else its row's."""
    j = i  # the same corner of the same cells, the usual case, first
    if indices[j] != cell:
        j = 0
        while j < n and indices[j] != cell:
            j += 1
    return ws.cell_values[j] if j < n else row_value(p, tables.q[cell], ws)


@rule
def interpolated_cells(p, weights, n_active):
    """``(n, total, renormalise)``: how many active cells eq. (21) sums over, and the total of their
    memberships when they are renormalised (Q on home cells with more than one tiling: tiling 0's)."""
    if p.q_features == CELL and p.tilings > 1:
        n = n_active // p.tilings
        return n, pairwise_sum(weights, n), True
    return n_active, 1.0, False


@rule
def weighted_terms(weights, values, n, total, renormalise, terms):
    """terms[i] = b_i V(X_i), b_i the membership (over ``total`` when renormalised); ``values`` may be ``terms``.

    A loop of its own: with the choice inside the loop that fills ``values``, compiled code
    divided every membership whether renormalised or not.
    """
    if renormalise:
        for i in range(n):
            terms[i] = (weights[i] / total) * values[i]
    else:
        for i in range(n):
            terms[i] = weights[i] * values[i]


@rule
def behaviour_command(p, rng, row, ws):
    """The exploring command: epsilon-greedy (ties broken at random) or Boltzmann."""
    best = largest(row, row.shape[0])
    if p.exploration == EPSILON:
        return epsilon_greedy_command(p.epsilon, rng, row, best)
    return boltzmann_command(p.temperature, rng, row, best, ws.boltzmann)


@rule
def epsilon_greedy_command(epsilon, rng, row, best):
    """A uniform command with probability epsilon, else a greedy one; a draw only between ties."""
    k = row.shape[0]
    if rng.random() < epsilon:
        return draw_index(rng, k)
    ties = 0
    for a in range(k):
        ties += row[a] == best
    pick = 0 if ties == 1 else draw_index(rng, ties)
    command = 0
    for a in range(k):
        if row[a] == best:
            if pick == 0:
                command = a
                break
            pick -= 1
    return command


@rule(reach="called")
def boltzmann_command(temperature, rng, row, best, z):
    """A command drawn with probability ~ exp((Q - best) / temperature), by one uniform.

    The uniform is compared with the cumulative weights (inverse CDF), so one draw picks
    the command whatever the number of commands.
    """
    k = row.shape[0]
    for a in range(k):
        z[a] = math.exp((row[a] - best) / temperature)
    u = rng.random() * pairwise_sum(z, k)
    cumulative = 0.0
    for a in range(k):
        cumulative += z[a]
        if cumulative > u:
            return a
    return k - 1  # a u that rounding put past the last sum


@rule
def reset_greedy_memory(ws):
    """Forget the greedy deadlock remedy's record, the open sojourn and the eligibility traces (a new episode)."""
    ws.greedy_memory[:] = 0
    ws.greedy_tried[:] = False
    ws.sojourn_memory[0] = 0  # rvq.units.sojourn.OPEN (sojourn imports this module)
    ws.traces[0, 0] = 0.0  # the live traces' count (rvq.units.traces, which imports this module)


@rule
def greedy_command(row, obs, ws, unstick):
    """The greedy command; ``row`` is a scratch copy of Q(x, .) that may be overwritten.

    With ``unstick``, a greedy step that left the observation unchanged (a bump: with
    aggregated states the same command would repeat forever) marks that command as tried
    here, and the best untried one is taken instead; when all are tried, all but the last
    are forgotten. ws.greedy_memory holds [a last greedy step exists, its command, how
    many commands are marked tried].
    """
    k = row.shape[0]
    memory, tried, last_obs = ws.greedy_memory, ws.greedy_tried, ws.greedy_last_obs
    same = memory[0] == 1
    if same:
        for d in range(obs.shape[0]):
            same &= last_obs[d] == np.float64(obs[d])
    if unstick and same:
        last = memory[1]
        if not tried[last]:
            tried[last] = True
            memory[2] += 1
        if memory[2] >= k:
            tried[:] = False
            memory[2] = 0
            if k > 1:
                tried[last] = True
                memory[2] = 1
        for a in range(k):
            if tried[a]:
                row[a] = -np.inf
    else:
        tried[:] = False
        memory[2] = 0
    command = 0
    for a in range(1, k):
        if row[a] > row[command]:
            command = a
    for d in range(obs.shape[0]):
        last_obs[d] = np.float64(obs[d])
    memory[0], memory[1] = 1, command
    return command


@rule
def learn_q(p, tables, home, indices, weights, command, reward, next_home, next_indices, next_weights,
            terminated, ws):
    """Eq. (20) for the transition's (state, command); V(X') is 0 at a terminal state.

    With Q over memberships the error of Q(x, a) is spread over the active cells by their
    memberships (repeated cells accumulate, in order). Returns whether ws.q_row now holds
    the next state's Q row as it was before this update, ready for
    :func:`q_row_after_learn_q`.
    """
    return learn_q_toward(p, tables, home, indices, weights, command, reward, p.gamma, next_home, next_indices,
                          next_weights, terminated, ws)


@rule
def learn_q_toward(p, tables, home, indices, weights, command, reward, discount, next_home, next_indices,
                   next_weights, terminated, ws):
    """:func:`learn_q` toward ``reward + discount V(X')``: eq. (20) with discount gamma, a sojourn
    (rvq.units.sojourn) with the reward gathered over tau steps and discount gamma^tau."""
    q = tables.q
    v_next = 0.0
    if not terminated:
        if p.q_features == CELL:
            v_next = row_value(p, q[next_home], ws)
        else:
            q_row(p, tables, next_home, next_indices, next_weights, ws)
            v_next = row_value(p, ws.q_row, ws)
    move_q(p, tables, home, indices, weights, command, reward, discount, v_next, ws)
    # one column: q_row sums pairwise, not as the column does
    return p.q_features != CELL and not terminated and q.shape[1] > 1


@rule
def spread_step(p, weights, n, step, ws):
    """Eq. (20)'s ``step`` (alpha times the error) as each active cell takes it, times its membership b_i.

    With the normalised step, Q(x, a) would move by step * sum_i b_i^2: dividing by it makes the move
    alpha * error (normalised LMS). Exact unless two entries share a cell (a hash collision), whose
    weights a cell-by-cell norm would add before squaring; a zero-weight corner adds nothing.
    """
    if p.q_step == NORMALISED_STEP:
        for i in range(n):
            ws.products[i] = weights[i] * weights[i]
        norm = pairwise_sum(ws.products, n)
        if norm > 0.0:
            step /= norm
    return step


@rule
def move_q(p, tables, home, indices, weights, command, reward, discount, v_next, ws):
    """Q(x, command) one step of alpha toward ``reward + discount v_next`` (eq. 20's update)."""
    q = tables.q
    if p.q_features == CELL:
        q[home, command] = q_update(q[home, command], reward, v_next, p.alpha, discount)
        return
    target = reward + discount * v_next
    n = indices.shape[0]
    error = target - weighted_sum_gathered(weights, q[:, command], indices, n, ws.products)
    step = spread_step(p, weights, n, p.alpha * error, ws)
    if n == 4:  # a plane's four corners, one after another as below (a cell met twice moves twice)
        q[indices[0], command] += step * weights[0]
        q[indices[1], command] += step * weights[1]
        q[indices[2], command] += step * weights[2]
        q[indices[3], command] += step * weights[3]
        return
    for i in range(n):
        q[indices[i], command] += step * weights[i]


@rule
def stuck_value(p, row, command, reward):
    """V(x') for a step of ``command`` that left the observation as it was (x' = x), by p.stuck_target.

    Eq. (20) bootstraps such a step from max Q(x, .), which is Q(x, command) itself when the
    command is the greedy one: each bump then lowers it by only (1 - gamma) of its value, so
    over aggregated states a command that bumps from here can stay the greedy one, and the
    greedy policy repeats it forever (docs/reproduction.md, the greedy deadlocks). ``repeat`` is that
    policy's own value, reward / (1 - gamma): the command repeated from an unchanged state
    earns its reward for ever. ``switch`` is the Bellman fixed point of the self-loop, the
    best of switching to another command and repeating, max(max_{b != a} Q(x, b), reward / (1 - gamma)).
    """
    repeat = reward / (1.0 - p.gamma)
    if p.stuck_target == REPEAT:
        return repeat
    best = repeat
    for a in range(row.shape[0]):
        if a != command and row[a] > best:
            best = row[a]
    return best


@rule(reach="called")
def learn_q_stuck(p, tables, home, indices, weights, command, reward, ws):
    """Eq. (20) for a step that left the observation unchanged, toward reward + gamma stuck_value.

    Q(x, .) is the row of the state the step stayed in; the answer of :func:`learn_q`
    (whether ws.q_row holds the next row as it was) is False here: the caller recomputes it.
    """
    if p.q_features == CELL:
        copy_into(ws.q_row, tables.q[home], ws.q_row.shape[0])
    else:
        q_row(p, tables, home, indices, weights, ws)
    v_next = stuck_value(p, ws.q_row, command, reward)
    move_q(p, tables, home, indices, weights, command, reward, p.gamma, v_next, ws)
    return False
