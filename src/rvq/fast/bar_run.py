"""A whole bar team's training (rvq.experiments.bar.train_team) and evaluation as a numba kernel.

:func:`run_bar_team` takes the reference objects a run is made of (both agents, the
environments after their seeding reset, the epsilon policy's Generator), trains the
agents' own arrays in place and returns the raw per-trial and per-checkpoint numbers;
rvq.experiments.bar_engine turns them into a SeedRun. :func:`evaluate_bar_team` is
evaluate_team alone (the transfer's zero-shot test). Both run :func:`team_run`, which
releases the GIL, so seeds can run on threads.

The master's pretraining episodes are the navigation kernel's, called from Python: a
call costs about 0.05 ms, while a kernel calling it would be compiled with its code again.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rvq.agents.base import CommandAgent
from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.navigation import NavigationEnv
from rvq.errors import ConfigError
from rvq.fast.bar_trial import Robot, eval_trial, learn_trial, robot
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


def bar_plan(cfg, trials: int, checkpoints: Sequence[int], pretrain: int) -> BarPlan:
    """The plan of a rvq.experiments.bar.BarConfig's run."""
    return BarPlan(int(trials), int(pretrain), int(cfg.env.max_cycles), np.asarray(checkpoints, dtype=np.int64),
                   float(cfg.eval_epsilon), int(cfg.eval_epsilon_episodes), bool(cfg.master_shares_violations),
                   float(cfg.env.violation_reward), bool(cfg.freeze_master), bool(cfg.master_skips_team_undo))


class _Team(NamedTuple):
    master: Robot
    slave: Robot
    master_rng: np.random.Generator
    slave_rng: np.random.Generator


def _team(master: CommandAgent, slave: CommandAgent) -> _Team:
    for agent in (master, slave):
        if not agent.learn_q:
            raise ConfigError("the fast engine trains bar teams with Q-learning on; use --engine reference")
    return _Team(robot(master), robot(slave), master.rng, slave.rng)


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


def run_bar_team(master: CommandAgent, slave: CommandAgent, env: BarCarryEnv, eval_env: BarCarryEnv,
                 pretrain_env: NavigationEnv | None, eval_policy_rng: np.random.Generator, plan: BarPlan) -> BarRecord:
    """train_team's loop on both agents in place, drawing from the same Generators as the reference.

    ``pretrain_env``: the master's pretraining environment after its seeding reset (None without pretraining).
    """
    team = _team(master, slave)
    world, eval_world = env.world(), eval_env.world()
    if plan.pretrain:
        m, nav = team.master, pretrain_env.world()
        for _ in range(plan.pretrain):
            learn_episode(m.fc, m.p, m.tables, m.ws, nav, team.master_rng, pretrain_env.np_random, plan.max_cycles,
                          m.learn_units, m.o)
    record = bar_record(plan.trials, plan.checkpoints.shape[0], 2 + plan.eval_epsilon_episodes)
    team_run(world, eval_world, team.master, team.slave, team.master_rng, team.slave_rng, env.np_random,
             eval_env.np_random, eval_policy_rng, plan, record)
    return record


def evaluate_bar_team(master: CommandAgent, slave: CommandAgent, env: BarCarryEnv, policy_rng: np.random.Generator,
                      plan: BarPlan) -> BarRecord:
    """One evaluation (the record's only checkpoint row) on ``env``, after its seeding reset."""
    team = _team(master, slave)
    plan = plan._replace(trials=0, checkpoints=np.zeros(1, dtype=np.int64))  # evaluate before any trial
    record = bar_record(0, 1, 2 + plan.eval_epsilon_episodes)
    world = env.world()
    team_run(world, world, team.master, team.slave, team.master_rng, team.slave_rng, env.np_random, env.np_random,
             policy_rng, plan, record)
    return record
