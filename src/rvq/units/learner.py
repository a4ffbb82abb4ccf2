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
a trial, the agent a user calls: rvq.units.single) calls these same functions, which
rvq.compiled.rules registers with numba.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from rvq.features.fcmac import FcmacScratch, FcmacTables
from rvq.rule import rule
from rvq.units.commands import to_action
from rvq.units.numerics import copy_into
from rvq.units.qlearning import (BELLMAN, EXPLORATION_CODES, FCMAC, Q_FEATURES_CODES, Q_STEP_CODES,
                                 STUCK_TARGET_CODES, TARGET_CODES, behaviour_command, greedy_command, interpolated_value,
                                 interpolated_values, learn_q, learn_q_stuck, q_row, q_row_after_learn_q)
from rvq.units.reinforcement import ADVANTAGE, REINFORCEMENT_CODES, unit_reinforcement
from rvq.units.sojourn import sojourn_learn
from rvq.units.srrv import gate_learn, record_beats_centre, srrv_learn, srrv_sigma
from rvq.units.srv import CRITIC_CODES, LMS, srv_inputs, srv_learn, srv_sigma, srv_unit_mean, srv_unit_r_hat
from rvq.units.traces import learn_q_traced, traces_buffer

Q, SRV, RVQ = 0, 1, 2
KIND_CODES = {"q": Q, "srv": SRV, "rvq": RVQ}
"""AgentParams.kind: which unit refines the command, by the agent's kind."""
QUpdate = Literal["always", "moved"]
ALWAYS, MOVED = 0, 1
Q_UPDATE_CODES = {"always": ALWAYS, "moved": MOVED}
"""AgentParams.q_update: learn Q on every step, or only on those that moved the observation."""

OPTION_CODES = {"exploration": EXPLORATION_CODES, "target": TARGET_CODES, "q_features": Q_FEATURES_CODES,
                "q_update": Q_UPDATE_CODES, "q_step": Q_STEP_CODES, "stuck_target": STUCK_TARGET_CODES,
                "critic": CRITIC_CODES, "reinforcement": REINFORCEMENT_CODES}
"""The AgentParams fields that a config names by word, each with the number its word becomes."""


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
    greedy_unstick: bool = False
    q_step: int = 0
    sojourn: bool = False
    stuck_target: int = BELLMAN
    alpha: float = 0.5
    gamma: float = 0.95
    epsilon: float = 0.1
    temperature: float = 0.05
    trace_lambda: float = 0.0
    trace_cutoff: float = 0.01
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
    centre_rate: float = 0.0
    centre_step: float = 0.1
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
    srrv_gate: np.ndarray
    """(rows, commands, 2): the running reinforcement at each command's centre and at its record
    (rvq.units.srrv.gate_learn), with ``centre_rate`` > 0; empty otherwise."""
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
    traces: np.ndarray
    """The live eligibility traces (rvq.units.traces.traces_buffer): [count, 0, 0], then (cell, command, value) rows."""


def workspace(n_commands: int, action_dims: int, n_active: int, obs_dims: int, traces: int = 0) -> Workspace:
    """Buffers for one agent's steps; ``traces``: the live-trace list's size (rvq.units.traces.trace_capacity)."""
    k, d, m = n_commands, action_dims, n_active
    return Workspace(
        q_row=np.zeros(k), boltzmann=np.zeros(k), boltzmann_q=np.zeros(k), products=np.zeros(max(m, k)),
        offset=np.zeros(d), mean=np.zeros(d), action=np.zeros(d, dtype=np.float32),
        unit_rows=np.zeros(m, dtype=np.int64), unit_weights=np.zeros(m), gathered=np.zeros((m, d)),
        gathered_v=np.zeros((2, m)), cell_values=np.zeros(m), greedy_last_obs=np.zeros(obs_dims),
        greedy_tried=np.zeros(k, dtype=np.bool_), greedy_memory=np.zeros(3, dtype=np.int64),
        sojourn_indices=np.zeros(m, dtype=np.int64), sojourn_weights=np.zeros(m),
        sojourn_memory=np.zeros(3, dtype=np.int64), sojourn_sums=np.zeros(2),
        traces=traces_buffer(traces),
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
"""How many moves a compiled navigation episode keeps before measuring them (rvq.compiled.episodes)."""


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
    what the command does there and re-measures the unit's record (``r_max_refresh``). With
    ``p.centre_rate`` > 0 the same uniform also sends that share of the steps to the command's
    centre, which the greedy policy keeps until the record's reinforcement beats it there.
    """
    offset = ws.offset
    if p.kind == RVQ and p.centre_rate > 0.0:
        u = rng.random()
        if u < p.centre_rate:
            offset[:] = 0.0
            return
        if u < p.centre_rate + p.mean_offset_rate:
            copy_into(offset, tables.srrv_mu[home, command], offset.shape[0])
            return
    elif p.kind == RVQ and p.mean_offset_rate > 0.0 and rng.random() < p.mean_offset_rate:
        copy_into(offset, tables.srrv_mu[home, command], offset.shape[0])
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
    """The greedy offset inside ``command`` into ws.offset: the recorded (SRRV) or mean (SRV) action.

    With ``p.centre_rate`` > 0 an RVQ unit's record is taken only once its running reinforcement
    beats the centre's (rvq.units.srrv.record_beats_centre); until then the command's centre.
    """
    offset = ws.offset
    if p.kind == RVQ and p.centre_rate > 0.0 and not record_beats_centre(tables.srrv_gate[home, command]):
        offset[:] = 0.0
    elif p.kind == RVQ:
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
        if p.centre_rate > 0.0:
            gate_learn(tables.srrv_gate[home, command], tables.srrv_mu[home, command], offset, r_s, p.centre_step)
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
    paper's remedy); with ``trace_lambda`` > 0 by Watkins's Q(lambda) (rvq.units.traces), whose update
    may move any row, so it keeps none; with ``sojourn`` Q learns once per stay in a cell (rvq.units.sojourn); a step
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
    elif q_learns and (p.q_update == ALWAYS or moved) and p.trace_lambda > 0.0:
        learn_q_traced(p, tables, home, indices, weights, command, reward, next_home, next_indices, next_weights,
                       terminated, ws)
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
