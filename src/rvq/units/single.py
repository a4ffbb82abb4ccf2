"""The agent a user calls, one observation at a time: act and update over its parts.

A CommandAgent (rvq.agents) keeps its step between an act and the update that hands it
back in a :class:`Pending`, and runs :func:`agent_act` and :func:`agent_update` on an
:class:`AgentState` of its own parts. The steps are rvq.units.learner's act, greedy and
learn, with what a caller's loop adds: checks of the inputs, and an observation encoded
once when an update's next observation is the next act's. rvq.units.batch runs them for N
streams; rvq.compiled.agent compiles both.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.features.fcmac import FcmacScratch, FcmacTables, encode_into
from rvq.rule import rule
from rvq.units.commands import locate
from rvq.units.learner import RVQ, SRV, AgentParams, AgentTables, Workspace, act, greedy, learn, same_values
from rvq.units.numerics import all_finite, copy_into
from rvq.units.qlearning import CELL, reset_greedy_memory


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
    if not all_finite(obs):
        return -1
    return agent_act_checked(s, obs, explore)


@rule(reach="step")
def agent_act_checked(s, obs, explore):
    """agent_act on an observation known to be finite (a batch checks all of its own first)."""
    pend, ws = s.pend, s.ws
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
    status = bad_input(obs, action, next_obs)
    if status != 0:
        return status
    return agent_update_checked(s, obs, action, reward, next_obs, terminated)


@rule(reach="step")
def agent_update_checked(s, obs, action, reward, next_obs, terminated):
    """agent_update on inputs known to be finite (a batch checks all of its own first)."""
    p, pend, ws = s.p, s.pend, s.ws
    if pend.memory[PENDING] == 1 and same_values(obs, pend.obs) and same_values(action, pend.action):
        command, home = pend.memory[COMMAND], pend.memory[HOME]
    else:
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


@rule(reach="step")
def bad_input(obs, action, next_obs):
    """0, or the first of :data:`BAD_OBS`, :data:`BAD_NEXT_OBS`, :data:`BAD_ACTION` that a transition's inputs earn."""
    if not all_finite(obs):
        return BAD_OBS
    if not all_finite(next_obs):
        return BAD_NEXT_OBS
    if not all_finite(action):
        return BAD_ACTION
    return 0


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
        if p.centre_rate > 0.0:
            for i in range(2):
                if np.isnan(tables.srrv_gate[home, command, i]) or tables.srrv_gate[home, command, i] == np.inf:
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
