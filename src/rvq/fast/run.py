"""A whole navigation training run as one numba kernel (rvq.engine.navigation.train_seed).

:func:`run_navigation` takes what a run is made of as plain tuples and Generators (the
agent's parts, the environment's world, the environments' and the epsilon policy's
Generators), trains the agent's own arrays in place and returns the raw per-episode and
per-checkpoint numbers, which the engine layer turns into a SeedRun. The kernel releases the GIL, so runs
of different seeds can share a process, one thread each.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rvq.fast.episodes import eval_episode, learn_episode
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


def run_navigation(agent, agent_rng: np.random.Generator, world, env_rng: np.random.Generator, eval_env_rng: np.random.Generator,
                   eval_policy_rng: np.random.Generator, *, episodes: int, max_steps: int, q_first_episodes: int,
                   checkpoints: Sequence[int], eval_epsilon: float, eval_epsilon_episodes: int,
                   random_low: np.ndarray, random_high: np.ndarray) -> RunRecord:
    """Train the agent's arrays in place, drawing from the same Generators as the reference run.

    ``agent`` is an rvq.units.learner.Learner (CommandAgent.learner()), ``world`` is the navigation environment's (rvq.envs.navigation), the Generators the
    environments' after their seeding reset; ``random_low`` / ``random_high`` the action
    box the epsilon policy draws from.
    """
    plan = RunPlan(int(episodes), int(max_steps), int(q_first_episodes), np.asarray(checkpoints, dtype=np.int64),
                   float(eval_epsilon), int(eval_epsilon_episodes), np.asarray(random_low, dtype=np.float64),
                   np.asarray(random_high, dtype=np.float64))
    record = run_record(plan.episodes, plan.checkpoints.shape[0], 2 + plan.eval_epsilon_episodes)
    train_run(agent.fc, agent.p, agent.tables, agent.ws, world, agent_rng, env_rng, eval_env_rng, eval_policy_rng,
              plan, agent.o, record)
    return record
