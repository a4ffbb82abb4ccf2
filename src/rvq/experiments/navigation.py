"""The single robot (Section IV.A-B, Figs. 4-5): train agents on ``rvq/Navigation-v0``.

Each seed trains one agent for ``episodes`` episodes and, every ``eval_every`` episodes,
evaluates the greedy policy (with and without the deadlock remedy) and an epsilon = 0.05
policy. Seeds are independent runs drawn from SeedSequence(base_seed, spawn_key=(seed,)).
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
from rvq.errors import ConfigError
from rvq.experiments.episodes import EpisodeStats, run_episode
from rvq.experiments.seeding import run_seeds

AGENTS = ("rvq", "srv", "q4", "q8")


@dataclass(frozen=True)
class NavigationEnvConfig:
    """The environment's arguments (see rvq.envs.navigation.NavigationEnv for each)."""

    layout: str = "default"
    """A built-in layout name (default, empty, cluttered) or a path to a layout TOML file."""
    step_length: float = 20.0
    """Field units per move; the paper leaves it open."""
    heading_noise: float = 0.0
    """Std of the executed heading's noise, radians."""
    distance_noise: float = 0.0
    """Relative std of the executed distance's noise."""
    goal_reward: float = 1.0
    step_reward: float = -0.01
    bump_reward: float = -0.1
    bump_terminates: bool = False
    observation: Literal["cartesian", "polar"] = "cartesian"
    max_episode_steps: int = 500
    """Truncation of training and evaluation episodes."""

    def make(self):
        from rvq.envs.navigation import NavigationEnv

        kwargs = dataclasses.asdict(self)
        kwargs.pop("max_episode_steps")
        return NavigationEnv(**kwargs)


@dataclass(frozen=True)
class NavigationConfig:
    """``rvq train navigation``: agent, budget, seeds, evaluation schedule and every parameter."""

    agent: Literal["rvq", "srv", "q4", "q8"] = "rvq"
    """rvq (Q + SRRV), srv (Q + SRV, the paper's comparison), q4 / q8 (Q over 4 / 8 fixed headings)."""
    seeds: int = 20
    episodes: int = 1000
    base_seed: int = 0
    eval_every: int = 50
    """Episodes between evaluations of the greedy and epsilon policies."""
    eval_epsilon: float = 0.05
    eval_epsilon_episodes: int = 10
    """Episodes of the epsilon policy per evaluation (the greedy policy is deterministic: one episode)."""
    q_first_episodes: int = 0
    """The paper's remedy (Section V): train Q alone for this many episodes (units frozen, commands at their centres), then both."""
    env: NavigationEnvConfig = field(default_factory=NavigationEnvConfig)
    q: QConfig = field(default_factory=QConfig)
    """Q-learning over fixed headings (q4, q8: the commands count is set by the agent name)."""
    srv: SRVQConfig = field(default_factory=SRVQConfig)
    rvq: RVQConfig = field(default_factory=lambda: RVQConfig(commands=8))
    """RVQ refines 8 heading sectors by default: the best of the tuning sweep (4 sectors, as in the
    paper's robot, is ``--set rvq.commands=4``)."""

    def __post_init__(self) -> None:
        for name in ("seeds", "episodes", "eval_every", "eval_epsilon_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.q_first_episodes < 0:
            raise ConfigError(f"q_first_episodes must be non-negative, got {self.q_first_episodes}")
        check_unit_interval("eval_epsilon", self.eval_epsilon)

    def agent_kind_and_config(self):
        if self.agent == "rvq":
            return "rvq", self.rvq
        if self.agent == "srv":
            return "srv", self.srv
        return "q", dataclasses.replace(self.q, commands=int(self.agent[1:]))

    @property
    def checkpoints(self) -> list[int]:
        points = list(range(self.eval_every, self.episodes + 1, self.eval_every))
        return points if points and points[-1] == self.episodes else points + [self.episodes]


@dataclass
class SeedRun:
    """What one seed produced: per-episode arrays and per-checkpoint evaluations."""

    seed: int
    episodes: dict[str, np.ndarray]
    checkpoints: list[dict]
    first_success: int | None
    agent_path: str | None = None


def evaluate(cfg: NavigationConfig, agent, env, optimal: float, rng: np.random.Generator) -> dict:
    """Greedy (with and without the deadlock remedy) and epsilon-policy metrics at a checkpoint.

    ``env`` is the run's evaluation environment, seeded once; ``rng`` draws the epsilon
    policy's random actions.
    """
    steps_cap = cfg.env.max_episode_steps
    greedy = {}
    unstick = agent.config.greedy_unstick
    for label, flag in (("greedy", True), ("greedy_plain", False)):
        agent.config = dataclasses.replace(agent.config, greedy_unstick=flag)
        greedy[label] = run_episode(env, agent, mode="greedy", max_steps=steps_cap)
    agent.config = dataclasses.replace(agent.config, greedy_unstick=unstick)
    eps = [run_episode(env, agent, mode="epsilon", max_steps=steps_cap, rng=rng, epsilon=cfg.eval_epsilon)
           for _ in range(cfg.eval_epsilon_episodes)]
    return checkpoint_metrics(greedy, eps, optimal)


def checkpoint_metrics(greedy: dict[str, EpisodeStats], eps: list[EpisodeStats], optimal: float) -> dict:
    """A checkpoint's metrics from its greedy episodes (by label) and its epsilon-policy episodes.

    Shared with the compiled engine (rvq.experiments.engines), which runs the same episodes.
    """
    out: dict = {}
    for label, g in greedy.items():
        out[f"{label}_success"] = float(g.success)
        out[f"{label}_steps"] = float(g.steps if g.success else math.nan)
        out[f"{label}_path_length"] = g.path_length if g.success else math.nan
        out[f"{label}_path_ratio"] = g.path_length / optimal if g.success else math.nan
    out["epsilon_success"] = float(np.mean([e.success for e in eps]))
    ok = [e.steps for e in eps if e.success]
    out["epsilon_steps"] = float(np.median(ok)) if ok else math.nan
    return out


def train_seed(cfg: NavigationConfig, seed: int, agent_dir: Path | None = None) -> SeedRun:
    """Train and evaluate one seed; deterministic given (cfg, seed)."""
    env_seed, agent_seed, eval_seed, eval_policy_seed = run_seeds(cfg.base_seed, seed, 4)
    env, eval_env = cfg.env.make(), cfg.env.make()
    kind, agent_cfg = cfg.agent_kind_and_config()
    agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=agent_seed)
    eval_rng = np.random.default_rng(eval_policy_seed)
    optimal = env.optimal_path_length
    n = cfg.episodes
    cols = {k: np.zeros(n, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("success", np.bool_), ("path_length", np.float64),
             ("bumps", np.int64))}
    checkpoints, first_success = [], None
    marks = set(cfg.checkpoints)
    # Gymnasium's convention: seed each environment once, at its first reset
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    for ep in range(n):
        agent.set_learning(q=True, units=ep >= cfg.q_first_episodes)
        stats = run_episode(env, agent, mode="learn", max_steps=cfg.env.max_episode_steps)
        cols["steps"][ep], cols["return"][ep], cols["success"][ep] = stats.steps, stats.episode_return, stats.success
        cols["path_length"][ep], cols["bumps"][ep] = stats.path_length, stats.bumps
        if stats.success and first_success is None:
            first_success = ep + 1
        if ep + 1 in marks:
            checkpoints.append({"episode": ep + 1, **evaluate(cfg, agent, eval_env, optimal, eval_rng)})
    path = None
    if agent_dir is not None:
        agent_dir.mkdir(parents=True, exist_ok=True)
        path = str(agent_dir / f"seed_{seed:03d}.npz")
        agent.save(path)
    return SeedRun(seed, cols, checkpoints, first_success, path)


def run(cfg: NavigationConfig, out: Path | None = None, *, workers: int = 0, engine: str = "auto",
        progress: bool = True) -> dict:
    """Train every seed, write the output folder (when ``out`` is given) and return the summary."""
    from rvq.experiments.engines import resolve_engine, train_navigation_seeds
    from rvq.experiments.nav_report import summarise, write_outputs, write_timing

    started = time.perf_counter()
    agent_dir = out / "agents" if out is not None else None
    # the fast engine runs seeds on threads (its kernels release the GIL), the reference on processes
    runs = train_navigation_seeds(cfg, range(cfg.seeds), engine, workers=workers, agent_dir=agent_dir,
                                  progress=progress)
    env = cfg.env.make()
    summary = summarise(cfg, runs, env.optimal_path_length, env.optimal_steps, "navigation")
    if out is not None:
        write_outputs(out, cfg, runs, summary)
        write_timing(out, time.perf_counter() - started, workers, resolve_engine(engine))
    return summary
