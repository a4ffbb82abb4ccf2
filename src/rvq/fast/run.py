"""A whole navigation training run as one numba kernel (rvq.experiments.navigation.train_seed).

:func:`run_navigation` takes the reference objects a run is made of (the agent, the two
environments after their seeding reset, the epsilon policy's Generator), trains the
agent's own arrays in place and returns the raw per-episode and per-checkpoint numbers;
rvq.experiments.engines turns them into a SeedRun. The kernel releases the GIL, so runs
of different seeds can share a process, one thread each.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rvq.agents.base import CommandAgent
from rvq.envs.navigation import NavigationEnv
from rvq.fast.agent import agent_params, agent_tables, workspace
from rvq.fast.episodes import eval_episode, learn_episode, observations
from rvq.fast.fcmac import fcmac_tables
from rvq.fast.jit import kernel


class RunPlan(NamedTuple):
    episodes: int
    max_steps: int
    q_first_episodes: int
    checkpoints: np.ndarray
    """Episode numbers (1-based, increasing) after which to evaluate."""
    eval_epsilon: float
    eval_epsilon_episodes: int
    random_low: np.ndarray
    random_high: np.ndarray
    """The action box the epsilon policy draws its random actions from."""


class RunRecord(NamedTuple):
    """Per training episode, and per checkpoint x evaluation episode (greedy, greedy_plain, then epsilon)."""

    steps: np.ndarray
    returns: np.ndarray
    success: np.ndarray
    path_length: np.ndarray
    bumps: np.ndarray
    eval_steps: np.ndarray
    eval_success: np.ndarray
    eval_path_length: np.ndarray


def run_record(episodes: int, checkpoints: int, eval_episodes: int) -> RunRecord:
    shape = (checkpoints, eval_episodes)
    return RunRecord(np.zeros(episodes, dtype=np.int64), np.zeros(episodes), np.zeros(episodes, dtype=np.bool_),
                     np.zeros(episodes), np.zeros(episodes, dtype=np.int64), np.zeros(shape, dtype=np.int64),
                     np.zeros(shape, dtype=np.bool_), np.zeros(shape))


@kernel
def train_run(fc, p, tables, ws, world, agent_rng, env_rng, eval_env_rng, eval_policy_rng, plan, o, record):
    """train_seed's loop: the training episodes, and the evaluations at the checkpoints."""
    checkpoint = 0
    for ep in range(plan.episodes):
        steps, total, success, path, bumps = learn_episode(
            fc, p, tables, ws, world, agent_rng, env_rng, plan.max_steps, ep >= plan.q_first_episodes, o)
        record.steps[ep], record.returns[ep], record.success[ep] = steps, total, success
        record.path_length[ep], record.bumps[ep] = path, bumps
        if checkpoint == plan.checkpoints.shape[0] or plan.checkpoints[checkpoint] != ep + 1:
            continue
        for e in range(2 + plan.eval_epsilon_episodes):
            if e == 0:  # "greedy": with the deadlock remedy
                unstick, epsilon = True, -1.0
            elif e == 1:  # "greedy_plain": without it
                unstick, epsilon = False, -1.0
            else:  # the epsilon policy, with the config's remedy
                unstick, epsilon = p.greedy_unstick, plan.eval_epsilon
            steps, success, path = eval_episode(fc, p, tables, ws, world, eval_env_rng, eval_policy_rng,
                                                plan.max_steps, unstick, epsilon, plan.random_low,
                                                plan.random_high, o)
            record.eval_steps[checkpoint, e] = steps
            record.eval_success[checkpoint, e] = success
            record.eval_path_length[checkpoint, e] = path
        checkpoint += 1


def run_navigation(agent: CommandAgent, env: NavigationEnv, eval_env: NavigationEnv,
                   eval_policy_rng: np.random.Generator, *, episodes: int, max_steps: int, q_first_episodes: int,
                   checkpoints: Sequence[int], eval_epsilon: float, eval_epsilon_episodes: int) -> RunRecord:
    """Train ``agent`` in place, drawing from the same Generators as the reference run."""
    box = env.action_space
    plan = RunPlan(int(episodes), int(max_steps), int(q_first_episodes), np.asarray(checkpoints, dtype=np.int64),
                   float(eval_epsilon), int(eval_epsilon_episodes), box.low.astype(np.float64),
                   box.high.astype(np.float64))
    record = run_record(plan.episodes, plan.checkpoints.shape[0], 2 + plan.eval_epsilon_episodes)
    train_run(fcmac_tables(agent.fcmac), agent_params(agent), agent_tables(agent), workspace(agent),
              env.world(), agent.rng, env.np_random, eval_env.np_random, eval_policy_rng, plan,
              observations(agent), record)
    return record
