"""Two robots joined by a bar pass a gate (Section IV, second half; Figs. 6-7).

One team's seed is rvq.runs.bar's (reference) or rvq.runs.fast_runs' (compiled).

The master (``robot_0``) and the slave (``robot_1``) are independent learners acting and
updating simultaneously, as in the paper. The master sees only its own position and is
rewarded for reaching the goal; the slave sees its position and the master's relative
position and is rewarded for keeping the bar at its mid length (see rvq.envs.bar_carry).

Two remedies for the credit problem of Section V ("the master doesn't know the existence
of the slave") are options: ``pretrain_master`` trains the master alone first on the same
field (the paper's own schedule: Q first, then cooperation), and ``master_shares_violations``
charges the master for the team's bar faults too, so that it learns paths the slave can follow.

``env.n_robots = N`` carries a chain (rvq.envs.bar_chain): robot ``k`` is the slave of robot
``k - 1``, and ``scheme`` chooses what each robot learns from and sees (``BarConfig.scheme``).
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
from rvq.config import check_budget, check_run_steps, check_seed, check_unit_interval, from_mapping, load_toml, task_config
from rvq.envs.bar_carry import MASTER, SLAVE, BarCarryConfig, BarCarryEnv  # noqa: F401  (this module's names too)
from rvq.envs.bar_layouts import master_min_steps, master_shortest_distance
from rvq.envs.layouts import NavigationLayout
from rvq.envs.navigation import NavigationEnv
from rvq.errors import CheckpointError, ConfigError
from rvq.report.animation import FilmingTrace
from rvq.report.summary import summarise
from rvq.runs.bar import neighbour_scale, robot_configs, robot_file, robot_role, run_trial
from rvq.runs.engines import engine_label, train_bar_seeds
from rvq.runs.episodes import checkpoint_schedule
from rvq.runs.folders import output_folder
from rvq.runs.monitor import live_streams
from rvq.runs.outputs import write_outputs, write_timing
from rvq.runs.warmup import to_stderr


@dataclass(frozen=True)
class BarEnvConfig(BarCarryConfig):
    """The bar environment's arguments (rvq.envs.bar_carry.BarCarryConfig) as the experiments use them.

    The slave observes ``full``: its position, the master's relative position and the bar
    length (the environment's default too). The paper's slave state is ``relative``, without
    the length; over a 5 x 5 grid of the relative position the slave cannot tell a bar near
    its longest from one at its mid length, and its greedy policy stalls the team with the
    bar too long (docs/reproduction.md, the bar's defaults).
    """

    slave_observation: Literal["full", "relative"] = "full"

    def make(self, **overrides):
        return BarCarryEnv(config=self, **overrides)

    def master_alone(self):
        """A navigation environment on the same field for the master alone (pretraining)."""
        bar = self.master_layout()
        layout = NavigationLayout(name=f"{bar.name}-master", field=bar.field, obstacles=bar.obstacles,
                                  start=bar.master_start, goal=bar.goal)
        return NavigationEnv(layout=layout, step_length=self.master_step, goal_reward=self.goal_reward,
                             step_reward=self.step_reward, bump_reward=self.step_reward + self.violation_reward)


def _master_defaults() -> dict:
    return {"grid": (9, 5), "commands": 4, "q_features": "fcmac"}


MASTER_RVQ = {"v_init": 4.0, "srrv_beta": 0.0}
"""The master's SRRV units start narrow (sigma 0.018 of the half-width) and do not widen: its greedy
heading is then the one it explored with, not a record taken from draws up to the sector's edge, which
led the bar into the wall at the gate (docs/reproduction.md, the bar's defaults)."""


def _slave_defaults() -> dict:
    # stuck_target: a move the bar undid earns the slave 0, and repeating it would for ever, so its Q
    # falls to 0 rather than by one step's reward (rvq.units.qlearning.stuck_value)
    return {"grid": (9, 5, 5, 5, 5), "commands": 8, "q_features": "fcmac", "stuck_target": "repeat"}


@dataclass(frozen=True)
class RobotAgents:
    """The configurations one robot uses, one per agent kind."""

    rvq: RVQConfig = field(default_factory=RVQConfig)
    srv: SRVQConfig = field(default_factory=SRVQConfig)
    q: QConfig = field(default_factory=QConfig)

    def for_kind(self, kind: str):
        return {"rvq": self.rvq, "srv": self.srv, "q": self.q}[kind]


def _robot(defaults: dict, rvq: dict | None = None) -> RobotAgents:
    return RobotAgents(RVQConfig(**defaults, **(rvq or {})), SRVQConfig(**defaults), QConfig(**defaults))


@task_config("bar")
@dataclass(frozen=True)
class BarConfig:
    """``rvq train bar``: both robots' agents, the budget of trials, seeds, remedies."""

    agent: Literal["rvq", "srv", "q"] = "rvq"
    """The agent kind of both robots: rvq, srv (the paper's comparison), or q (Q over fixed headings:
    master.q.commands = 4, slave.q.commands = 8). Navigation's aliases q4 / q8 name one count, and the
    robots have one each, so the bar takes q alone."""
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
    eval_held_out: bool = False
    """Evaluate at the checkpoints on gates never seen in training: the evaluation environment draws
    its gate centres from ``env.gate_y_held_out`` alone (``env.gate_draw = held_out``), training from the rest."""
    scheme: Literal["master-slave", "team-reward", "neighbours"] = "master-slave"
    """How a team learns; with ``env.n_robots = N`` robot 0 is the master (``master``'s agents) and each
    other robot a slave of the one ahead of it (``slave``'s). ``master-slave``: the paper's, extended,
    each robot learning from its own reward (the master from reaching the goal, a slave from its link's
    length). ``team-reward``: every robot learns at once from one reward, the master's with the
    faults of the whole team charged (as ``master_shares_violations`` charges them). ``neighbours``:
    master-slave, and each robot also observes its follower's offset from it (Section V's "the master
    doesn't know the existence of the slave"), two numbers more for every robot but the last."""
    env: BarEnvConfig = field(default_factory=BarEnvConfig)
    master: RobotAgents = field(default_factory=lambda: _robot(_master_defaults(), MASTER_RVQ))
    slave: RobotAgents = field(default_factory=lambda: _robot(_slave_defaults()))

    def __post_init__(self) -> None:
        for name in ("seeds", "trials", "eval_every", "eval_epsilon_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.pretrain_master < 0:
            raise ConfigError(f"pretrain_master must be non-negative, got {self.pretrain_master}")
        check_unit_interval("eval_epsilon", self.eval_epsilon)
        check_seed("base_seed", self.base_seed)
        check_budget(self.seeds, self.trials + self.pretrain_master)
        check_run_steps(self.seeds, self.trials + self.pretrain_master, self.env.max_cycles, self.eval_every,
                        self.eval_epsilon_episodes)
        if self.eval_held_out and self.env.gate_y_held_out is None:
            raise ConfigError("eval_held_out needs env.gate_y_held_out, the band of gate centres to hold out")
        if self.scheme not in ("master-slave", "team-reward", "neighbours"):
            raise ConfigError(f"scheme must be 'master-slave', 'team-reward' or 'neighbours', got {self.scheme!r}")
        if self.scheme == "neighbours" and self.pretrain_master:
            raise ConfigError("pretrain_master trains the master alone, and under scheme = 'neighbours' the master also "
                              "observes its follower's offset, which a master alone does not have: give pretrain_master "
                              "= 0 or another scheme")
        if self.env.draws_gate and self.pretrain_master:
            raise ConfigError("pretrain_master trains the master on the layout's gate, blind to a drawn one: "
                              "give pretrain_master = 0 with env.gate_y or env.gate_width")

    @property
    def episodes(self) -> int:
        return self.trials

    @property
    def checkpoints(self) -> list[int]:
        return checkpoint_schedule(self.trials, self.eval_every)


def run(cfg: BarConfig, out: Path | None = None, *, workers: int = 0, engine: str = "auto",
        progress: bool = True, overwrite: bool = False, stream_metrics: bool = False, label: str | None = None) -> dict:
    """Train every team; ``out`` is written whole or not at all, as in rvq.experiments.navigation.run.

    ``stream_metrics``: write each checkpoint as it is evaluated (rvq.runs.monitor.live_streams), into
    ``OUT.live`` beside the folder, which links to it once the run is complete.
    """
    started = time.perf_counter()
    layout = cfg.env.master_layout()
    min_steps = master_min_steps(layout, cfg.env.master_step)  # an unreachable goal is refused before training
    with output_folder(out, overwrite) as stage:
        agent_dir = stage / "agents" if stage is not None else None
        streams = live_streams(stage, note=to_stderr) if stream_metrics else []
        # the fast engine runs seeds on threads (its kernels release the GIL), the reference on processes
        runs = train_bar_seeds(cfg, range(cfg.seeds), engine, workers=workers, agent_dir=agent_dir,
                               progress=progress, streams=streams)
        summary = summarise(cfg, runs, master_shortest_distance(layout), min_steps, "bar")
        summary["episode_unit"] = "trial"
        summary["pretrain_master"] = cfg.pretrain_master
        summary["master_shares_violations"] = cfg.master_shares_violations
        if cfg.env.n_robots > 2 or cfg.scheme != "master-slave":
            summary["n_robots"], summary["scheme"] = cfg.env.n_robots, cfg.scheme
        if label:  # the name legends and tables show (rvq.report.labels); results do not depend on it
            summary["label"] = label
        if stage is not None:
            write_outputs(stage, cfg, runs, summary)
            write_timing(stage, time.perf_counter() - started, workers, engine_label(cfg, engine))
    return summary


def greedy_team_trace(folder: Path, seed: int = 0, bar_scale: float | None = None, *, unstick: bool = False,
                      film: bool = False, until: Callable[[Any], bool] | None = None):
    """Seed ``seed``'s saved team of a ``rvq train bar`` folder in one greedy trial.

    The replay of rvq's folders that rvq.report.bar_plots.bar_traces draws: the policy as
    learned, unless ``unstick`` turns on the evaluation-time deadlock aid. ``film``: the trace
    is a rvq.report.animation.FilmingTrace, whose ``frames`` are the env's rgb_array renders.
    ``until``: run_trial's (a rvq.runs.episodes.CycleWatch ends the trial on a loop).
    """
    cfg = from_mapping(BarConfig, load_toml(folder / "config.toml"))
    overrides = {} if bar_scale is None else {"bar_scale": bar_scale}
    env = cfg.env.make(render_mode="rgb_array" if film else None, **overrides)
    # one episode: interpreted steps take a second at most, where compiling the agent's would take minutes
    team = load_robots(folder, cfg, seed, engine="reference")
    for agent in team:
        agent.config = dataclasses.replace(agent.config, greedy_unstick=unstick)
    env.reset(seed=0)
    trace: list = FilmingTrace(env) if film else []
    stats = run_trial(env, *team, mode="greedy", max_cycles=cfg.env.max_cycles, trace=trace, until=until,
                      neighbours=neighbour_scale(cfg, env))
    return trace, stats, env


def run_seeds(folder: Path, cfg: BarConfig) -> list[int]:
    """The seeds whose teams a ``rvq train bar`` folder holds: exactly config.toml's, or a CheckpointError."""
    names = {p.name for p in (folder / "agents").glob("*.npz")} if (folder / "agents").is_dir() else set()
    expected = {robot_file(s, k) for s in range(cfg.seeds) for k in range(cfg.env.n_robots)}
    for name in sorted(names - expected):
        raise CheckpointError(f"{folder / 'agents' / name}: not an agent of this run (config.toml trains "
                              f"seeds 0-{cfg.seeds - 1} of {cfg.env.n_robots} robots, files "
                              f"{robot_file(0, 0)}, {robot_file(0, 1)}{', seed_NNN_robot_K.npz' if cfg.env.n_robots > 2 else ''})")
    for name in sorted(expected - names):
        raise CheckpointError(f"{folder / 'agents' / name} is missing: the folder does not hold the whole run")
    return list(range(cfg.seeds))


def load_team(folder: Path, cfg: BarConfig, seed: int, seeds: tuple = (None, None), engine: str = "auto"):
    """Seed ``seed``'s saved master and slave (and robots 2 on, of a chain), each checked against config.toml."""
    return tuple(load_robots(folder, cfg, seed, seeds, engine))


def load_robots(folder: Path, cfg: BarConfig, seed: int, seeds: tuple = (), engine: str = "auto") -> list:
    """Seed ``seed``'s saved agents in chain order, each checked against config.toml (rvq.agents.checked).

    ``seeds``: the agents' Generators' seeds, robot by robot (None, or left off, for a fresh one)."""
    env = cfg.env.make()
    team = []
    for k, (name, space, config) in enumerate(robot_configs(cfg, env)):
        team.append(load_run_agent(folder / "agents" / robot_file(seed, k), kind=cfg.agent, role=robot_role(k),
                                   config=config, obs_dims=space.shape[0], act_dims=env.action_space(name).shape[0],
                                   seed=seeds[k] if k < len(seeds) else None, engine=engine))
    return team
