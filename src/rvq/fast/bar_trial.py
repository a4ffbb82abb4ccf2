"""One trial of the bar team (rvq.experiments.bar.run_trial) for the numba kernels.

Each robot is a :class:`Robot`: the tuples rvq.fast.agent and rvq.fast.fcmac read, built
from the reference agent, whose arrays it trains in place. ``act``, ``greedy`` and
``update`` are the reference agent's; a learning robot's observation is encoded once,
when observed, and reused by the next act (the reference encodes it twice, to the same
result).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.agents.base import CommandAgent
from rvq.fast import fcmac
from rvq.fast.agent import (AgentParams, AgentTables, Workspace, agent_params, agent_tables, behaviour_command,
                            greedy_command, learn_q, q_row, reset_greedy_memory, to_action, workspace)
from rvq.fast.bar import MASTER_ANSWERS, MASTER_BUMP, MASTER_OUT, MASTER_UNDONE, SLAVE_ANSWERS, bar_step
from rvq.fast.bar import observe_master, observe_slave, team_start
from rvq.fast.episodes import Observations, _same, observations
from rvq.fast.jit import helper
from rvq.fast.numerics import copy_into
from rvq.fast.units import explore_offset, learn_units, mean_offset

LEARN, GREEDY, EPSILON = 0, 1, 2


class Robot(NamedTuple):
    fc: fcmac.FcmacTables
    p: AgentParams
    tables: AgentTables
    ws: Workspace
    o: Observations
    learn_units: bool
    """The agent's own switch (CommandAgent.set_learning); the bar never turns Q-learning off."""
    action_low: np.ndarray
    action_high: np.ndarray
    """The action box the epsilon policy draws its random actions from."""


def robot(agent: CommandAgent) -> Robot:
    box = agent.action_space
    return Robot(fcmac.fcmac_tables(agent.fcmac), agent_params(agent), agent_tables(agent), workspace(agent),
                 observations(agent), bool(agent.learn_units), box.low.astype(np.float64),
                 box.high.astype(np.float64))


@helper
def _encode_current(r):
    o = r.o
    return fcmac.encode(r.fc, o.obs, o.fcmac, o.indices, o.weights)


@helper
def _act(r, rng, home):
    """CommandAgent.act on the current observation, encoded as ``home``; returns the command."""
    o, ws = r.o, r.ws
    command = behaviour_command(r.p, rng, q_row(r.p, r.tables, home, o.indices, o.weights, ws), ws)
    if r.learn_units:
        offset = explore_offset(r.p, r.tables, rng, home, o.indices, o.weights, command, ws)
    else:
        offset = ws.offset
        offset[:] = 0.0
    to_action(r.p, command, offset, ws.action)
    return command


@helper
def _greedy(r, unstick):
    """CommandAgent.greedy on the current observation; ``unstick`` < 0 takes the config's remedy."""
    o, ws = r.o, r.ws
    home = _encode_current(r)
    row = q_row(r.p, r.tables, home, o.indices, o.weights, ws)
    command = greedy_command(r.p, row, o.obs, ws, r.p.greedy_unstick if unstick < 0 else unstick == 1)
    to_action(r.p, command, mean_offset(r.p, r.tables, home, o.indices, o.weights, command, ws), ws.action)


@helper
def _update(r, home, command, reward, next_home, terminated):
    """CommandAgent.update for the transition from the current to the next observation."""
    o, ws = r.o, r.ws
    if not r.p.update_only_moved or not _same(o.obs, o.next_obs):
        learn_q(r.p, r.tables, home, o.indices, o.weights, command, reward, next_home, o.next_indices,
                o.next_weights, terminated, ws)
    if r.learn_units:
        learn_units(r.p, r.tables, home, o.indices, o.weights, command, ws.offset, reward, o.next_indices,
                    o.next_weights, terminated, ws)


@helper
def _advance(r, learning):
    """The next observation (and, when learning, its encoding) becomes the current one."""
    o = r.o
    copy_into(o.obs, o.next_obs, o.obs.shape[0])
    if learning:
        copy_into(o.indices, o.next_indices, o.indices.shape[0])
        copy_into(o.weights, o.next_weights, o.weights.shape[0])


@helper
def _choose(r, learning, rng, home, mode, policy_rng, epsilon, unstick):
    """The robot's action of run_trial's loop, into r.ws.action; the command when learning."""
    if learning:
        return _act(r, rng, home)
    if mode == EPSILON and policy_rng.random() < epsilon:
        action = r.ws.action
        for j in range(action.shape[0]):
            action[j] = np.float32(policy_rng.uniform(r.action_low[j], r.action_high[j]))
    else:
        _greedy(r, unstick)
    return -1


@helper
def _learn(r, update, home, command, reward, terminated):
    """After the step: encode the next observation, learn from the transition when ``update``,
    and make the next observation the current one; returns the next home cell."""
    o = r.o
    next_home = fcmac.encode(r.fc, o.next_obs, o.fcmac, o.next_indices, o.next_weights)
    if update:
        _update(r, home, command, reward, next_home, terminated)
    _advance(r, True)
    return next_home


@helper
def bar_trial(world, master, slave, master_rng, slave_rng, env_rng, policy_rng, mode, max_cycles, epsilon,
              unstick, shares_violations, shares_reward, master_fixed, skip_team_undo):
    """run_trial: ``(steps, master_return, slave_return, success, violations)``.

    Master and slave (robots 0 and 1, of one numba type) take turns through one loop body,
    so that each agent helper is inlined once: a copy per robot doubles the compile
    time, and so would a kernel per robot action, as numba optimises a callee's code
    anew inside every caller (which is also why rvq.fast.bar_run calls this from one place).
    """
    mx, my, sx, sy = team_start(world, env_rng)
    observe_master(world, mx, my, master.o.obs)
    observe_slave(world, mx, my, sx, sy, slave.o.obs)
    master_learns = mode == LEARN and not master_fixed
    slave_learns = mode == LEARN
    m_home, s_home, m_command, s_command = 0, 0, -1, -1
    for i in range(2):
        r = master if i == 0 else slave
        reset_greedy_memory(r.ws)
        if master_learns if i == 0 else slave_learns:
            home = _encode_current(r)
            if i == 0:
                m_home = home
            else:
                s_home = home
    m_ret, s_ret = 0.0, 0.0
    violations, success = 0, False
    steps = 0
    for steps in range(1, max_cycles + 1):
        for i in range(2):  # one call site per helper: each is inlined once
            r = master if i == 0 else slave
            rng = master_rng if i == 0 else slave_rng
            learning = master_learns if i == 0 else slave_learns
            home = m_home if i == 0 else s_home
            command = _choose(r, learning, rng, home, mode, policy_rng, epsilon, unstick)
            if i == 0:
                m_command = command
            else:
                s_command = command
        mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated = bar_step(
            world, env_rng, mx, my, sx, sy, steps - 1, master.ws.action, slave.ws.action)
        observe_master(world, mx, my, master.o.next_obs)
        observe_slave(world, mx, my, sx, sy, slave.o.next_obs)
        master_fault = (flags & MASTER_ANSWERS) != 0
        slave_fault = (flags & SLAVE_ANSWERS) != 0
        if shares_violations and slave_fault and not master_fault:
            m_reward += shares_reward
        # _undone_by_bar: undone by a bar fault, and not refused for the master's own move
        undone_by_bar = (flags & MASTER_UNDONE) != 0 and (flags & (MASTER_OUT | MASTER_BUMP)) == 0
        for i in range(2):
            r = master if i == 0 else slave
            if not (master_learns if i == 0 else slave_learns):
                _advance(r, False)
                continue
            if i == 0:
                update, home, command, reward = not (skip_team_undo and undone_by_bar), m_home, m_command, m_reward
            else:
                update, home, command, reward = True, s_home, s_command, s_reward
            home = _learn(r, update, home, command, reward, terminated)
            if i == 0:
                m_home = home
            else:
                s_home = home
        m_ret += m_reward
        s_ret += s_reward
        violations += slave_fault or master_fault
        if terminated:
            success = True
            break
        if truncated:
            break
    return steps, m_ret, s_ret, success, violations
