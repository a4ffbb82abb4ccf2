"""The single robot (Section IV.A-B, Figs. 4-5): train agents on ``rvq/Navigation-v0``.

Each seed trains one agent for ``episodes`` episodes and, every ``eval_every`` episodes,
evaluates the greedy policy (with and without the deadlock remedy) and an epsilon = 0.05
policy. Seeds are independent runs drawn from SeedSequence(base_seed, spawn_key=(seed,)).
One seed's run is rvq.runs.navigation's (reference) or rvq.runs.fast_runs' (compiled).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable
from typing import Any, Literal

from rvq.agents import QConfig, RVQConfig, SRVQConfig
from rvq.agents.checked import load_run_agent
from rvq.config import check_budget, check_run_steps, check_seed, check_step_limit, check_unit_interval, from_mapping, load_toml, task_config
from rvq.envs.moving_goal import MovingGoalEnv
from rvq.envs.navigation import NavigationEnv
from rvq.errors import ConfigError
from rvq.report.animation import FilmingTrace
from rvq.report.summary import summarise
from rvq.runs.engines import engine_label, train_navigation_seeds
from rvq.runs.episodes import run_episode
from rvq.runs.folders import output_folder
from rvq.runs.monitor import live_streams
from rvq.runs.outputs import write_outputs, write_timing
from rvq.runs.warmup import to_stderr

AGENTS = ("rvq", "srv", "q", "q4", "q8")
RVQ_GRID = (15, 9)
"""RVQ's navigation grid: cells 60 x 56 instead of the paper's 100 x 100. With 9 x 5 cells, Q and the
record of the cell next to the box's top corner average over positions that clear the box and positions
that clip it, and 1 or 2 seeds in 20 end with a greedy policy that bumps at the corner for ever (plain
greedy success 0.90); on the cluttered layout, whose gaps are 120 wide, 9 x 5 cells pass 1 seed in 20."""
RVQ_RECORD_STEP = 0.2
"""RVQ's navigation record_step: a trial's reinforcement here depends on where in the cell it was tried
as much as on its heading, so the paper's record (the single best trial) keeps the luckiest; moving
0.2 of the way averages the trials that beat it (median greedy steps 42 against 43 on both tuning seed sets)."""
Q_ALIASES = {"q4": 4, "q8": 8}
"""Navigation's older agent names: ``q`` with ``q.commands`` = 4 / 8 (README, "Agent names")."""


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
    observation: Literal["cartesian", "polar", "cartesian_polar"] = "cartesian"
    """``cartesian_polar`` (position, then the goal's distance and bearing) is the moving goal's only."""
    max_episode_steps: int = 500
    """Truncation of training and evaluation episodes, at most rvq.config.MAX_EPISODE_STEPS."""
    goal_motion: Literal["none", "path", "jump"] = "none"
    """The moving goal (rvq.envs.moving_goal): ``path`` travels goal_path to and fro, ``jump`` jumps to a
    random point of it at random times; ``none``, the paper's task, keeps the layout's goal."""
    goal_path: tuple[tuple[float, float], ...] | None = None
    """The goal centre's path, points [x, y]; None: a vertical path through the layout's goal centre,
    over the middle half of the field's height."""
    goal_speed: float = 4.0
    """Field units the goal moves per step along its path (``path``)."""
    goal_jump_probability: float = 0.02
    """The chance, each step, that the goal jumps (``jump``)."""
    goal_start: Literal["first", "random"] = "first"
    """Where an episode starts the goal: the path's first point or a point drawn along it."""

    def __post_init__(self) -> None:
        check_step_limit("env.max_episode_steps", self.max_episode_steps)
        if self.goal_motion == "none":
            if self.observation == "cartesian_polar":
                raise ConfigError("env.observation = 'cartesian_polar' is the moving goal's; give env.goal_motion "
                                  "(path or jump), or observation cartesian / polar")
            if self.goal_path is not None or self.goal_start != "first":
                raise ConfigError("env.goal_path and env.goal_start move the goal: give env.goal_motion (path or jump)")
        elif self.observation == "cartesian":
            raise ConfigError("a moving goal must be observed: give env.observation = 'polar' or 'cartesian_polar'")

    @property
    def compiled_loop(self) -> bool:
        """Whether rvq.compiled's compiled loop runs this task: the layout's goal only (rvq.runs.engines)."""
        return self.goal_motion == "none"

    def make(self, render_mode: str | None = None):
        kwargs = dataclasses.asdict(self)
        kwargs.pop("max_episode_steps")
        moving = {k: kwargs.pop(k) for k in ("goal_motion", "goal_path", "goal_speed", "goal_jump_probability",
                                             "goal_start")}
        if self.goal_motion == "none":
            return NavigationEnv(**kwargs, render_mode=render_mode)
        return MovingGoalEnv(**kwargs, **moving, render_mode=render_mode)


@task_config("navigation")
@dataclass(frozen=True)
class NavigationConfig:
    """``rvq train navigation``: agent, budget, seeds, evaluation schedule and every parameter."""

    agent: Literal["rvq", "srv", "q", "q4", "q8"] = "rvq"
    """rvq (Q + SRRV), srv (Q + SRV, the paper's comparison) or q (Q over q.commands fixed headings), the
    agent kinds every task takes; q4 / q8 are aliases of q with q.commands = 4 / 8, and keep their name in
    the run's folder and summary."""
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
    """Q-learning over q.commands fixed headings (the aliases q4 / q8 set the count)."""
    srv: SRVQConfig = field(default_factory=SRVQConfig)
    rvq: RVQConfig = field(default_factory=lambda: RVQConfig(commands=8, grid=RVQ_GRID, record_step=RVQ_RECORD_STEP))
    """RVQ refines 8 heading sectors by default: the best of the tuning sweep (4 sectors, as in the
    paper's robot, is ``--set rvq.commands=4``); its FCMAC grid is RVQ_GRID (15 x 9), not the paper's 9 x 5
    (``--set 'rvq.grid=[9,5]'``), and its records move RVQ_RECORD_STEP of the way to a better trial
    (``--set rvq.record_step=1``: the paper's jump): docs/reproduction.md, the navigation defaults."""

    def __post_init__(self) -> None:
        for name in ("seeds", "episodes", "eval_every", "eval_epsilon_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.q_first_episodes < 0:
            raise ConfigError(f"q_first_episodes must be non-negative, got {self.q_first_episodes}")
        check_unit_interval("eval_epsilon", self.eval_epsilon)
        check_seed("base_seed", self.base_seed)
        check_budget(self.seeds, self.episodes)
        check_run_steps(self.seeds, self.episodes, self.env.max_episode_steps, self.eval_every,
                        self.eval_epsilon_episodes)
        count = Q_ALIASES.get(self.agent)
        if count is not None and self.q.commands not in (count, QConfig.commands):
            raise ConfigError(f"agent '{self.agent}' is q with q.commands = {count}, but q.commands is "
                              f"{self.q.commands}: give agent 'q' with q.commands, or leave q.commands out")

    def agent_kind_and_config(self):
        if self.agent == "rvq":
            return "rvq", self.rvq
        if self.agent == "srv":
            return "srv", self.srv
        return "q", dataclasses.replace(self.q, commands=Q_ALIASES.get(self.agent, self.q.commands))

    @property
    def checkpoints(self) -> list[int]:
        points = list(range(self.eval_every, self.episodes + 1, self.eval_every))
        return points if points and points[-1] == self.episodes else points + [self.episodes]


def run(cfg: NavigationConfig, out: Path | None = None, *, workers: int = 0, engine: str = "auto",
        progress: bool = True, overwrite: bool = False, stream_metrics: bool = False, label: str | None = None) -> dict:
    """Train every seed, write the output folder (when ``out`` is given) and return the summary.

    ``out`` is written whole or not at all (rvq.runs.folders); one that holds a run is
    refused before any training unless ``overwrite``, which replaces it once the new run is complete.
    ``stream_metrics``: write each checkpoint as it is evaluated (rvq.runs.monitor.live_streams),
    into ``OUT.live`` beside the folder, which links to it once the run is complete.
    """
    started = time.perf_counter()
    with output_folder(out, overwrite) as stage:
        agent_dir = stage / "agents" if stage is not None else None
        streams = live_streams(stage, note=to_stderr) if stream_metrics else []
        # the fast engine runs seeds on threads (its kernels release the GIL), the reference on processes
        runs = train_navigation_seeds(cfg, range(cfg.seeds), engine, workers=workers, agent_dir=agent_dir,
                                      progress=progress, streams=streams)
        env = cfg.env.make()
        summary = summarise(cfg, runs, env.optimal_path_length, env.optimal_steps, "navigation")
        if label:  # the name legends and tables show (rvq.report.labels); results do not depend on it
            summary["label"] = label
        if stage is not None:
            write_outputs(stage, cfg, runs, summary)
            write_timing(stage, time.perf_counter() - started, workers, engine_label(cfg, engine))
    return summary


def greedy_trace(folder: Path, seed: int = 0, *, unstick: bool = False, film: bool = False,
                 until: Callable[[Any], bool] | None = None) -> tuple[list, bool, int, NavigationConfig]:
    """Seed ``seed``'s saved agent of a ``rvq train navigation`` folder in one greedy episode.

    The replay of rvq's folders that rvq.report.nav_plots.greedy_paths draws: the policy as
    learned, unless ``unstick`` turns on the evaluation-time deadlock aid. ``film``: the trace
    is a rvq.report.animation.FilmingTrace, whose ``frames`` are the env's rgb_array renders.
    ``until``: run_episode's (a rvq.runs.episodes.CycleWatch ends the episode on a loop).
    """
    cfg = from_mapping(NavigationConfig, load_toml(folder / "config.toml"))
    env = cfg.env.make(render_mode="rgb_array" if film else None)
    kind, agent_cfg = cfg.agent_kind_and_config()
    # one episode: interpreted steps take a second at most, where compiling the agent's would take minutes
    agent = load_run_agent(folder / "agents" / f"seed_{seed:03d}.npz", kind=kind, role="robot", config=agent_cfg,
                           obs_dims=env.observation_space.shape[0], act_dims=env.action_space.shape[0],
                           engine="reference")
    agent.config = dataclasses.replace(agent.config, greedy_unstick=unstick)
    trace: list = FilmingTrace(env) if film else []
    env.reset(seed=0)
    stats = run_episode(env, agent, mode="greedy", max_steps=cfg.env.max_episode_steps, trace=trace, until=until)
    return trace, stats.success, stats.steps, cfg
