"""``rvq suite``: rvq, srv and q on standard Gymnasium tasks, over seeds, on one environment-step budget per task.

Each (task, agent) run is exactly ``rvq train gym:ENV_ID --agent A --set steps=N`` (the same
function, rvq.experiments.gym_task.run, with the defaults it derives from the task), written to
``OUT/ENV_ID/AGENT`` as an ordinary ``rvq train`` folder. A deep baseline (SB3's SAC, from the
``rvq[baselines]`` extra, which this layer does not import) is passed in by the caller as a
``baseline`` function and trained on the same budgets into ``OUT/ENV_ID/sac``. The report
(tables and figures) is rvq.report.suite's.

A run already in ``OUT`` with the same resolved configuration is kept, so a suite that was
stopped resumes where it was. A run's configuration is its own agent's: ``--set rvq.KEY=...`` changes
the rvq runs, not the srv and q runs beside them. A run of another configuration is refused
(nothing is lost); ``replace_changed`` trains those again and keeps the rest, and ``overwrite``
trains every run afresh (after a change to rvq itself, whose version no config.toml records).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rvq.config import check_seed, from_mapping, load_toml, merge, parse_overrides, to_dict, unrecorded
from rvq.errors import ConfigError
from rvq.experiments import gym_task
from rvq.experiments.presets import KINDS as AGENT_KINDS
from rvq.runs.folders import check_out, lock_for, made_for
from rvq.runs.seeding import evaluation_resets, run_seeds

RVQ_AGENTS = ("rvq", "srv", "q")
BASELINE_AGENTS = ("sac",)


@dataclass(frozen=True)
class SuiteTask:
    """One task of the suite and its budget, the same for every agent."""

    env_id: str
    steps: int
    """Training environment steps per seed."""
    eval_every_steps: int
    """Environment steps between greedy evaluations (each of ``SuiteConfig.eval_episodes`` episodes)."""
    held_out: bool = False
    """A task kept out of every choice of rvq's defaults, reported in a table of its own: how the defaults
    do on a task nobody tuned them for."""

    @property
    def folder(self) -> str:
        """The task's folder in the suite's output: its id, with a namespace's ``/`` as ``-``."""
        return self.env_id.replace("/", "-")


DEFAULT_TASKS = (
    SuiteTask("Pendulum-v1", 100_000, 10_000),
    SuiteTask("MountainCarContinuous-v0", 100_000, 10_000),
    SuiteTask("rvq/CartPoleContinuous-v0", 100_000, 10_000),
    SuiteTask("rvq/AcrobotContinuous-v0", 100_000, 10_000),
    SuiteTask("rvq/PointMass-v0", 100_000, 10_000),
    SuiteTask("rvq/PlanarReacher-v0", 100_000, 10_000),
    SuiteTask("rvq/PointMassObstacle-v0", 100_000, 10_000, held_out=True),
)
"""Low-dimensional box tasks of 2 to 8 observation dimensions and 1- or 2-D actions, dense and sparse rewards.
100 000 steps each: Pendulum's 500 episodes, about 5 times what SAC needs there; at least 200 episodes of
the cart-pole. The last task is held out of every tuning."""


@dataclass(frozen=True)
class SuiteConfig:
    """What ``rvq suite`` runs: every agent on every task, ``seeds`` seeds each."""

    seeds: int = 5
    base_seed: int = 0
    agents: tuple[str, ...] = RVQ_AGENTS
    """rvq's agents (rvq, srv, q) and, with the extra, ``sac``."""
    tasks: tuple[SuiteTask, ...] = DEFAULT_TASKS
    eval_episodes: int = 20
    """Greedy episodes per evaluation; a seed's final return is their mean."""
    settings: tuple[str, ...] = ()
    """``KEY=VALUE`` settings laid over every rvq run's configuration, as ``rvq train gym: --set`` takes them
    (``rvq.trace_lambda=0.9``); a setting of an agent's table applies to that agent's runs, and a value
    set is never derived. What a sweep of the whole suite varies."""

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise ConfigError(f"--seeds must be at least 1, got {self.seeds}")
        if self.eval_episodes < 1:
            raise ConfigError(f"eval_episodes must be at least 1, got {self.eval_episodes}")
        check_seed("--base-seed", self.base_seed)
        known = RVQ_AGENTS + BASELINE_AGENTS
        for agent in self.agents:
            if agent not in known:
                raise ConfigError(f"--agents: unknown agent '{agent}' (known: {', '.join(known)})")
        if not self.agents or len(set(self.agents)) != len(self.agents):
            raise ConfigError(f"--agents must name each agent once, got '{','.join(self.agents)}'")
        for task in self.tasks:
            if task.steps < 1 or task.eval_every_steps < 1:
                raise ConfigError(f"{task.env_id}: steps and eval_every_steps must be at least 1")


QUICK_TASKS = tuple(dataclasses.replace(t, steps=2_000 if t.env_id.startswith("MountainCar") else 1_000,
                                         eval_every_steps=500) for t in DEFAULT_TASKS)
"""``--quick``: a smoke run of every task on a few episodes each (MountainCar's first two or three)."""


def quick(cfg: SuiteConfig) -> SuiteConfig:
    """``cfg`` on the quick budgets: 2 seeds unless fewer were asked for, 1 evaluation episode."""
    return dataclasses.replace(cfg, tasks=QUICK_TASKS, seeds=min(cfg.seeds, 2), eval_episodes=1)


def gym_config(sc: SuiteConfig, task: SuiteTask, agent: str) -> gym_task.GymTaskConfig:
    """The run as ``rvq train gym:`` would build it from the command of :func:`command`."""
    overrides = parse_overrides(sc.settings)
    cfg = from_mapping(gym_task.GymTaskConfig, merge({
        "env_id": task.env_id, "agent": agent, "seeds": sc.seeds, "base_seed": sc.base_seed, "steps": task.steps,
        "eval_every_steps": task.eval_every_steps, "eval_episodes": sc.eval_episodes}, overrides))
    return gym_task.keep_given(cfg, set(overrides.get(agent, {})))


def command(sc: SuiteConfig, task: SuiteTask, agent: str, folder: Path | None = None) -> str:
    """The command line that trains the same run on its own (into ``folder``, where given)."""
    budget = ["--set", f"steps={task.steps}", "--set", f"eval_every_steps={task.eval_every_steps}",
              "--set", f"eval_episodes={sc.eval_episodes}", *(x for s in sc.settings for x in ("--set", s))]
    if agent in BASELINE_AGENTS:  # rvq baseline knows rvq's own tasks only; the suite's runner is a function
        call = (f"from rvq.baselines.gym import GymBaselineConfig, run; run(GymBaselineConfig(env_id={json.dumps(task.env_id)}, "
                f"algo={json.dumps(agent)}, seeds={sc.seeds}, base_seed={sc.base_seed}, steps={task.steps}, "
                f"eval_every_steps={task.eval_every_steps}, eval_episodes={sc.eval_episodes}), "
                f"{json.dumps(str(folder or 'OUT'))})")
        return shlex.join(["python", "-c", call])
    where = ["--out", str(folder)] if folder is not None else []
    return shlex.join(["rvq", "train", f"gym:{task.env_id}", "--agent", agent, "--seeds", str(sc.seeds),
                       "--base-seed", str(sc.base_seed), *budget, *where])


@dataclass(frozen=True)
class PlannedRun:
    """One (task, agent) of the suite and where its folder is."""

    task: SuiteTask
    agent: str
    folder: Path
    command: str


def plan(sc: SuiteConfig, out: Path) -> list[PlannedRun]:
    return [PlannedRun(task, agent, out / task.folder / agent, command(sc, task, agent, out / task.folder / agent))
            for task in sc.tasks for agent in sc.agents]


def random_returns(sc: SuiteConfig, task: SuiteTask) -> list[float]:
    """Per seed, the mean return of uniformly random actions over the final checkpoint's evaluation episodes.

    The normalised score's zero: the same episodes (rvq.runs.seeding.evaluation_resets of the run's
    evaluation seed and its last mark) that every agent's final greedy return is measured on.
    """
    import gymnasium as gym

    out = []
    for seed in range(sc.seeds):
        eval_seed = run_seeds(sc.base_seed, seed, 3)[2]  # rvq.runs.gym.train_gym_seed's evaluation seed
        rng = np.random.default_rng(np.random.SeedSequence(eval_seed, spawn_key=(task.steps, 1)))
        env = gym.make(task.env_id)
        low, high = env.action_space.low, env.action_space.high
        returns = []
        for reset in evaluation_resets(eval_seed, task.steps, sc.eval_episodes):
            env.reset(seed=reset)
            total, done = 0.0, False
            while not done:
                _, reward, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(env.action_space.dtype))
                total, done = total + float(reward), terminated or truncated
            returns.append(total)
        env.close()
        out.append(float(np.mean(returns)))
    return out


def own_part(cfg: Any) -> Any:
    """``cfg`` with the tables of the agent kinds it does not train at their defaults: what its run depends on."""
    if getattr(cfg, "agent", None) not in AGENT_KINDS:  # a baseline's config: no agent tables
        return cfg
    blank = type(cfg)()
    return dataclasses.replace(cfg, **{kind: getattr(blank, kind) for kind in AGENT_KINDS if kind != cfg.agent})


def kept(folder: Path, cls: type, wanted: Any, replace_changed: bool = False) -> bool:
    """Whether ``folder`` already holds the complete run of ``wanted`` (its config.toml read back, the
    run's own agent's part of it, equals ``wanted``'s).

    A folder appears only when its run is complete (rvq.runs.folders), so a config.toml and a
    summary.json mean a whole run. One of another configuration is an error, it is not this suite's,
    unless ``replace_changed``: then it is not kept, and is trained again.
    """
    if not (folder / "summary.json").is_file() or not (folder / "config.toml").is_file():
        return False
    try:
        recorded = load_toml(folder / "config.toml")
        # a key the file lacks was added to rvq after that run: its default then may not be what the run ran
        same = (not unrecorded(recorded, to_dict(own_part(wanted)))
                and own_part(from_mapping(cls, recorded)) == own_part(wanted))
    except ConfigError:
        same = False
    if not same and replace_changed:
        return False
    if not same:
        raise ConfigError(f"{folder} holds a run of another configuration (other budgets, seeds or defaults); "
                          "pass --replace-changed to train such runs again, or choose another --out")
    return True


Baseline = Callable[[str, SuiteConfig, SuiteTask, Path, bool, bool], dict]
"""``baseline(agent, suite, task, folder, overwrite, replace_changed)``: train a deep baseline's seeds into
``folder`` (or keep them)."""


def run(sc: SuiteConfig, out: Path, *, workers: int = 0, engine: str = "auto", progress: bool = True,
        overwrite: bool = False, replace_changed: bool = False, baseline: Baseline | None = None) -> list[PlannedRun]:
    """Every planned run, one after another (each on ``workers`` processes), kept where already done."""
    runs = plan(sc, out)
    for planned in runs:
        if planned.agent in BASELINE_AGENTS:
            if baseline is None:
                raise ConfigError(f"the suite has no runner for '{planned.agent}'")
            baseline(planned.agent, sc, planned.task, planned.folder, overwrite, replace_changed)
            continue
        cfg = gym_config(sc, planned.task, planned.agent)
        # the comparison is with the resolved run (its derived defaults), as its config.toml records it
        if not overwrite and planned.folder.is_dir() and kept(planned.folder, gym_task.GymTaskConfig,
                                                               gym_task.resolve(cfg)[0], replace_changed):
            print(f"{planned.task.env_id} {planned.agent}: kept the complete run in {planned.folder}", file=sys.stderr)
            continue
        gym_task.run(cfg, planned.folder, workers=workers, engine=engine, progress=progress,
                     overwrite=overwrite or replace_changed)
    return runs


SUITE_FILES = frozenset({"suite.md", "suite.json", "suite.csv", "returns.png", "final_returns.png"})
"""What the suite writes at the top of its folder, beside one folder per task."""


@contextlib.contextmanager
def claim(out: Path, sc: SuiteConfig):
    """Hold ``out`` for one suite: refused while another suite writes there, or when it holds others' files."""
    out = check_out(out)
    with made_for(out):  # a suite that fails before its first run leaves no folder
        out.absolute().parent.mkdir(parents=True, exist_ok=True)
        with lock_for(out, f"another rvq suite is writing into {out}; wait for it or stop it"):
            mine = SUITE_FILES | {t.folder for t in sc.tasks} | {t.folder for t in DEFAULT_TASKS}
            if out.is_dir():
                foreign = sorted(p.name for p in out.iterdir() if not p.name.startswith(".") and p.name not in mine)
                if foreign:
                    raise ConfigError(f"--out {out} holds '{foreign[0]}', which rvq suite does not write: "
                                      "choose another folder")
            out.mkdir(parents=True, exist_ok=True)
            yield out
