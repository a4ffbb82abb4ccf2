"""One trial of the bar team (rvq.engine.bar.run_trial) for the numba kernels.

Each robot is an rvq.units.learner.Learner (CommandAgent.learner()): the agent's
parameters and own arrays, which it trains in place, with buffers of its own. ``act``, ``greedy`` and
``update`` are the reference agent's; a learning robot's observation is encoded once,
when observed, and reused by the next act (the reference encodes it twice, to the same
result).
"""

from __future__ import annotations


import numpy as np

from rvq.envs.bar_rules import (MASTER_ANSWERS, MASTER_BUMP, MASTER_OUT, MASTER_UNDONE, SLAVE_ANSWERS, bar_step,
                                observe_master, observe_slave, team_start)
from rvq.fast.jit import helper, kernel
from rvq.features.fcmac import encode_into
from rvq.units.commands import to_action
from rvq.units.learner import explore_offset, greedy, learn, same_values
from rvq.units.numerics import copy_into
from rvq.units.qlearning import behaviour_command, q_row, reset_greedy_memory


@helper
def _encode_current(r):
    o = r.o
    return encode_into(r.fc, o.obs, o.fcmac, o.indices, o.weights)


@helper
def _greedy(r, unstick):
    """CommandAgent.greedy on the current observation; ``unstick`` < 0 takes the config's remedy."""
    o = r.o
    greedy(r.p, r.tables, r.ws, _encode_current(r), o.indices, o.weights, o.obs,
           r.p.greedy_unstick if unstick < 0 else unstick == 1)


@helper
def _advance(r, learning):
    """The next observation (and, when learning, its encoding) becomes the current one."""
    o = r.o
    copy_into(o.obs, o.next_obs, o.obs.shape[0])
    if learning:
        copy_into(o.indices, o.next_indices, o.indices.shape[0])
        copy_into(o.weights, o.next_weights, o.weights.shape[0])


@helper
def _random_action(r, policy_rng):
    """The epsilon policy's random action, into r.ws.action."""
    action = r.ws.action
    for j in range(action.shape[0]):
        action[j] = np.float32(policy_rng.uniform(r.action_low[j], r.action_high[j]))


@helper
def _start(world, master, slave, env_rng):
    """run_trial's reset: the team's start, both robots' first observations, fresh greedy memories."""
    mx, my, sx, sy = team_start(world, env_rng, world.master_start_x, world.master_start_y, world.slave_start_x,
                                world.slave_start_y)
    observe_master(world, mx, my, master.o.obs)
    observe_slave(world, mx, my, sx, sy, slave.o.obs)
    reset_greedy_memory(master.ws)
    reset_greedy_memory(slave.ws)
    return mx, my, sx, sy


@helper
def _step(world, master, slave, env_rng, mx, my, sx, sy, step):
    """The team's step on both robots' actions; both next observations, and who answers for a fault."""
    mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated = bar_step(
        world, env_rng, mx, my, sx, sy, step, master.ws.action[0], slave.ws.action[0])
    observe_master(world, mx, my, master.o.next_obs)
    observe_slave(world, mx, my, sx, sy, slave.o.next_obs)
    master_fault = (flags & MASTER_ANSWERS) != 0
    slave_fault = (flags & SLAVE_ANSWERS) != 0
    return mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault


@kernel
def learn_trial(world, master, slave, master_rng, slave_rng, env_rng, max_cycles, shares_violations,
                shares_reward, master_fixed, skip_team_undo):
    """run_trial with learning on: ``(steps, master_return, slave_return, success, violations)``.

    A fixed master acts greedily and does not learn. Master and slave (robots 0 and 1, of
    one numba type) take turns through one loop body, so that each agent helper is
    inlined once. Numba copies a helper's code into every call site, and a helper's
    helpers into it first, at a cost that grows with the square of the code copied: so
    the agent's act and update are written out here rather than wrapped in helpers of
    their own, and learning and evaluation trials are two kernels, not one.
    """
    mx, my, sx, sy = _start(world, master, slave, env_rng)
    # not literals: typed as the constants 0 and -1 first, they had numba compile every called
    # rule that takes a home or a command (the SRV and the sojourn updates) a second time
    m_home, s_home, m_command, s_command = np.int64(0), np.int64(0), np.int64(-1), np.int64(-1)
    for i in range(2):
        if i == 1 or not master_fixed:
            home = _encode_current(master if i == 0 else slave)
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
            if i == 0 and master_fixed:
                _greedy(r, -1)
                continue
            # CommandAgent.act on the current observation (encoded as home)
            o, ws = r.o, r.ws
            rng = master_rng if i == 0 else slave_rng
            home = m_home if i == 0 else s_home
            q_row(r.p, r.tables, home, o.indices, o.weights, ws)
            command = behaviour_command(r.p, rng, ws.q_row, ws)
            if r.learn_units:
                explore_offset(r.p, r.tables, rng, home, o.indices, o.weights, command, ws)
            else:
                ws.offset[:] = 0.0
            to_action(r.p.centres, r.p.half_widths, r.p.action_low, r.p.action_high, r.p.circular, command,
                      ws.offset, ws.action)
            if i == 0:
                m_command = command
            else:
                s_command = command
        mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault = _step(
            world, master, slave, env_rng, mx, my, sx, sy, steps - 1)
        if shares_violations and slave_fault and not master_fault:
            m_reward += shares_reward
        # _undone_by_bar: undone by a bar fault, and not refused for the master's own move
        undone_by_bar = (flags & MASTER_UNDONE) != 0 and (flags & (MASTER_OUT | MASTER_BUMP)) == 0
        for i in range(2):
            r = master if i == 0 else slave
            if i == 0 and master_fixed:
                _advance(r, False)
                continue
            if i == 0:
                update, home, command, reward = not (skip_team_undo and undone_by_bar), m_home, m_command, m_reward
            else:
                update, home, command, reward = True, s_home, s_command, s_reward
            # CommandAgent.update for the transition to the next observation, which becomes the current one
            o, ws = r.o, r.ws
            next_home = encode_into(r.fc, o.next_obs, o.fcmac, o.next_indices, o.next_weights)
            if update:
                learn(r.p, r.tables, ws, home, o.indices, o.weights, command, ws.offset, reward, next_home,
                      o.next_indices, o.next_weights, terminated, not same_values(o.obs, o.next_obs), True,
                      r.learn_units)
            _advance(r, True)
            home = next_home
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


@kernel
def eval_trial(world, master, slave, env_rng, policy_rng, epsilon, unstick, max_cycles):
    """run_trial without learning: ``(steps, success)``.

    Each robot acts greedily (``unstick`` < 0 takes its config's remedy), or, with
    ``epsilon`` >= 0 (the epsilon policy), at random with that probability.
    """
    mx, my, sx, sy = _start(world, master, slave, env_rng)
    success = False
    steps = 0
    for steps in range(1, max_cycles + 1):
        for i in range(2):
            r = master if i == 0 else slave
            if epsilon >= 0.0 and policy_rng.random() < epsilon:
                _random_action(r, policy_rng)
            else:
                _greedy(r, unstick)
        mx, my, sx, sy, flags, m_reward, s_reward, terminated, truncated, master_fault, slave_fault = _step(
            world, master, slave, env_rng, mx, my, sx, sy, steps - 1)
        _advance(master, False)
        _advance(slave, False)
        if terminated:
            success = True
            break
        if truncated:
            break
    return steps, success
