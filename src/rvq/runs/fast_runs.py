"""One seed on the compiled engine (rvq.compiled): the reference's seed, bit for bit.

Each function builds the same agents and environments from the same seeds as its reference
counterpart (rvq.runs.navigation.train_seed, rvq.runs.bar.train_team / evaluate_team)
and hands them to the numba kernels, which train the agents' own arrays with the same random
draws; the SeedRun and the saved agents are the reference's. ``cfg`` is the same duck-typed
config as the reference's (see those modules for what is read).

The calls into the compiled engine are :func:`run_navigation`, :func:`bar_trials` and
:func:`pretrain_master`, so a change of the kernels' signatures is adapted here alone. A bar
team's run is rvq.runs.bar's own loop (``trial_loop``) over the compiled trials.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from rvq import compiled
from rvq.agents import make_agent
from rvq.agents.agent_file import overflowed_table
from rvq.envs.bar_layouts import master_min_steps
from rvq.errors import ConfigError, NumericError
from rvq.runs import bar
from rvq.runs.bar import make_team
from rvq.runs.episodes import EpisodeStats, SeedRun, save_seed_agent
from rvq.runs.navigation import checkpoint_metrics
from rvq.runs.seeding import run_seeds

# --- the kernels: their plans and records, and the calls ---------------------------------------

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
    """Per training episode, and per checkpoint x evaluation episode (greedy_aided, greedy, then epsilon)."""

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



class BarPlan(NamedTuple):
    """What a compiled trial reads of a bar config's run (rvq.compiled.bar_trial)."""

    max_cycles: int
    """run_trial's bound on a trial (and a pretraining episode's); the environment may truncate sooner."""
    shares_violations: bool
    shares_reward: float
    master_fixed: bool
    skip_team_undo: bool


def run_navigation(agent, env, eval_env, eval_rng: np.random.Generator, *, episodes: int, max_steps: int,
                   q_first_episodes: int, checkpoints: Sequence[int], eval_epsilon: float,
                   eval_epsilon_episodes: int) -> RunRecord:
    """train_seed's loop on ``agent`` in place (both environments after their seeding reset); the kernel's record."""
    k, box, a = compiled.kernels(), env.action_space, agent.learner()
    plan = RunPlan(int(episodes), int(max_steps), int(q_first_episodes), np.asarray(checkpoints, dtype=np.int64),
                   float(eval_epsilon), int(eval_epsilon_episodes), np.asarray(box.low, dtype=np.float64),
                   np.asarray(box.high, dtype=np.float64))
    record = run_record(plan.episodes, plan.checkpoints.shape[0], 2 + plan.eval_epsilon_episodes)
    k.train_run(a.fc, a.p, a.tables, a.ws, env.world(), agent.rng, env.np_random, eval_env.np_random, eval_rng,
                plan, a.o, record)
    return record


def bar_plan(cfg: Any) -> BarPlan:
    """The compiled trials' plan of a bar config's run.

    ``cfg``: ``master_shares_violations``, ``freeze_master``, ``master_skips_team_undo``,
    ``env.max_cycles``, ``env.violation_reward``.
    """
    return BarPlan(int(cfg.env.max_cycles), bool(cfg.master_shares_violations), float(cfg.env.violation_reward),
                   bool(cfg.freeze_master), bool(cfg.master_skips_team_undo))


def _check_compiled_loop(cfg: Any) -> None:
    if not cfg.env.compiled_loop:  # rvq.runs.engines routes these to the Python loop; a direct call is refused
        raise ConfigError("the compiled loops run the paper's tasks only (no drawn gate, no moving goal); "
                          "run this one through rvq.runs.engines")


def _check_learning(master, slave) -> None:
    for agent in (master, slave):
        if not agent.learn_q:
            raise ConfigError("the fast engine trains bar teams with Q-learning on; use --engine reference")


def bar_trials(master, slave, env, eval_env, eval_rng: np.random.Generator, cfg: Any, learners=None):
    """The compiled trials of the team (rvq.compiled.bar_trial.team) on ``env`` and ``eval_env`` (after their
    seeding resets); ``learners``: the agents' Learners, if already made. ``cfg``: see bar_plan."""
    _check_learning(master, slave)
    m, s = learners or (master.learner(), slave.learner())
    return compiled.kernels().team(env.world(), eval_env.world(), m, s, master.rng, slave.rng, env.np_random,
                               eval_env.np_random, eval_rng, bar_plan(cfg))


def pretrain_master(master, m, pretrain_env, episodes: int, max_cycles: int) -> None:
    """bar.pretrain on the navigation run's kernel (``m`` the master's Learner): its training episodes, no evaluation."""
    box = pretrain_env.action_space
    # units_learn is "episode >= q_first_episodes": always, or never, as the master's own setting says
    plan = RunPlan(int(episodes), int(max_cycles), 0 if m.learn_units else int(episodes), np.zeros(0, dtype=np.int64),
                   0.0, 0, np.asarray(box.low, dtype=np.float64), np.asarray(box.high, dtype=np.float64))
    rng = pretrain_env.np_random  # the evaluations' Generators, never drawn from: there is no checkpoint
    compiled.kernels().train_run(m.fc, m.p, m.tables, m.ws, pretrain_env.world(), master.rng, rng, rng, rng, plan,
                                 m.o, run_record(plan.episodes, 0, 2))


def _team_checkpoint(trials, cfg: Any, min_steps: int) -> dict:
    """bar.evaluate_team on the compiled trials (``cfg``: ``eval_epsilon``, ``eval_epsilon_episodes``)."""
    aided = trials.evaluate(-1.0, 1)  # played before the plain trial, as the reference engine does
    greedy = {"greedy": trials.evaluate(-1.0, 0), "greedy_aided": aided}
    eps = [trials.evaluate(float(cfg.eval_epsilon), -1) for _ in range(cfg.eval_epsilon_episodes)]
    return bar.team_metrics(greedy, eps, min_steps)


# --- navigation ----------------------------------------------------------------------------


def train_navigation_seed(cfg: Any, seed: int, agent_dir: Path | None) -> SeedRun:
    _check_compiled_loop(cfg)
    # the same objects, seeds and resets as train_seed, so the kernels draw the same numbers
    env_seed, agent_seed, eval_seed, eval_policy_seed = run_seeds(cfg.base_seed, seed, 4)
    env, eval_env = cfg.env.make(), cfg.env.make()
    kind, agent_cfg = cfg.agent_kind_and_config()
    # the kernels run their own loop over the agent's arrays: its own steps are never called
    agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=agent_seed, engine="reference")
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    checkpoints = cfg.checkpoints
    record = run_navigation(
        agent, env, eval_env, eval_rng, episodes=cfg.episodes, max_steps=cfg.env.max_episode_steps,
        q_first_episodes=cfg.q_first_episodes, checkpoints=checkpoints, eval_epsilon=cfg.eval_epsilon,
        eval_epsilon_episodes=cfg.eval_epsilon_episodes)
    check_finite(agent)
    episodes = {"steps": record.steps, "return": record.returns, "success": record.success,
                "path_length": record.path_length, "bumps": record.bumps}
    wins = np.flatnonzero(record.success)
    first_success = int(wins[0]) + 1 if wins.size else None
    evaluations = [
        {"episode": episode, **_navigation_checkpoint(record, i, env.optimal_path_length)}
        for i, episode in enumerate(checkpoints)
    ]
    path = save_seed_agent(agent, agent_dir, seed)
    return SeedRun(seed, episodes, evaluations, first_success, path)


def _navigation_checkpoint(record, i: int, optimal: float) -> dict:
    def stats(e: int) -> EpisodeStats:
        # only steps, success and path length enter the metrics
        return EpisodeStats(int(record.eval_steps[i, e]), 0.0, bool(record.eval_success[i, e]),
                            float(record.eval_path_length[i, e]), 0)

    greedy = {"greedy": stats(1), "greedy_aided": stats(0)}
    return checkpoint_metrics(greedy, [stats(e) for e in range(2, record.eval_steps.shape[1])], optimal)


# --- the bar -------------------------------------------------------------------------------


def train_bar_seed(cfg: Any, agent_dir: Path | None, seed: int) -> SeedRun:
    """rvq.runs.bar.train_seed on the compiled engine."""
    run, master, slave = train_team(cfg, seed)
    if agent_dir is not None:  # as bar.train_seed saves them
        agent_dir.mkdir(parents=True, exist_ok=True)
        master.save(agent_dir / f"seed_{seed:03d}_master.npz", role="master")
        slave.save(agent_dir / f"seed_{seed:03d}_slave.npz", role="slave")
        run.agent_path = str(agent_dir / f"seed_{seed:03d}_master.npz")
    return run


def train_team(cfg: Any, seed: int, master=None, slave=None, env_overrides: dict | None = None):
    """rvq.runs.bar.train_team on the compiled engine: the same (SeedRun, master, slave)."""
    _check_compiled_loop(cfg)
    # the same objects, seeds and resets as bar.train_team, so the kernels draw the same numbers
    env_seed, agent_seed, slave_seed, eval_seed, eval_policy_seed, pre_seed = run_seeds(cfg.base_seed, seed, 6)
    env, eval_env = cfg.env.make(**(env_overrides or {})), cfg.env.make(**(env_overrides or {}))
    pretrain = 0
    if master is None:
        master, slave = make_team(cfg, env, agent_seed, slave_seed)
        pretrain = cfg.pretrain_master
    _check_learning(master, slave)
    learners = master.learner(), slave.learner()
    if pretrain:  # bar.pretrain's environment and seeding
        pretrain_env = cfg.env.master_alone()
        pretrain_env.reset(seed=pre_seed)
        pretrain_master(master, learners[0], pretrain_env, pretrain, int(cfg.env.max_cycles))
    min_steps = master_min_steps(cfg.env.master_layout(), cfg.env.master_step)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    trials = bar_trials(master, slave, env, eval_env, eval_rng, cfg, learners)
    run = bar.trial_loop(seed, cfg.trials, cfg.checkpoints, trials.learn, lambda: _team_checkpoint(trials, cfg, min_steps))
    check_finite(master, slave)
    return run, master, slave


def check_finite(*agents) -> None:
    """Refuse a run whose tables overflowed, as the reference does (NumericError), so none of its results is kept.

    The reference refuses the update that leaves a table not finite; the kernels' loops do not check at
    every step, so the compiled engine refuses the run at its end instead."""
    for agent in agents:
        name = overflowed_table(agent.arrays())
        if name is not None:
            raise NumericError(f"the {agent.kind} agent's {name!r} table is no longer finite after this run "
                               "(a reward or value overflowed)")


def evaluate_team(cfg: Any, env, master, slave, min_steps: int, rng: np.random.Generator) -> dict:
    """rvq.runs.bar.evaluate_team on the compiled engine (``env`` after its seeding reset)."""
    _check_compiled_loop(cfg)
    return _team_checkpoint(bar_trials(master, slave, env, env, rng, cfg), cfg, min_steps)
