"""Two robots joined by a bar pass a gate (Section IV, second half; Figs. 6-7).

The master (``robot_0``) and the slave (``robot_1``) are independent learners acting and
updating simultaneously, as in the paper. The master sees only its own position and is
rewarded for reaching the goal; the slave sees its position and the master's relative
position and is rewarded for keeping the bar at its mid length (see rvq.envs.bar_carry).

Two remedies for the credit problem of Section V ("the master doesn't know the existence
of the slave") are options: ``pretrain_master`` trains the master alone first on the same
field (the paper's own schedule: Q first, then cooperation), and ``master_shares_violations``
charges the master for the team's bar faults too, so that it learns paths the slave can follow.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from rvq.agents import QConfig, RVQConfig, SRVQConfig, make_agent
from rvq.config import check_unit_interval
from rvq.envs.bar_carry import BarCarryConfig
from rvq.errors import ConfigError
from rvq.experiments.navigation import SeedRun
from rvq.experiments.runs import checkpoint_schedule
from rvq.experiments.seeding import run_seeds

MASTER, SLAVE = "robot_0", "robot_1"


@dataclass(frozen=True)
class BarEnvConfig(BarCarryConfig):
    """The bar environment's arguments (rvq.envs.bar_carry.BarCarryConfig) as the experiments use them.

    The one default that differs is the slave's observation: ``relative`` (its own position
    and the master's relative position) is the paper's slave state; the environment's own
    default, ``full``, suits a user who brings another learner.
    """

    slave_observation: Literal["full", "relative"] = "relative"

    def make(self, **overrides):
        from rvq.envs.bar_carry import BarCarryEnv

        return BarCarryEnv(config=self, **overrides)

    def master_alone(self):
        """A navigation environment on the same field for the master alone (pretraining)."""
        from rvq.envs.bar_layouts import load_bar_layout
        from rvq.envs.layouts import NavigationLayout
        from rvq.envs.navigation import NavigationEnv

        bar = load_bar_layout(self.layout)
        layout = NavigationLayout(name=f"{bar.name}-master", field=bar.field, obstacles=bar.obstacles,
                                  start=bar.master_start, goal=bar.goal)
        return NavigationEnv(layout=layout, step_length=self.master_step, goal_reward=self.goal_reward,
                             step_reward=self.step_reward, bump_reward=self.step_reward + self.violation_reward)


def _master_defaults() -> dict:
    return {"grid": (9, 5), "commands": 4, "q_features": "fcmac"}


def _slave_defaults() -> dict:
    return {"grid": (9, 5, 5, 5), "commands": 8, "q_features": "fcmac"}


@dataclass(frozen=True)
class RobotAgents:
    """The configurations one robot uses, one per agent kind."""

    rvq: RVQConfig = field(default_factory=RVQConfig)
    srv: SRVQConfig = field(default_factory=SRVQConfig)
    q: QConfig = field(default_factory=QConfig)

    def for_kind(self, kind: str):
        return {"rvq": self.rvq, "srv": self.srv, "q": self.q}[kind]


def _robot(defaults: dict) -> RobotAgents:
    return RobotAgents(RVQConfig(**defaults), SRVQConfig(**defaults), QConfig(**defaults))


@dataclass(frozen=True)
class BarConfig:
    """``rvq train bar``: both robots' agents, the budget of trials, seeds, remedies."""

    agent: Literal["rvq", "srv", "q"] = "rvq"
    """The agent kind of both robots: rvq, srv (the paper's comparison), or q (q4 master, q8 slave)."""
    seeds: int = 20
    trials: int = 600
    base_seed: int = 0
    eval_every: int = 50
    eval_epsilon: float = 0.05
    eval_epsilon_episodes: int = 10
    pretrain_master: int = 0
    """Trials of the master alone on the same field before the team trains (Section V's schedule)."""
    freeze_master: bool = False
    """The paper's "master's motivation is fixed": in team trials the master acts greedily and stops learning."""
    master_shares_violations: bool = False
    """Credit remedy: the master is also charged violation_reward for the bar faults the slave caused."""
    master_skips_team_undo: bool = True
    """Credit remedy: no master update on a step whose move the bar undid (not the master's own bump),
    so the master does not learn that its good moves fail because the slave lagged. rvq's default;
    False is the paper's simultaneous learning as written (docs/reproduction.md measures both)."""
    env: BarEnvConfig = field(default_factory=BarEnvConfig)
    master: RobotAgents = field(default_factory=lambda: _robot(_master_defaults()))
    slave: RobotAgents = field(default_factory=lambda: _robot(_slave_defaults()))

    def __post_init__(self) -> None:
        for name in ("seeds", "trials", "eval_every", "eval_epsilon_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.pretrain_master < 0:
            raise ConfigError(f"pretrain_master must be non-negative, got {self.pretrain_master}")
        check_unit_interval("eval_epsilon", self.eval_epsilon)

    @property
    def episodes(self) -> int:
        return self.trials

    @property
    def checkpoints(self) -> list[int]:
        return checkpoint_schedule(self.trials, self.eval_every)


def make_team(cfg: BarConfig, env, agent_seed: int, slave_seed: int):
    for name, robot, agents in (("master", MASTER, cfg.master), ("slave", SLAVE, cfg.slave)):
        dims = env.observation_space(robot).shape[0]
        grid = agents.for_kind(cfg.agent).grid
        if len(grid) != dims:  # the slave's state depends on env.slave_observation: say so, not just the sizes
            raise ConfigError(
                f"{name}.{cfg.agent}.grid has {len(grid)} entries but the {name} observes {dims} numbers "
                f"(env.slave_observation = {cfg.env.slave_observation!r}); give one per number, e.g. "
                f"--set {name}.{cfg.agent}.grid=[{','.join(['5'] * dims)}]")
    master = make_agent(cfg.agent, env.observation_space(MASTER), env.action_space(MASTER),
                        cfg.master.for_kind(cfg.agent), seed=agent_seed)
    slave = make_agent(cfg.agent, env.observation_space(SLAVE), env.action_space(SLAVE),
                       cfg.slave.for_kind(cfg.agent), seed=slave_seed)
    return master, slave


@dataclass(frozen=True)
class TrialStats:
    steps: int
    master_return: float
    slave_return: float
    success: bool
    violations: int


def run_trial(env, master, slave, *, mode: str, max_cycles: int, shares_violations: bool = False,
              violation_reward: float = 0.0, rng: np.random.Generator | None = None, epsilon: float = 0.05,
              trace: list | None = None, master_fixed: bool = False, skip_team_undo: bool = False) -> TrialStats:
    """One trial of the team; ``learn`` explores and updates both, ``greedy``/``epsilon`` evaluate.

    ``master_fixed`` (learning mode only): the master acts greedily and does not learn.
    ``skip_team_undo``: the master does not learn from a step that the bar undid.
    """
    obs, infos = env.reset()
    master.reset()
    slave.reset()
    if trace is not None:
        trace.append((infos[MASTER]["position"], infos[SLAVE]["position"]))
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
        if truncs[MASTER]:
            break
    return TrialStats(steps, m_ret, s_ret, success, violations)


def _undone_by_bar(violation: str | None) -> bool:
    """The master's move was undone by a bar fault, not by its own bump or leaving the field."""
    return violation is not None and all(v.startswith("bar_") for v in violation.split("+"))


def evaluate_team(cfg: BarConfig, env, master, slave, min_steps: int, rng: np.random.Generator) -> dict:
    out: dict = {}
    for label, flag in (("greedy", True), ("greedy_plain", False)):
        saved = (master.config, slave.config)
        master.config = dataclasses.replace(master.config, greedy_unstick=flag)
        slave.config = dataclasses.replace(slave.config, greedy_unstick=flag)
        g = run_trial(env, master, slave, mode="greedy", max_cycles=cfg.env.max_cycles)
        master.config, slave.config = saved
        out[f"{label}_success"] = float(g.success)
        out[f"{label}_steps"] = float(g.steps) if g.success else math.nan
        out[f"{label}_step_ratio"] = g.steps / min_steps if g.success else math.nan
    eps = [run_trial(env, master, slave, mode="epsilon", max_cycles=cfg.env.max_cycles, rng=rng,
                     epsilon=cfg.eval_epsilon) for _ in range(cfg.eval_epsilon_episodes)]
    out["epsilon_success"] = float(np.mean([e.success for e in eps]))
    ok = [e.steps for e in eps if e.success]
    out["epsilon_steps"] = float(np.median(ok)) if ok else math.nan
    return out


def pretrain(cfg: BarConfig, master, env_seed: int) -> None:
    """The master alone on the same field for ``pretrain_master`` episodes."""
    from rvq.experiments.episodes import run_episode

    nav = cfg.env.master_alone()
    nav.reset(seed=env_seed)
    for _ in range(cfg.pretrain_master):
        run_episode(nav, master, mode="learn", max_steps=cfg.env.max_cycles)


def train_team(cfg: BarConfig, seed: int, master=None, slave=None, env_overrides: dict | None = None):
    """Train one team (a fresh one, or the given agents) for ``cfg.trials``; returns (SeedRun, master, slave)."""
    from rvq.envs.bar_layouts import load_bar_layout, master_min_steps

    env_seed, agent_seed, slave_seed, eval_seed, eval_policy_seed, pre_seed = run_seeds(cfg.base_seed, seed, 6)
    env, eval_env = cfg.env.make(**(env_overrides or {})), cfg.env.make(**(env_overrides or {}))
    if master is None:
        master, slave = make_team(cfg, env, agent_seed, slave_seed)
        if cfg.pretrain_master:
            pretrain(cfg, master, pre_seed)
    min_steps = master_min_steps(load_bar_layout(cfg.env.layout), cfg.env.master_step)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    n = cfg.trials
    cols = {k: np.zeros(n, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("slave_return", np.float64), ("success", np.bool_),
             ("violations", np.int64))}
    checkpoints, first_success = [], None
    marks = set(cfg.checkpoints)
    for trial in range(n):
        stats = run_trial(env, master, slave, mode="learn", max_cycles=cfg.env.max_cycles,
                          shares_violations=cfg.master_shares_violations, violation_reward=cfg.env.violation_reward,
                          master_fixed=cfg.freeze_master, skip_team_undo=cfg.master_skips_team_undo)
        cols["steps"][trial], cols["return"][trial], cols["slave_return"][trial] = stats.steps, stats.master_return, stats.slave_return
        cols["success"][trial], cols["violations"][trial] = stats.success, stats.violations
        if stats.success and first_success is None:
            first_success = trial + 1
        if trial + 1 in marks:
            checkpoints.append({"episode": trial + 1, **evaluate_team(cfg, eval_env, master, slave, min_steps, eval_rng)})
    return SeedRun(seed, cols, checkpoints, first_success), master, slave


def train_seed(cfg: BarConfig, agent_dir: Path | None, seed: int) -> SeedRun:
    run, master, slave = train_team(cfg, seed)
    if agent_dir is not None:
        agent_dir.mkdir(parents=True, exist_ok=True)
        master.save(agent_dir / f"seed_{seed:03d}_master.npz")
        slave.save(agent_dir / f"seed_{seed:03d}_slave.npz")
        run.agent_path = str(agent_dir / f"seed_{seed:03d}_master.npz")
    return run


def run(cfg: BarConfig, out: Path | None = None, *, workers: int = 0, engine: str = "auto",
        progress: bool = True) -> dict:
    from rvq.envs.bar_layouts import load_bar_layout, master_min_steps
    from rvq.experiments.bar_engine import train_bar_seeds
    from rvq.experiments.engines import resolve_engine
    from rvq.experiments.nav_report import summarise, write_outputs, write_timing

    started = time.perf_counter()
    agent_dir = out / "agents" if out is not None else None
    # the fast engine runs seeds on threads (its kernels release the GIL), the reference on processes
    runs = train_bar_seeds(cfg, range(cfg.seeds), engine, workers=workers, agent_dir=agent_dir, progress=progress)
    layout = load_bar_layout(cfg.env.layout)
    min_steps = master_min_steps(layout, cfg.env.master_step)
    from rvq.envs.bar_layouts import master_shortest_distance

    summary = summarise(cfg, runs, master_shortest_distance(layout), min_steps, "bar")
    summary["episode_unit"] = "trial"
    summary["pretrain_master"] = cfg.pretrain_master
    summary["master_shares_violations"] = cfg.master_shares_violations
    if out is not None:
        write_outputs(out, cfg, runs, summary)
        write_timing(out, time.perf_counter() - started, workers, resolve_engine(engine))
    return summary
