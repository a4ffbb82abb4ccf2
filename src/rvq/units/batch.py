"""One agent, N streams: act and learn on a batch of observations (a vector environment's).

The streams share the agent's tables, its buffers and its one Generator. Each stream
keeps its own pending step (what the next update learns from) and its own greedy
deadlock record, in :class:`Streams`. A batch is taken stream after stream, 0 to N - 1:
a batched act is N single acts in that order, drawing from the Generator in that order,
and a batched update is N single updates in that order, each learning from the tables
the ones before it left. So the result is a pure function of the seed and the batch
order, on either engine, and a batch of one is the single-observation agent.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.rule import rule
from rvq.units.learner import Workspace
from rvq.units.numerics import all_finite, copy_into
from rvq.units.single import (Q_LEARNS, UNITS_LEARN, AgentState, Pending, agent_act_checked, agent_reset,
                              agent_update_checked, bad_input)


class Streams(NamedTuple):
    """Per stream: the fields of a Pending (row i is stream i's), and the greedy record, the open
    sojourn (rvq.units.sojourn) and the live traces (rvq.units.traces) of a Workspace: what belongs to one episode. Then buffers for a
    batch's inputs as the steps take them (float64 observations, and ``done``, see batch_inputs)."""

    obs: np.ndarray
    action: np.ndarray
    offset: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    next_indices: np.ndarray
    next_weights: np.ndarray
    next_obs: np.ndarray
    memory: np.ndarray
    greedy_last_obs: np.ndarray
    greedy_tried: np.ndarray
    greedy_memory: np.ndarray
    sojourn_indices: np.ndarray
    sojourn_weights: np.ndarray
    sojourn_memory: np.ndarray
    sojourn_sums: np.ndarray
    traces: np.ndarray
    batch_obs: np.ndarray
    batch_next_obs: np.ndarray
    done: np.ndarray


def streams(n: int, obs_dims: int, action_dims: int, n_active: int, n_commands: int, traces: int = 0) -> Streams:
    """``n`` streams' memory; ``traces``: each stream's live-trace list size (rvq.units.traces.trace_capacity)."""
    m = n_active
    memory = np.zeros((n, 7), dtype=np.int64)
    return Streams(np.zeros((n, obs_dims)), np.zeros((n, action_dims), dtype=np.float32), np.zeros((n, action_dims)),
                   np.zeros((n, m), dtype=np.int64), np.zeros((n, m)), np.zeros((n, m), dtype=np.int64),
                   np.zeros((n, m)), np.zeros((n, obs_dims)), memory, np.zeros((n, obs_dims)), np.zeros((n, n_commands), dtype=np.bool_),
                   np.zeros((n, 3), dtype=np.int64), np.zeros((n, m), dtype=np.int64), np.zeros((n, m)),
                   np.zeros((n, 3), dtype=np.int64), np.zeros((n, 2)), np.zeros((n, 1 + traces, 3)),
                   np.zeros((n, obs_dims)),
                   np.zeros((n, obs_dims)), np.zeros(n, dtype=np.bool_))


@rule(reach="step")
def stream_state(s, st, i):
    """The agent as stream i sees it: the shared tables and buffers, stream i's pending step, greedy record and sojourn.

    The agent's learning switches (CommandAgent.set_learning) hold for every stream.
    """
    ws = s.ws
    stream_ws = Workspace(ws.q_row, ws.boltzmann, ws.boltzmann_q, ws.products, ws.offset, ws.mean, ws.action,
                          ws.unit_rows, ws.unit_weights, ws.gathered, ws.gathered_v, ws.cell_values,
                          st.greedy_last_obs[i], st.greedy_tried[i], st.greedy_memory[i], st.sojourn_indices[i],
                          st.sojourn_weights[i], st.sojourn_memory[i], st.sojourn_sums[i], st.traces[i])
    pend = Pending(st.obs[i], st.action[i], st.offset[i], st.indices[i], st.weights[i], st.next_indices[i],
                   st.next_weights[i], st.next_obs[i], st.memory[i])
    pend.memory[Q_LEARNS] = s.pend.memory[Q_LEARNS]
    pend.memory[UNITS_LEARN] = s.pend.memory[UNITS_LEARN]
    return AgentState(s.p, s.tables, stream_ws, s.fc, s.scratch, pend, s.rng)


@rule(reach="step")
def agent_act_batch(s, st, obs, explore, actions):
    """agent_act for each row of ``obs`` (float64, (N, d)) in order, into ``actions`` (float32, (N, k)).

    Returns -1, or the first stream whose observation is not finite; then no stream acts (nothing
    is drawn), so a refused batch leaves the agent as it was.
    """
    if not rows_finite(obs):
        for i in range(obs.shape[0]):
            if not all_finite(obs[i]):
                return i
    for i in range(obs.shape[0]):
        state = stream_state(s, st, i)
        agent_act_checked(state, obs[i], explore)
        copy_into(actions[i], state.ws.action, actions.shape[1])
    return -1


@rule(reach="step")
def agent_update_batch(s, st, obs, actions, rewards, next_obs, terminated, done, learn):
    """agent_update for each stream with ``learn[i]``, in order; stream i's records are forgotten when ``done[i]``.

    ``done`` is terminated or truncated: the stream's next observation starts a new episode.
    Returns 0, or ``status * N + i`` for the first stream i whose update answered ``status``
    (rvq.units.single.BAD_OBS and the others). The inputs are checked first, every learning
    stream's: a batch refused for one of them learns nothing. An entry that overflows
    (Q_NOT_FINITE, UNIT_NOT_FINITE) is found after its stream learnt, and the later streams do not learn.
    """
    n = obs.shape[0]
    if not learning_inputs_finite(obs, actions, next_obs, learn):
        for i in range(n):
            if learn[i]:
                status = bad_input(obs[i], actions[i], next_obs[i])
                if status != 0:
                    return status * n + i
    for i in range(n):
        state = stream_state(s, st, i)
        if learn[i]:
            status = agent_update_checked(state, obs[i], actions[i], rewards[i], next_obs[i], terminated[i])
            if status != 0:
                return status * n + i
        if done[i]:
            agent_reset(state)
    return 0


# Every batch takes these checks: one pass with no if per number, so that the loops vectorise.
# The search for the first bad input runs only when they answer False.

@rule(reach="step")
def rows_finite(values):
    """Whether every number of the 2-D ``values`` is finite."""
    ok = True
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            ok = ok & math.isfinite(values[i, j])
    return ok


@rule(reach="step")
def learning_inputs_finite(obs, actions, next_obs, learn):
    """Whether every number of the inputs of the streams with ``learn[i]`` is finite."""
    ok = True
    for i in range(obs.shape[0]):
        row = True
        for j in range(obs.shape[1]):
            row = row & math.isfinite(obs[i, j]) & math.isfinite(next_obs[i, j])
        for j in range(actions.shape[1]):
            row = row & math.isfinite(actions[i, j])
        ok = ok & (row | (not learn[i]))
    return ok


@rule(reach="step")
def batch_inputs(rewards, terminated, truncated, learn, done):
    """A batched update's flags: ``done`` = terminated or truncated; -1 when a learning stream's reward
    is not finite (nothing is to be learnt then), else 0."""
    for i in range(done.shape[0]):
        if learn[i] and not math.isfinite(rewards[i]):
            return -1
        done[i] = terminated[i] or truncated[i]
    return 0


@rule(reach="step")
def agent_reset_batch(s, st, which):
    """agent_reset for each stream with ``which[i]``."""
    for i in range(which.shape[0]):
        if which[i]:
            agent_reset(stream_state(s, st, i))
