"""The command agents' acting and Q-learning (rvq.agents.base.CommandAgent) as numba kernels.

Everything an agent knows is in three tuples: :class:`AgentParams` (its config as plain
numbers), :class:`AgentTables` (the reference agent's own arrays, updated in place, so
saving the reference agent afterwards saves the run) and :class:`Workspace` (buffers
that keep a step free of allocations). A state's encoding is ``(home, indices, weights)``
as in the reference. The refinement units live in rvq.fast.units.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.agents.base import CommandAgent
from rvq.units.numerics import draw_index
from rvq.fast.jit import helper, leaf
from rvq.fast.numerics import (copy_into, largest, pairwise_sum, weighted_column_gathered, weighted_rows_gathered,
                               weighted_sum_gathered)

# agent kinds
Q, SRV, RVQ = 0, 1, 2
# exploration, target
EPSILON, BOLTZMANN = 0, 1
GREEDY_TARGET, BEHAVIOUR_TARGET = 0, 1
# the units' reinforcement
PAPER, TD, ADVANTAGE = 0, 1, 2

_KINDS = {"q": Q, "srv": SRV, "rvq": RVQ}
_REINFORCEMENTS = {"paper": PAPER, "td": TD, "advantage": ADVANTAGE}


class AgentParams(NamedTuple):
    kind: int
    q_on_cells: bool
    exploration: int
    target: int
    update_only_moved: bool
    greedy_unstick: bool
    alpha: float
    gamma: float
    epsilon: float
    temperature: float
    tilings: int
    centres: np.ndarray
    half_widths: np.ndarray
    action_low: np.ndarray
    action_high: np.ndarray
    circular: bool
    reinforcement: int
    # SRRV units (rvq)
    srrv_alpha: float
    srrv_beta: float
    r_max_decay: float
    r_max_refresh: float
    srrv_sigma_min: float
    # SRV units (srv)
    reward_low: float
    reward_high: float
    srv_alpha: float
    srv_beta: float
    srv_sigma_min: float
    ml_critic: bool
    ml_beta: float
    ml_v_th: float


class AgentTables(NamedTuple):
    q: np.ndarray
    srrv_mu: np.ndarray
    srrv_v: np.ndarray
    srrv_r_max: np.ndarray
    srv_w: np.ndarray
    srv_v: np.ndarray
    ml_u: np.ndarray
    ml_v: np.ndarray


class Workspace(NamedTuple):
    q_row: np.ndarray
    boltzmann: np.ndarray
    boltzmann_q: np.ndarray
    products: np.ndarray
    offset: np.ndarray
    mean: np.ndarray
    action: np.ndarray
    unit_rows: np.ndarray
    unit_weights: np.ndarray
    gathered: np.ndarray
    gathered_v: np.ndarray
    greedy_last_obs: np.ndarray
    greedy_tried: np.ndarray
    greedy_memory: np.ndarray
    """[has a last greedy step, its command, how many commands are marked tried]."""


def agent_params(agent: CommandAgent) -> AgentParams:
    cfg = agent.config
    kind = agent.kind

    def number(name: str, default: float = 0.0) -> float:
        # a field of one agent kind's config; the kinds without it never read it
        return float(getattr(cfg, name, default))

    return AgentParams(
        kind=_KINDS[kind], q_on_cells=cfg.q_features == "cell",
        exploration=EPSILON if cfg.exploration == "epsilon" else BOLTZMANN,
        target=GREEDY_TARGET if cfg.target == "greedy" else BEHAVIOUR_TARGET,
        update_only_moved=cfg.q_update == "moved", greedy_unstick=bool(cfg.greedy_unstick),
        alpha=float(cfg.alpha), gamma=float(cfg.gamma), epsilon=float(cfg.epsilon),
        temperature=float(cfg.temperature), tilings=int(agent.fcmac.tilings),
        centres=np.ascontiguousarray(agent.commands.centres, dtype=np.float64),
        half_widths=np.ascontiguousarray(agent.commands.half_widths, dtype=np.float64),
        action_low=np.asarray(agent.commands.low, dtype=np.float64),
        action_high=np.asarray(agent.commands.high, dtype=np.float64),
        circular=bool(agent.commands.circular),
        reinforcement=_REINFORCEMENTS[getattr(cfg, "reinforcement", "td")],
        srrv_alpha=number("srrv_alpha"), srrv_beta=number("srrv_beta"), r_max_decay=number("r_max_decay"),
        r_max_refresh=number("r_max_refresh"), srrv_sigma_min=number("sigma_min") if kind == "rvq" else 0.0,
        reward_low=number("reward_low"), reward_high=number("reward_high", 1.0), srv_alpha=number("srv_alpha"),
        srv_beta=number("srv_beta"), srv_sigma_min=number("sigma_min") if kind == "srv" else 0.0,
        ml_critic=getattr(cfg, "critic", "lms") == "ml", ml_beta=number("ml_beta"), ml_v_th=number("ml_v_th"),
    )


def agent_tables(agent: CommandAgent) -> AgentTables:
    """The agent's own arrays (not copies); kinds without a table get an empty one."""
    none2, none3 = np.zeros((0, 0)), np.zeros((0, 0, 0))
    arrays = {"q": agent.q, **agent._unit_arrays()}
    for name, array in arrays.items():
        if not (array.flags.c_contiguous and array.dtype == np.float64):
            raise TypeError(f"agent array {name} must be C-contiguous float64 for the fast engine")
    return AgentTables(
        q=agent.q, srrv_mu=arrays.get("srrv_mu", none3), srrv_v=arrays.get("srrv_v", none3),
        srrv_r_max=arrays.get("srrv_r_max", none2), srv_w=arrays.get("srv_w", none3),
        srv_v=arrays.get("srv_v", none2), ml_u=arrays.get("ml_u", none2), ml_v=arrays.get("ml_v", none2),
    )


def workspace(agent: CommandAgent) -> Workspace:
    k, d, m = agent.commands.n, agent.commands.dims, agent.fcmac.n_active
    n_obs = agent.fcmac.n_dims
    return Workspace(
        q_row=np.zeros(k), boltzmann=np.zeros(k), boltzmann_q=np.zeros(k), products=np.zeros(max(m, k)),
        offset=np.zeros(d), mean=np.zeros(d), action=np.zeros(d, dtype=np.float32),
        unit_rows=np.zeros(m, dtype=np.int64), unit_weights=np.zeros(m), gathered=np.zeros((m, d)),
        gathered_v=np.zeros((2, m)), greedy_last_obs=np.zeros(n_obs), greedy_tried=np.zeros(k, dtype=np.bool_),
        greedy_memory=np.zeros(3, dtype=np.int64),
    )


# --- values ------------------------------------------------------------------------------

@helper
def row_value(p, row, ws):
    """V(X) of one row of Q under the target policy (CommandAgent._row_values)."""
    k = row.shape[0]
    best = largest(row, k)
    if p.target == GREEDY_TARGET:
        return best
    if p.exploration == EPSILON:
        return (1.0 - p.epsilon) * best + p.epsilon * (pairwise_sum(row, k) / k)
    return boltzmann_value(row, best, p.temperature, ws.boltzmann, ws.boltzmann_q)


@leaf
def boltzmann_value(row, best, temperature, z, zq):
    """sum_a pi(a) Q(a) under the Boltzmann policy, pi(a) ~ exp((Q(a) - best) / temperature)."""
    k = row.shape[0]
    for a in range(k):
        z[a] = math.exp((row[a] - best) / temperature)
        zq[a] = z[a] * row[a]
    return pairwise_sum(zq, k) / pairwise_sum(z, k)


@helper
def q_row(p, tables, home, indices, weights, ws):
    """Q(x, .) into ws.q_row: the home cell's row, or the FCMAC-weighted rows."""
    out = ws.q_row
    if p.q_on_cells:
        copy_into(out, tables.q[home], out.shape[0])
    else:
        weighted_rows_gathered(weights, tables.q, indices, indices.shape[0], out, ws.products)
    return out


@helper
def q_row_after_learn_q(tables, indices, weights, command, ws):
    """Q(x, .) into ws.q_row, where learn_q left it holding Q(x, .) from before its update.

    The update changed only ``command``'s column, so only that one is summed again: a
    step's act need not repeat the row its update computed (see learn_q's return).
    """
    out = ws.q_row
    out[command] = weighted_column_gathered(weights, tables.q, indices, indices.shape[0], command)
    return out


@helper
def interpolated_value(p, tables, indices, weights, ws):
    """V_hat(x) = sum_i b_i(x) V(X_i), eq. (21) (CommandAgent.interpolated_value)."""
    n = indices.shape[0]
    renormalise = p.q_on_cells and p.tilings > 1
    total = 1.0
    if renormalise:
        n //= p.tilings  # tiling 0 alone
        total = pairwise_sum(weights, n)
    terms = ws.products
    for i in range(n):
        b = weights[i] / total if renormalise else weights[i]
        terms[i] = b * row_value(p, tables.q[indices[i]], ws)
    return pairwise_sum(terms, n)


# --- commands ----------------------------------------------------------------------------

@helper
def to_action(p, command, offset, action):
    """CommandSet.to_action into the float32 buffer ``action``."""
    for j in range(action.shape[0]):
        a = p.centres[command, j] + min(max(offset[j], -1.0), 1.0) * p.half_widths[command, j]
        if j == 0 and p.circular:
            span = p.action_high[0] - p.action_low[0]
            r = a - p.action_low[0]
            if r < 0.0 or r >= span:  # inside [0, span) the modulo is r itself: skip its libm call
                r %= span
            a = r + p.action_low[0]
        action[j] = np.float32(min(max(a, p.action_low[j]), p.action_high[j]))


@helper
def behaviour_command(p, rng, row, ws):
    """CommandAgent._behaviour_command, drawing from ``rng`` exactly as the reference does."""
    best = largest(row, row.shape[0])
    if p.exploration == EPSILON:
        return _epsilon_greedy_command(p, rng, row, best)
    return _boltzmann_command(p, rng, row, best, ws.boltzmann)


@helper
def _epsilon_greedy_command(p, rng, row, best):
    k = row.shape[0]
    if rng.random() < p.epsilon:
        return draw_index(rng, k)
    ties = 0
    for a in range(k):
        ties += row[a] == best
    pick = 0 if ties == 1 else draw_index(rng, ties)  # the reference draws only between ties
    command = 0
    for a in range(k):
        if row[a] == best:
            if pick == 0:
                command = a
                break
            pick -= 1
    return command


@helper
def _boltzmann_command(p, rng, row, best, z):
    # one uniform against the cumulative weights: searchsorted(cumsum(z), u, side="right")
    k = row.shape[0]
    for a in range(k):
        z[a] = math.exp((row[a] - best) / p.temperature)
    u = rng.random() * pairwise_sum(z, k)
    cumulative = 0.0
    for a in range(k):
        cumulative += z[a]
        if cumulative > u:
            return a
    return k - 1  # the reference's cap, for a u that rounding put past the last sum


@helper
def reset_greedy_memory(ws):
    ws.greedy_memory[:] = 0
    ws.greedy_tried[:] = False


@helper
def greedy_command(p, row, obs, ws, unstick):
    """CommandAgent.greedy's choice, with the deadlock remedy's memory in ``ws``.

    ``row`` is a scratch copy of Q(x, .) that may be overwritten.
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


# --- Q-learning, eq. (20) ----------------------------------------------------------------

@helper
def learn_q(p, tables, home, indices, weights, command, reward, next_home, next_indices, next_weights,
            terminated, ws):
    """The Q part of CommandAgent.update.

    Returns whether ws.q_row holds the next state's Q row as it was before this update,
    ready for :func:`q_row_after_learn_q` (the FCMAC-weighted Q of more than one command).
    """
    q = tables.q
    v_next = 0.0
    if not terminated:
        next_row = q[next_home] if p.q_on_cells else q_row(p, tables, next_home, next_indices, next_weights, ws)
        v_next = row_value(p, next_row, ws)
    target = reward + p.gamma * v_next
    if p.q_on_cells:
        q[home, command] += p.alpha * (target - q[home, command])
        return False
    n = indices.shape[0]
    error = target - weighted_sum_gathered(weights, q[:, command], indices, n, ws.products)
    step = p.alpha * error
    for i in range(n):  # np.add.at: duplicate cells accumulate, in order
        q[indices[i], command] += step * weights[i]
    return not terminated and q.shape[1] > 1  # one column: q_row sums pairwise, not as the column does
