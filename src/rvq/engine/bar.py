"""One bar team's seed on the reference engine (Section IV, second half; Figs. 6-7).

The master (``robot_0``) and the slave (``robot_1``) are independent learners acting and
updating simultaneously, as in the paper; the remedies of Section V (pretraining the
master, sharing the bar's faults, skipping the master's update on a move the bar undid)
are options of the config (rvq.experiments.bar.BarConfig).

``cfg`` is duck-typed (rvq.experiments.bar.BarConfig is one); these read its ``agent``,
``base_seed``, ``trials``, ``checkpoints``, ``pretrain_master``, ``freeze_master``,
``master_shares_violations``, ``master_skips_team_undo``, ``eval_epsilon``,
``eval_epsilon_episodes``, ``eval_held_out``, ``master`` and ``slave`` (each with ``for_kind(agent)``, the
robot's agent config), and ``env``: a rvq.envs.bar_carry.BarCarryConfig with ``make(**overrides)``
(the team's environment) and ``master_alone()`` (the master's pretraining environment).

``agent_engine`` (``train_team``, ``train_seed``): the agents' own steps, ``reference`` or
``fast`` (compiled, the same numbers): a drawn gate has no compiled loop (rvq.engine.runs),
so its runs step this loop with compiled agents.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from rvq.agents import make_agent
from rvq.engine import episodes, monitor
from rvq.engine.episodes import SeedRun
from rvq.engine.seeding import run_seeds
from rvq.envs.bar_carry import MASTER, SLAVE
from rvq.envs.bar_layouts import load_bar_layout, master_min_steps
from rvq.errors import ConfigError


def make_team(cfg: Any, env, agent_seed: int, slave_seed: int, agent_engine: str = "reference"):
    for name, robot, agents in (("master", MASTER, cfg.master), ("slave", SLAVE, cfg.slave)):
        dims = env.observation_space(robot).shape[0]
        grid = agents.for_kind(cfg.agent).grid
        if len(grid) not in (1, dims):  # the slave's state depends on env.slave_observation: say so, not just the sizes
            raise ConfigError(
                f"{name}.{cfg.agent}.grid has {len(grid)} entries but the {name} observes {dims} numbers "
                f"(env.slave_observation = {cfg.env.slave_observation!r}); give one per number, e.g. "
                f"--set {name}.{cfg.agent}.grid=[{','.join(['5'] * dims)}]")
    # interpreted steps by default: the reference's trials run them; the compiled engine reads only their arrays
    master = make_agent(cfg.agent, env.observation_space(MASTER), env.action_space(MASTER),
                        cfg.master.for_kind(cfg.agent), seed=agent_seed, engine=agent_engine)
    slave = make_agent(cfg.agent, env.observation_space(SLAVE), env.action_space(SLAVE),
                       cfg.slave.for_kind(cfg.agent), seed=slave_seed, engine=agent_engine)
    return master, slave


class TrialStats(NamedTuple):
    """A learning trial's outcome (a tuple, as the compiled trial returns it)."""

    steps: int
    master_return: float
    slave_return: float
    success: bool
    violations: int


def run_trial(env, master, slave, *, mode: str, max_cycles: int, shares_violations: bool = False,
              violation_reward: float = 0.0, rng: np.random.Generator | None = None, epsilon: float = 0.05,
              trace: list | None = None, master_fixed: bool = False, skip_team_undo: bool = False,
              until: Callable[[Any], bool] | None = None) -> TrialStats:
    """One trial of the team; ``learn`` explores and updates both, ``greedy``/``epsilon`` evaluate.

    Compiled twins: rvq.fast.bar_trial.learn_trial and eval_trial.

    ``master_fixed`` (learning mode only): the master acts greedily and does not learn.
    ``skip_team_undo``: the master does not learn from a step that the bar undid.
    ``until``: sees both robots' observations, one after the other, after the reset and every step,
    and ends the trial (as a truncation) where it answers True (rvq.engine.episodes.CycleWatch).
    """
    obs, infos = env.reset()
    master.reset()
    slave.reset()
    if trace is not None:
        trace.append((infos[MASTER]["position"], infos[SLAVE]["position"]))
    if until is not None:
        until(np.concatenate([obs[MASTER], obs[SLAVE]]))
    m_ret = s_ret = 0.0
    violations = 0
    success = False
    steps = 0
    for steps in range(1, max_cycles + 1):
        actions = {}
        for name, agent in ((MASTER, master), (SLAVE, slave)):
            if mode == "learn" and not (master_fixed and agent is master):
                actions[name] = agent.act(obs[name])
            elif mode == "epsilon" and rng.random() < epsilon:
                space = env.action_space(name)
                actions[name] = rng.uniform(space.low, space.high).astype(np.float32)
            else:
                actions[name] = agent.greedy(obs[name])
        next_obs, rewards, terms, truncs, infos = env.step(actions)
        m_reward = rewards[MASTER]
        slave_fault = infos[SLAVE]["violation"] is not None
        if shares_violations and slave_fault and infos[MASTER]["violation"] is None:
            m_reward += violation_reward
        if mode == "learn" and not master_fixed and not (skip_team_undo and _undone_by_bar(infos[MASTER]["violation"])):
            master.update(obs[MASTER], actions[MASTER], m_reward, next_obs[MASTER], terms[MASTER], truncs[MASTER])
        if mode == "learn":
            slave.update(obs[SLAVE], actions[SLAVE], rewards[SLAVE], next_obs[SLAVE], terms[SLAVE], truncs[SLAVE])
        m_ret += m_reward
        s_ret += rewards[SLAVE]
        violations += slave_fault or infos[MASTER]["violation"] is not None
        if trace is not None:
            trace.append((infos[MASTER]["position"], infos[SLAVE]["position"]))
        obs = next_obs
        if terms[MASTER]:
            success = True
            break
        if truncs[MASTER] or (until is not None and until(np.concatenate([obs[MASTER], obs[SLAVE]]))):
            break
    return TrialStats(steps, m_ret, s_ret, success, violations)


def _undone_by_bar(violation: str | None) -> bool:
    """The master's move was undone by a bar fault, not by its own bump or leaving the field."""
    return violation is not None and all(v.startswith("bar_") for v in violation.split("+"))


def evaluate_team(cfg: Any, env, master, slave, min_steps: int, rng: np.random.Generator) -> dict:
    played = {}
    # the aided trial first, as it always was, so the evaluation environment's draws are unchanged
    for label, flag in (("greedy_aided", True), ("greedy", False)):
        saved = (master.config, slave.config)
        master.config = dataclasses.replace(master.config, greedy_unstick=flag)
        slave.config = dataclasses.replace(slave.config, greedy_unstick=flag)
        g = run_trial(env, master, slave, mode="greedy", max_cycles=cfg.env.max_cycles)
        master.config, slave.config = saved
        played[label] = (g.steps, g.success)
    greedy = {"greedy": played["greedy"], "greedy_aided": played["greedy_aided"]}  # the policy as learned first
    eps = [run_trial(env, master, slave, mode="epsilon", max_cycles=cfg.env.max_cycles, rng=rng,
                     epsilon=cfg.eval_epsilon) for _ in range(cfg.eval_epsilon_episodes)]
    return team_metrics(greedy, [(e.steps, e.success) for e in eps], min_steps)


def team_metrics(greedy: dict[str, tuple[int, bool]], eps: Sequence[tuple[int, bool]], min_steps: int) -> dict:
    """A checkpoint's metrics from its greedy trials' ``(steps, success)`` (by label) and its epsilon-policy ones.

    Shared with the compiled engine (rvq.engine.fast_runs), which runs the same trials.
    """
    out: dict = {}
    for label, (steps, success) in greedy.items():
        out[f"{label}_success"] = float(success)
        out[f"{label}_steps"] = float(steps) if success else math.nan
        out[f"{label}_step_ratio"] = steps / min_steps if success else math.nan
    out["epsilon_success"] = float(np.mean([success for _, success in eps]))
    ok = [steps for steps, success in eps if success]
    out["epsilon_steps"] = float(np.median(ok)) if ok else math.nan
    return out


def pretrain(cfg: Any, master, env_seed: int) -> None:
    """The master alone on the same field for ``pretrain_master`` episodes."""
    nav = cfg.env.master_alone()
    nav.reset(seed=env_seed)
    for _ in range(cfg.pretrain_master):
        episodes.run_episode(nav, master, mode="learn", max_steps=cfg.env.max_cycles)


def train_team(cfg: Any, seed: int, master=None, slave=None, env_overrides: dict | None = None,
               agent_engine: str = "reference"):
    """Train one team (a fresh one, or the given agents) for ``cfg.trials``; returns (SeedRun, master, slave).

    The compiled engine runs the same :func:`trial_loop` (rvq.engine.fast_runs.train_team), with
    the master's pretraining on rvq.fast.episodes."""
    env_seed, agent_seed, slave_seed, eval_seed, eval_policy_seed, pre_seed = run_seeds(cfg.base_seed, seed, 6)
    env, eval_env = cfg.env.make(**(env_overrides or {})), cfg.env.make(**eval_overrides(cfg, env_overrides))
    if master is None:
        master, slave = make_team(cfg, env, agent_seed, slave_seed, agent_engine)
        if cfg.pretrain_master:
            pretrain(cfg, master, pre_seed)
    min_steps = master_min_steps(load_bar_layout(cfg.env.layout), cfg.env.master_step)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)

    def learn() -> TrialStats:
        return run_trial(env, master, slave, mode="learn", max_cycles=cfg.env.max_cycles,
                         shares_violations=cfg.master_shares_violations, violation_reward=cfg.env.violation_reward,
                         master_fixed=cfg.freeze_master, skip_team_undo=cfg.master_skips_team_undo)

    run = trial_loop(seed, cfg.trials, cfg.checkpoints, learn,
                     lambda: evaluate_team(cfg, eval_env, master, slave, min_steps, eval_rng))
    return run, master, slave


def trial_loop(seed: int, trials: int, checkpoints: Sequence[int], learn: Callable[[], tuple],
               evaluate: Callable[[], dict]) -> SeedRun:
    """A team's run on either engine: ``trials`` calls of ``learn`` (a trial's TrialStats, or its
    tuple), and ``evaluate`` (a checkpoint's metrics) after each trial that ``checkpoints`` names.

    The reference's trials are :func:`run_trial`'s; the compiled engine's are rvq.fast.bar_trial's.
    """
    cols = {k: np.zeros(trials, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("slave_return", np.float64), ("success", np.bool_),
             ("violations", np.int64))}
    steps, master_return, slave_return = cols["steps"], cols["return"], cols["slave_return"]
    wins, violations = cols["success"], cols["violations"]
    rows, first_success = [], None
    marks = set(checkpoints)
    for trial in range(trials):
        n, m_ret, s_ret, success, faults = learn()
        steps[trial], master_return[trial], slave_return[trial], wins[trial], violations[trial] = (
            n, m_ret, s_ret, success, faults)
        if success and first_success is None:
            first_success = trial + 1
        if trial + 1 in marks:
            rows.append({"episode": trial + 1, **evaluate()})
            monitor.checkpoint_done(seed, rows[-1])
        monitor.episode_done(seed)
    return SeedRun(seed, cols, rows, first_success)


def eval_overrides(cfg: Any, env_overrides: dict | None) -> dict:
    """The evaluation environment's overrides: the run's, and the held-out gates with ``cfg.eval_held_out``."""
    return {**(env_overrides or {}), **({"gate_draw": "held_out"} if cfg.eval_held_out else {})}


def train_seed(cfg: Any, agent_dir: Path | None, seed: int, agent_engine: str = "reference") -> SeedRun:
    run, master, slave = train_team(cfg, seed, agent_engine=agent_engine)
    if agent_dir is not None:
        agent_dir.mkdir(parents=True, exist_ok=True)
        master.save(agent_dir / f"seed_{seed:03d}_master.npz", role="master")
        slave.save(agent_dir / f"seed_{seed:03d}_slave.npz", role="slave")
        run.agent_path = str(agent_dir / f"seed_{seed:03d}_master.npz")
    return run
