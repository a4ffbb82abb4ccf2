"""Whole navigation episodes as numba kernels (rvq.experiments.episodes.run_episode).

``learn_episode`` is ``mode="learn"`` (act, step, update), ``eval_episode`` is
``mode="greedy"`` and ``mode="epsilon"``. The robot's position is the environment's whole
state, so a reset is placing it at the start; a state is encoded once, when observed,
and reused by the next act (the reference encodes it twice, to the same result).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.agents.base import CommandAgent
from rvq.envs.navigation import in_goal, observe, step_robot
from rvq.fast import fcmac
from rvq.fast.agent import (behaviour_command, greedy_command, learn_q, q_row, q_row_after_learn_q,
                            reset_greedy_memory, to_action)
from rvq.fast.jit import kernel, leaf
from rvq.fast.units import explore_offset, learn_units, mean_offset


class Observations(NamedTuple):
    """The current and next observation and their FCMAC encodings (swapped after each step)."""

    obs: np.ndarray
    next_obs: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    next_indices: np.ndarray
    next_weights: np.ndarray
    fcmac: fcmac.FcmacScratch


def observations(agent: CommandAgent) -> Observations:
    n_obs, m = agent.fcmac.n_dims, agent.fcmac.n_active
    return Observations(np.zeros(n_obs, dtype=np.float32), np.zeros(n_obs, dtype=np.float32),
                        np.zeros(m, dtype=np.int64), np.zeros(m), np.zeros(m, dtype=np.int64), np.zeros(m),
                        fcmac.fcmac_scratch(agent.fcmac))


@leaf
def _same(a, b):
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


@kernel
def learn_episode(fc, p, tables, ws, world, agent_rng, env_rng, max_steps, units_learn, o):
    """One training episode: ``(steps, return, success, path_length, bumps)``."""
    obs, next_obs = o.obs, o.next_obs
    indices, weights, next_indices, next_weights = o.indices, o.weights, o.next_indices, o.next_weights
    x, y = world.start_x, world.start_y
    observe(world, x, y, obs)
    home = fcmac.encode(fc, obs, o.fcmac, indices, weights)
    reset_greedy_memory(ws)
    total, bumps, success, travelled = 0.0, 0, False, 0.0
    steps, command, row_kept = 0, 0, False
    for steps in range(1, max_steps + 1):
        if row_kept:  # the last update computed this row; it changed only the last command's column
            row = q_row_after_learn_q(tables, indices, weights, command, ws)
        else:
            row = q_row(p, tables, home, indices, weights, ws)
        command = behaviour_command(p, agent_rng, row, ws)
        if units_learn:
            offset = explore_offset(p, tables, agent_rng, home, indices, weights, command, ws)
        else:
            offset = ws.offset
            offset[:] = 0.0
        to_action(p, command, offset, ws.action)
        x, y, reward, terminated, bumped, moved = step_robot(world, env_rng, x, y, ws.action[0])
        if not bumped:
            travelled += moved
        observe(world, x, y, next_obs)
        next_home = fcmac.encode(fc, next_obs, o.fcmac, next_indices, next_weights)
        row_kept = False
        if not p.update_only_moved or not _same(obs, next_obs):
            row_kept = learn_q(p, tables, home, indices, weights, command, reward, next_home, next_indices,
                               next_weights, terminated, ws)
        if units_learn:
            learn_units(p, tables, home, indices, weights, command, offset, reward, next_indices, next_weights,
                        terminated, ws)
        total += reward
        bumps += bumped
        obs, next_obs = next_obs, obs
        indices, next_indices = next_indices, indices
        weights, next_weights = next_weights, weights
        home = next_home
        if terminated:
            success = in_goal(world, x, y)
            break
    return steps, total, success, travelled, bumps


@kernel
def eval_episode(fc, p, tables, ws, world, env_rng, policy_rng, max_steps, unstick, epsilon, random_low,
                 random_high, o):
    """One greedy (``epsilon < 0``) or epsilon-policy episode: ``(steps, success, path_length)``."""
    obs = o.obs
    x, y = world.start_x, world.start_y
    observe(world, x, y, obs)
    reset_greedy_memory(ws)
    success, travelled = False, 0.0
    steps = 0
    action = ws.action
    for steps in range(1, max_steps + 1):
        if epsilon >= 0.0 and policy_rng.random() < epsilon:
            for j in range(action.shape[0]):
                action[j] = np.float32(policy_rng.uniform(random_low[j], random_high[j]))
        else:
            home = fcmac.encode(fc, obs, o.fcmac, o.indices, o.weights)
            row = q_row(p, tables, home, o.indices, o.weights, ws)
            command = greedy_command(p, row, obs, ws, unstick)
            to_action(p, command, mean_offset(p, tables, home, o.indices, o.weights, command, ws), action)
        x, y, reward, terminated, bumped, moved = step_robot(world, env_rng, x, y, action[0])
        if not bumped:
            travelled += moved
        observe(world, x, y, obs)
        if terminated:
            success = in_goal(world, x, y)
            break
    return steps, success, travelled
