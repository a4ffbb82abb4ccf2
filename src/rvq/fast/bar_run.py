"""A whole bar team's training (rvq.engine.bar.train_team) and evaluation as a numba kernel.

:func:`run_bar_team` takes what a run is made of as plain tuples and Generators (both
agents' parts, the environments' worlds and Generators after their seeding reset, the
epsilon policy's Generator), trains the agents' own arrays in place and returns the raw
per-trial and per-checkpoint numbers, which the engine layer turns into a SeedRun. :func:`evaluate_bar_team` is
evaluate_team alone (the transfer's zero-shot test). Both run :func:`team_run`, which
releases the GIL, so seeds can run on threads.

The master's pretraining episodes are the navigation kernel's, called from Python: a
call costs about 0.05 ms, while a kernel calling it would be compiled with its code again.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.fast.bar_trial import eval_trial, learn_trial
from rvq.fast.episodes import learn_episode
from rvq.fast.jit import kernel


class BarPlan(NamedTuple):
    trials: int
    pretrain: int
    max_cycles: int
    """run_trial's bound on a trial (and a pretraining episode's); the environment may truncate sooner."""
    checkpoints: np.ndarray
    eval_epsilon: float
    eval_epsilon_episodes: int
    shares_violations: bool
    shares_reward: float
    master_fixed: bool
    skip_team_undo: bool


class BarRecord(NamedTuple):
    """Per trial, and per checkpoint x evaluation trial (greedy, greedy_plain, then epsilon)."""

    steps: np.ndarray
    master_return: np.ndarray
    slave_return: np.ndarray
    success: np.ndarray
    violations: np.ndarray
    eval_steps: np.ndarray
    eval_success: np.ndarray


def bar_record(trials: int, checkpoints: int, eval_trials: int) -> BarRecord:
    shape = (checkpoints, eval_trials)
    return BarRecord(np.zeros(trials, dtype=np.int64), np.zeros(trials), np.zeros(trials),
                     np.zeros(trials, dtype=np.bool_), np.zeros(trials, dtype=np.int64),
                     np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=np.bool_))


@kernel
def team_run(world, eval_world, master, slave, master_rng, slave_rng, env_rng, eval_env_rng, eval_policy_rng, plan,
             record):
    """train_team's trials, and evaluate_team's whenever ``plan.checkpoints`` names the trials done so far."""
    checkpoint = 0
    for trial in range(plan.trials + 1):
        if checkpoint < plan.checkpoints.shape[0] and plan.checkpoints[checkpoint] == trial:
            for e in range(2 + plan.eval_epsilon_episodes):
                if e < 2:  # "greedy" with the deadlock remedy, "greedy_plain" without it
                    epsilon, unstick = -1.0, 1 - e
                else:  # the epsilon policy, each robot with its config's remedy
                    epsilon, unstick = plan.eval_epsilon, -1
                steps, success = eval_trial(eval_world, master, slave, eval_env_rng, eval_policy_rng, epsilon,
                                            unstick, plan.max_cycles)
                record.eval_steps[checkpoint, e] = steps
                record.eval_success[checkpoint, e] = success
            checkpoint += 1
        if trial == plan.trials:
            break
        steps, m_ret, s_ret, success, violations = learn_trial(
            world, master, slave, master_rng, slave_rng, env_rng, plan.max_cycles, plan.shares_violations,
            plan.shares_reward, plan.master_fixed, plan.skip_team_undo)
        record.steps[trial], record.master_return[trial], record.slave_return[trial] = steps, m_ret, s_ret
        record.success[trial], record.violations[trial] = success, violations


def run_bar_team(master, slave, master_rng: np.random.Generator, slave_rng: np.random.Generator, world, eval_world,
                 env_rng: np.random.Generator, eval_env_rng: np.random.Generator, eval_policy_rng: np.random.Generator,
                 plan: BarPlan, pretrain_world=None, pretrain_rng: np.random.Generator | None = None) -> BarRecord:
    """train_team's loop on both agents' arrays in place, drawing from the same Generators as the reference.

    ``master`` and ``slave`` are rvq.units.learner.Learner tuples (CommandAgent.learner()),
    the worlds the bar environments' (rvq.envs.bar_carry); with ``plan.pretrain`` episodes,
    ``pretrain_world`` and ``pretrain_rng`` are the master's navigation environment's.
    """
    if plan.pretrain:
        m = master
        for _ in range(plan.pretrain):
            learn_episode(m.fc, m.p, m.tables, m.ws, pretrain_world, master_rng, pretrain_rng, plan.max_cycles,
                          m.learn_units, m.o)
    record = bar_record(plan.trials, plan.checkpoints.shape[0], 2 + plan.eval_epsilon_episodes)
    team_run(world, eval_world, master, slave, master_rng, slave_rng, env_rng, eval_env_rng, eval_policy_rng, plan,
             record)
    return record


def evaluate_bar_team(master, slave, master_rng: np.random.Generator, slave_rng: np.random.Generator, world,
                      env_rng: np.random.Generator, policy_rng: np.random.Generator, plan: BarPlan) -> BarRecord:
    """One evaluation (the record's only checkpoint row) in ``world``, its Generator after the seeding reset."""
    plan = plan._replace(trials=0, checkpoints=np.zeros(1, dtype=np.int64))  # evaluate before any trial
    record = bar_record(0, 1, 2 + plan.eval_epsilon_episodes)
    team_run(world, world, master, slave, master_rng, slave_rng, env_rng, env_rng, policy_rng, plan, record)
    return record
