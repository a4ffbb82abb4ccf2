"""A command agent's step over its arrays: act, greedy and learn, composed from the rules.

Q-learning over FCMAC-aggregated states chooses a command (rvq.units.qlearning) and a
refinement unit chooses the offset inside it: none (Q), an SRV unit (rvq.units.srv) or
an SRRV unit (rvq.units.srrv), per (cell, command). Everything the step reads is in
three tuples, built by rvq.agents from an agent's config and arrays:

- :class:`AgentParams`: the config's step parameters as plain numbers (a Literal field
  is the position of its value among the Literal's, e.g. exploration 0 = ``epsilon``),
  plus the command set's arrays;
- :class:`AgentTables`: the agent's own arrays, updated in place (a kind without a table
  gets an empty one);
- :class:`Workspace`: buffers, so that a step allocates nothing.

The readable agents call these functions as they are; every compiled loop (an episode,
a trial, the compiled agent's own act and update) calls these same functions, which
rvq.fast.rules registers with numba.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.features.fcmac import FcmacScratch, FcmacTables, encode_into
from rvq.rule import rule
from rvq.units.commands import locate, to_action
from rvq.units.numerics import all_finite, copy_into
from rvq.units.qlearning import (BELLMAN, CELL, FCMAC, behaviour_command, greedy_command, interpolated_value,
                                 interpolated_values, learn_q, learn_q_stuck, q_row, q_row_after_learn_q,
                                 reset_greedy_memory)
from rvq.units.reinforcement import ADVANTAGE, unit_reinforcement
from rvq.units.sojourn import sojourn_learn
from rvq.units.srrv import srrv_learn, srrv_sigma
from rvq.units.srv import LMS, srv_inputs, srv_learn, srv_sigma, srv_unit_mean, srv_unit_r_hat

Q, SRV, RVQ = 0, 1, 2
"""AgentParams.kind: which unit refines the command."""
ALWAYS, MOVED = 0, 1
"""AgentParams.q_update (CELL / FCMAC for q_features are rvq.units.qlearning's, LMS / ML for critic rvq.units.srv's)."""


class AgentParams(NamedTuple):
    """The step's parameters. The first block is the agent's structure; the others are the
    config fields of the same names (rvq.agents' configs document them). A field that an
    agent kind's config lacks keeps the default here, and that kind never reads it."""

    kind: int
    tilings: int
    centres: np.ndarray
    half_widths: np.ndarray
    action_low: np.ndarray
    action_high: np.ndarray
    circular: bool
    # every command agent (CommandAgentConfig)
    q_features: int = FCMAC
    exploration: int = 0
    target: int = 0
    q_update: int = ALWAYS
    greedy_unstick: bool = True
    q_step: int = 0
    sojourn: bool = False
    stuck_target: int = BELLMAN
    alpha: float = 0.5
    gamma: float = 0.95
    epsilon: float = 0.1
    temperature: float = 0.05
    # the refinement units (SRVQConfig, RVQConfig)
    reinforcement: int = ADVANTAGE
    sigma_min: float = 0.0
    reward_scale: float = 1.0
    # SRRV units (RVQConfig)
    srrv_alpha: float = 0.0
    srrv_beta: float = 0.0
    r_max_decay: float = 0.0
    r_max_refresh: float = 0.0
    mean_offset_rate: float = 0.0
    record_step: float = 1.0
    # SRV units (SRVQConfig)
    reward_low: float = -1.0
    reward_high: float = 1.0
    srv_alpha: float = 0.0
    srv_beta: float = 0.0
    critic: int = LMS
    ml_beta: float = 0.0
    ml_v_th: float = 0.0


STRUCTURE = ("kind", "tilings", "centres", "half_widths", "action_low", "action_high", "circular")
"""The AgentParams fields that come from the agent's structure, not from its config."""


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
    cell_values: np.ndarray
    """V(X_i) of one state's active cells (rvq.units.qlearning.interpolated_values)."""
    greedy_last_obs: np.ndarray
    greedy_tried: np.ndarray
    greedy_memory: np.ndarray
    """[has a last greedy step, its command, how many commands are marked tried]."""
    sojourn_indices: np.ndarray
    sojourn_weights: np.ndarray
    sojourn_memory: np.ndarray
    sojourn_sums: np.ndarray
    """The open sojourn (rvq.units.sojourn): its entry state's encoding, [open, home, command],
    [discounted reward gathered, gamma^tau]."""


def workspace(n_commands: int, action_dims: int, n_active: int, obs_dims: int) -> Workspace:
    k, d, m = n_commands, action_dims, n_active
    return Workspace(
        q_row=np.zeros(k), boltzmann=np.zeros(k), boltzmann_q=np.zeros(k), products=np.zeros(max(m, k)),
        offset=np.zeros(d), mean=np.zeros(d), action=np.zeros(d, dtype=np.float32),
        unit_rows=np.zeros(m, dtype=np.int64), unit_weights=np.zeros(m), gathered=np.zeros((m, d)),
        gathered_v=np.zeros((2, m)), cell_values=np.zeros(m), greedy_last_obs=np.zeros(obs_dims),
        greedy_tried=np.zeros(k, dtype=np.bool_), greedy_memory=np.zeros(3, dtype=np.int64),
        sojourn_indices=np.zeros(m, dtype=np.int64), sojourn_weights=np.zeros(m),
        sojourn_memory=np.zeros(3, dtype=np.int64), sojourn_sums=np.zeros(2),
    )


class Observations(NamedTuple):
    """A loop's current and next observation and their FCMAC encodings (swapped after each step)."""

    obs: np.ndarray
    next_obs: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    next_indices: np.ndarray
    next_weights: np.ndarray
    fcmac: FcmacScratch
    moves: np.ndarray
    """(MOVES, 2): the moves (dx, dy) whose lengths a compiled episode has yet to add to its path."""


MOVES = 64
"""How many moves a compiled navigation episode keeps before measuring them (rvq.fast.episodes)."""


def observations(obs_dims: int, n_active: int, scratch: FcmacScratch) -> Observations:
    m = n_active
    return Observations(np.zeros(obs_dims, dtype=np.float32), np.zeros(obs_dims, dtype=np.float32),
                        np.zeros(m, dtype=np.int64), np.zeros(m), np.zeros(m, dtype=np.int64), np.zeros(m), scratch,
                        np.zeros((MOVES, 2)))


class Learner(NamedTuple):
    """One agent as a compiled loop runs it (CommandAgent.learner): its parts and fresh buffers."""

    fc: FcmacTables
    p: AgentParams
    tables: AgentTables
    ws: Workspace
    o: Observations
    learn_units: bool
    """The agent's own switch (CommandAgent.set_learning)."""
    action_low: np.ndarray
    action_high: np.ndarray
    """The action box the epsilon policy draws its random actions from."""


# --- the refinement units ---------------------------------------------------------------


@rule
def explore_offset(p, tables, rng, home, indices, weights, command, ws):
    """The exploring offset inside ``command`` into ws.offset: N(mu, sigma), clipped to the command.

    With ``p.mean_offset_rate`` > 0, an RVQ unit takes its recorded action mu instead, at that
    rate (one uniform per step): the greedy policy acts at mu, and only a trial at mu tells Q
    what the command does there and re-measures the unit's record (``r_max_refresh``).
    """
    offset = ws.offset
    if p.kind == RVQ and p.mean_offset_rate > 0.0 and rng.random() < p.mean_offset_rate:
        mean_offset(p, tables, home, indices, weights, command, ws)
        return
    if p.kind == RVQ:
        mu, v = tables.srrv_mu[home, command], tables.srrv_v[home, command]
        for j in range(offset.shape[0]):
            sigma = max(srrv_sigma(v[j]), p.sigma_min)  # eq. (18)
            offset[j] = min(max(mu[j] + sigma * rng.standard_normal(), -1.0), 1.0)  # eq. (19)
    elif p.kind == SRV:
        n = srv_inputs(p, home, indices, weights, ws)
        srv_unit_mean(tables, n, command, ws)
        sigma = srv_sigma(srv_unit_r_hat(p, tables, n, command, ws), p.sigma_min)  # eqs. (4)-(5)
        for j in range(offset.shape[0]):
            offset[j] = min(max(ws.mean[j] + sigma * rng.standard_normal(), -1.0), 1.0)
    else:
        offset[:] = 0.0


@rule
def mean_offset(p, tables, home, indices, weights, command, ws):
    """The greedy offset inside ``command`` into ws.offset: the recorded (SRRV) or mean (SRV) action."""
    offset = ws.offset
    if p.kind == RVQ:
        copy_into(offset, tables.srrv_mu[home, command], offset.shape[0])  # eq. (17)
    elif p.kind == SRV:
        srv_unit_mean(tables, srv_inputs(p, home, indices, weights, ws), command, ws)
        for j in range(offset.shape[0]):
            offset[j] = min(max(ws.mean[j], -1.0), 1.0)
    else:
        offset[:] = 0.0


@rule
def learn_units(p, tables, home, indices, weights, command, offset, reward, next_indices, next_weights,
                terminated, ws):
    """The refinement unit of (x, command) learns from r_s (eq. 21 or its variants), after Q learned."""
    if p.kind != RVQ and p.kind != SRV:
        return
    if p.reinforcement == ADVANTAGE:
        v_next, v_here = interpolated_values(p, tables, next_indices, next_weights, indices, weights, ws)
    else:
        v_next, v_here = interpolated_value(p, tables, next_indices, next_weights, ws), 0.0
    # a unit's v moves by alpha |r_s - r_max|: in reward units, a goal reward of 100 would
    # collapse sigma at once, so r_s is divided by the task's reward scale (1: unchanged)
    r_s = unit_reinforcement(p.reinforcement, reward, v_next, v_here, p.gamma, terminated) / p.reward_scale
    if p.kind == RVQ:
        tables.srrv_r_max[home, command] = srrv_learn(
            tables.srrv_mu[home, command], tables.srrv_v[home, command], tables.srrv_r_max[home, command], offset,
            r_s, p.srrv_alpha, p.srrv_beta, p.r_max_decay, p.r_max_refresh, p.record_step)  # eq. (22)
    else:
        srv_learn(p, tables, home, indices, weights, command, offset, r_s, ws)


# --- a step ------------------------------------------------------------------------------


@rule
def act(p, tables, ws, rng, home, indices, weights, units_learn, row_kept, changed):
    """An exploring action into ws.action; returns the behaviour policy's command.

    With the units frozen (the paper's Q-first schedule) the command's centre is taken.
    ``row_kept`` is :func:`learn`'s answer for the step into this state: ws.q_row then holds
    this state's row but for column ``changed`` (that step's command), which alone is summed again.
    """
    if row_kept:
        q_row_after_learn_q(tables, indices, weights, changed, ws)
    else:
        q_row(p, tables, home, indices, weights, ws)
    command = behaviour_command(p, rng, ws.q_row, ws)
    if units_learn:
        explore_offset(p, tables, rng, home, indices, weights, command, ws)
    else:
        ws.offset[:] = 0.0
    to_action(p.centres, p.half_widths, p.action_low, p.action_high, p.circular, command, ws.offset, ws.action)
    return command


@rule
def greedy(p, tables, ws, home, indices, weights, obs, unstick):
    """The greedy action into ws.action (with the deadlock remedy when ``unstick``); returns its command."""
    q_row(p, tables, home, indices, weights, ws)
    command = greedy_command(ws.q_row, obs, ws, unstick)
    mean_offset(p, tables, home, indices, weights, command, ws)
    to_action(p.centres, p.half_widths, p.action_low, p.action_high, p.circular, command, ws.offset, ws.action)
    return command


@rule
def learn(p, tables, ws, home, indices, weights, command, offset, reward, next_home, next_indices, next_weights,
          terminated, moved, q_learns, units_learn):
    """Learn from one transition: Q by eq. (20), then the refinement unit (which sees the new Q).

    With ``q_update = moved`` Q learns only from a move that changed the observation (the
    paper's remedy); with ``sojourn`` Q learns once per stay in a cell (rvq.units.sojourn); a step
    that left the observation unchanged (not ``moved``) bootstraps by ``p.stuck_target``
    (rvq.units.qlearning.stuck_value). Returns :func:`learn_q`'s answer: whether ws.q_row holds the next
    state's row as it was before the update.
    """
    row_kept = False
    if q_learns and p.sojourn:
        sojourn_learn(p, tables, ws, home, indices, weights, command, reward, next_home, next_indices, next_weights,
                      terminated)
    elif q_learns and not moved and not terminated and p.stuck_target != BELLMAN and p.q_update == ALWAYS:
        row_kept = learn_q_stuck(p, tables, home, indices, weights, command, reward, ws)
    elif q_learns and (p.q_update == ALWAYS or moved):
        row_kept = learn_q(p, tables, home, indices, weights, command, reward, next_home, next_indices,
                           next_weights, terminated, ws)
    if units_learn:
        learn_units(p, tables, home, indices, weights, command, offset, reward, next_indices, next_weights,
                    terminated, ws)
    return row_kept


@rule(reach="called")
def same_values(a, b):
    """Whether two 1-D arrays hold equal numbers (an observation that did not change)."""
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


# --- the agent a user calls: one observation at a time --------------------------------------


class Pending(NamedTuple):
    """The last act or greedy step, which the next update learns from when it is handed back."""

    obs: np.ndarray
    action: np.ndarray
    offset: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    next_indices: np.ndarray
    next_weights: np.ndarray
    next_obs: np.ndarray
    """The last update's next observation, whose encoding next_indices / next_weights hold."""
    memory: np.ndarray
    """[a step is pending, its command, its home cell, Q learns, the units learn, next_obs is encoded,
    next_obs's home cell]."""


def pending(obs_dims: int, action_dims: int, n_active: int) -> Pending:
    m = n_active
    return Pending(np.zeros(obs_dims), np.zeros(action_dims, dtype=np.float32), np.zeros(action_dims),
                   np.zeros(m, dtype=np.int64), np.zeros(m), np.zeros(m, dtype=np.int64), np.zeros(m),
                   np.zeros(obs_dims), np.array([0, 0, 0, 1, 1, 0, 0], dtype=np.int64))


PENDING, COMMAND, HOME, Q_LEARNS, UNITS_LEARN, NEXT_ENCODED, NEXT_HOME = 0, 1, 2, 3, 4, 5, 6
"""Positions in Pending.memory."""


class AgentState(NamedTuple):
    """What agent_act / agent_update read: an agent's parts (CommandAgent builds it), not copies."""

    p: AgentParams
    tables: AgentTables
    ws: Workspace
    fc: FcmacTables
    scratch: FcmacScratch
    pend: Pending
    rng: np.random.Generator


@rule(reach="step")
def agent_act(s, obs, explore):
    """CommandAgent.act (``explore``) or .greedy on a float64 observation; the action in s.ws.action.

    ``s`` holds p, tables, ws, fc (the FCMAC's tables), scratch, pend (a Pending) and rng.
    Returns the command, or -1 (nothing done) when the observation is not finite.
    """
    pend, ws = s.pend, s.ws
    if not all_finite(obs):
        return -1
    if pend.memory[NEXT_ENCODED] == 1 and same_values(obs, pend.next_obs):
        # the observation the last update encoded as its next one (a learning loop's case):
        # an encoding is a function of the observation alone, so it is copied, not redone
        home = pend.memory[NEXT_HOME]
        copy_into(pend.indices, pend.next_indices, pend.indices.shape[0])
        copy_into(pend.weights, pend.next_weights, pend.weights.shape[0])
    else:
        home = encode_into(s.fc, obs, s.scratch, pend.indices, pend.weights)
    if explore:
        command = act(s.p, s.tables, ws, s.rng, home, pend.indices, pend.weights, pend.memory[UNITS_LEARN] == 1,
                      False, 0)
    else:
        command = greedy(s.p, s.tables, ws, home, pend.indices, pend.weights, obs, s.p.greedy_unstick)
    copy_into(pend.obs, obs, obs.shape[0])
    copy_into(pend.action, ws.action, ws.action.shape[0])
    copy_into(pend.offset, ws.offset, ws.offset.shape[0])
    pend.memory[PENDING], pend.memory[COMMAND], pend.memory[HOME] = 1, command, home
    return command


@rule(reach="step")
def agent_update(s, obs, action, reward, next_obs, terminated):
    """CommandAgent.update on float64 observations and a float32 action.

    The pending step is learnt from when ``obs`` and ``action`` are the ones it produced;
    otherwise the action is located among the commands and ``obs`` encoded afresh.
    Returns 0, or (nothing learnt) :data:`BAD_OBS`, :data:`BAD_NEXT_OBS` or :data:`BAD_ACTION`
    for an input that is not finite, and afterwards :data:`Q_NOT_FINITE` or
    :data:`UNIT_NOT_FINITE` when the entries just learnt are not finite numbers.
    """
    p, pend, ws = s.p, s.pend, s.ws
    if not all_finite(obs):
        return BAD_OBS
    if not all_finite(next_obs):
        return BAD_NEXT_OBS
    if pend.memory[PENDING] == 1 and same_values(obs, pend.obs) and same_values(action, pend.action):
        command, home = pend.memory[COMMAND], pend.memory[HOME]
    else:
        if not all_finite(action):
            return BAD_ACTION
        command = locate(p.centres, p.half_widths, p.action_low, p.action_high, p.circular, action, pend.offset)
        home = encode_into(s.fc, obs, s.scratch, pend.indices, pend.weights)
    next_home = encode_into(s.fc, next_obs, s.scratch, pend.next_indices, pend.next_weights)
    learn(p, s.tables, ws, home, pend.indices, pend.weights, command, pend.offset, reward, next_home,
          pend.next_indices, pend.next_weights, terminated, not same_values(obs, next_obs),
          pend.memory[Q_LEARNS] == 1, pend.memory[UNITS_LEARN] == 1)
    pend.memory[PENDING] = 0
    copy_into(pend.next_obs, next_obs, next_obs.shape[0])
    pend.memory[NEXT_ENCODED], pend.memory[NEXT_HOME] = 1, next_home
    return learnt_entries_finite(p, s.tables, home, pend.indices, command)


BAD_OBS, BAD_NEXT_OBS, BAD_ACTION, Q_NOT_FINITE, UNIT_NOT_FINITE = 1, 2, 3, 4, 5
"""agent_update's answers other than 0."""


@rule
def learnt_entries_finite(p, tables, home, indices, command):
    """0 when the entries an update of (x, command) writes are finite, else which table is not."""
    q = tables.q
    if p.q_features == CELL:
        if not np.isfinite(q[home, command]):
            return Q_NOT_FINITE
    else:
        for i in range(indices.shape[0]):
            if not np.isfinite(q[indices[i], command]):
                return Q_NOT_FINITE
    if p.kind == RVQ:
        if np.isnan(tables.srrv_r_max[home, command]) or tables.srrv_r_max[home, command] == np.inf:
            return UNIT_NOT_FINITE
        if not (all_finite(tables.srrv_mu[home, command]) and all_finite(tables.srrv_v[home, command])):
            return UNIT_NOT_FINITE
    elif p.kind == SRV:
        rows = indices[:1] if p.q_features == CELL else indices
        for i in range(rows.shape[0]):
            r = home if p.q_features == CELL else rows[i]
            if not (all_finite(tables.srv_w[r, command]) and np.isfinite(tables.srv_v[r, command])
                    and np.isfinite(tables.ml_u[r, command]) and np.isfinite(tables.ml_v[r, command])):
                return UNIT_NOT_FINITE
    return 0


@rule(reach="step")
def agent_reset(s):
    """Forget the per-episode memory: the pending step and the greedy deadlock record."""
    s.pend.memory[PENDING] = 0
    reset_greedy_memory(s.ws)
