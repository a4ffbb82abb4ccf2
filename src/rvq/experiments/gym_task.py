"""rvq's agents on any registered Gymnasium environment with box spaces (``rvq train gym:ENV_ID``).

The observation box (flattened when its rank is above 1) is aggregated by the FCMAC grid
and the action box is cut into ``commands`` sub-boxes, over every dimension of a d-D action
(the ``product`` layout, rvq.agents.gym_defaults.PRODUCT_PARTS). The
values that depend on the task's scale are derived from it (rvq.agents.gym_defaults)
unless given. The agent's part of the config, with the annealing, is rvq.agents.from_env.EnvSetup,
which ``make_agent(kind, env)`` derives from as well. One seed's run is rvq.runs.gym's.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import math
import sys
import time
import traceback
import warnings
from dataclasses import dataclass, field
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from rvq.agents.base import aggregation
from rvq.agents.checked import load_run_agent
from rvq.agents.from_env import EnvSetup
from rvq.agents.gym_defaults import UnboundedBoxWarning, derive_agent_config, without_given
from rvq.compiled import resolve_engine
from rvq.config import from_mapping, load_toml, task_config
from rvq.config import check_budget, check_run_steps, check_seed
from rvq.errors import ConfigError, RvqError
from rvq.report.animation import FilmingTrace
from rvq.report.summary import summarise
from rvq.runs.episodes import checkpoint_schedule, run_episode
from rvq.runs.folders import output_folder
from rvq.runs.gym import train_gym_seed
from rvq.runs.monitor import RunMonitor, live_streams
from rvq.runs.outputs import write_outputs, write_timing
from rvq.runs.pool import map_seeds
from rvq.runs.seeding import evaluation_resets, run_seeds
from rvq.runs.warmup import to_stderr


@task_config("gym")
@dataclass(frozen=True)
class GymTaskConfig(EnvSetup):
    """``rvq train gym:ENV_ID``: an agent on a Gymnasium environment, over seeds (the agent's keys: EnvSetup's)."""

    env_id: str = "MountainCarContinuous-v0"
    agent: Literal["rvq", "srv", "q"] = "rvq"
    seeds: int = 5
    episodes: int = 200
    steps: int = 0
    """A training budget in environment steps, as SB3 counts them: 0 trains ``episodes`` episodes; else
    every seed trains exactly ``steps`` steps (the last episode cut where the budget ends), ``episodes``
    and ``eval_every`` are not used, and seeds complete different numbers of episodes."""
    base_seed: int = 0
    eval_every: int = 20
    """Episodes between greedy evaluations (without a ``steps`` budget)."""
    eval_every_steps: int = 10_000
    """With a ``steps`` budget: the agent is evaluated after the episode that reaches each multiple of this
    many environment steps, and at the end."""
    eval_episodes: int = 20
    """Greedy evaluation episodes per checkpoint (resets differ, so more than one)."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gymnasium.make`` (``--env-kwargs KEY=VALUE`` or an ``[env_kwargs]`` table)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("seeds", "episodes", "eval_every", "eval_episodes", "eval_every_steps"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.steps < 0:
            raise ConfigError(f"steps must be non-negative (0: count episodes), got {self.steps}")
        check_seed("base_seed", self.base_seed)
        check_budget(self.seeds, self.episodes)
        if self.steps:
            check_run_steps(self.seeds, 1, self.steps)
        # an episode's length is the env's: each counts as one step here, a bound from below
        check_run_steps(self.seeds, self.episodes, 1, self.eval_every, self.eval_episodes)
        if "render_mode" in self.env_kwargs:
            raise ConfigError("env_kwargs.render_mode is rvq's to set (training renders nothing; 'rvq watch' films "
                              "a run): leave render_mode out of --env-kwargs")

    @property
    def checkpoints(self) -> list[int]:
        """Episodes at which the agent is evaluated, or environment steps with a ``steps`` budget."""
        if self.steps:
            return checkpoint_schedule(self.steps, self.eval_every_steps)
        return checkpoint_schedule(self.episodes, self.eval_every)

    def make_env(self, render_mode: str | None = None):
        import gymnasium as gym

        import_env_module(self.env_id)
        try:
            env = gym.make(self.env_id, **self.env_kwargs, **({"render_mode": render_mode} if render_mode else {}))
        except gym.error.Error as exc:
            raise ConfigError(f"cannot make Gymnasium environment '{self.env_id}': {_one_line(exc)}") from None
        except (TypeError, ValueError) as exc:
            given = self.kwargs_text() + (f" with render_mode={render_mode!r}" if render_mode else "")
            raise ConfigError(f"{self.env_id} rejects {given}: {_one_line(exc)}") from None
        for what, space in (("observation", env.observation_space), ("action", env.action_space)):
            if not isinstance(space, gym.spaces.Box):
                raise ConfigError(f"{self.env_id}: the {what} space is {type(space).__name__}, not a Box; "
                                  "rvq's agents aggregate box spaces only")
        if len(env.action_space.shape) != 1:
            raise ConfigError(f"{self.env_id}: the action box has shape {env.action_space.shape}; rvq cuts 1-D boxes")
        if len(env.observation_space.shape) != 1:
            env = gym.wrappers.FlattenObservation(env)  # the FCMAC aggregates a vector
        return env

    def kwargs_text(self) -> str:
        return ", ".join(f"{k}={v!r}" for k, v in self.env_kwargs.items()) or "no env kwargs"

    def check_env(self) -> None:
        """Make the environment, reset it and take one step on a copy of its own, so that ``env_kwargs`` that
        break reset or step (a value of the wrong type, a window rvq cannot open) are one ConfigError before any
        work, not a traceback from a worker."""
        env = self.make_env()
        stage = "reset"
        try:
            with warnings.catch_warnings():  # Gymnasium's checker warns of what training then refuses in one line
                warnings.simplefilter("ignore")
                env.reset(seed=0)
                stage = "step"
                box = env.action_space
                obs, reward, *_ = env.step(((box.low.astype(np.float64) + box.high) / 2).astype(box.dtype))
            finite = bool(np.isfinite(np.asarray(obs, dtype=np.float64)).all()) and math.isfinite(float(reward))
        except RvqError:
            raise
        except Exception as exc:  # noqa: BLE001 - a user's env or kwargs can fail any way at all
            raise ConfigError(f"{self.env_id} with {self.kwargs_text()} fails at {stage}: {type(exc).__name__}: "
                              f"{_one_line(exc)}") from None
        finally:
            with contextlib.suppress(Exception):
                env.close()
        if not finite:
            raise ConfigError(f"{self.env_id} with {self.kwargs_text()} returns an observation or reward that is not finite "
                              "after one step: check the env kwargs")

    def reward_threshold(self, env) -> float | None:
        return env.spec.reward_threshold if env.spec is not None else None

    def agent_config(self, n_obs: int):
        return self.kind_config(self.agent, n_obs)


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def import_env_module(env_id: str) -> None:
    """Import MODULE of an env id ``MODULE:ID`` (Gymnasium's form), the module that registers ID.

    Gymnasium would import it too, but a module that is missing or fails while it is imported
    would then end the run in a traceback from inside Gymnasium: here either is one line that
    names the module and, for a broken one, the file and line where it failed.
    """
    if ":" not in env_id:
        return
    module = env_id.split(":", 1)[0]
    try:
        importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (module == exc.name or module.startswith(exc.name + ".")):
            raise ConfigError(f"env id '{env_id}' imports module '{module}', which is neither in the working "
                              f"directory ({Path.cwd()}) nor on the Python path; MODULE:ID wants a MODULE.py "
                              "or package that registers ID") from None
        raise ConfigError(f"importing module '{module}' for '{env_id}' failed: {_failure(exc)}") from None
    except Exception as exc:  # the user's module broke: its own error, in one line
        raise ConfigError(f"importing module '{module}' for '{env_id}' failed: {_failure(exc)}") from None


def _failure(exc: Exception) -> str:
    """An import's error and the place it was raised: the file and line of a syntax error, else the last frame."""
    if isinstance(exc, SyntaxError) and exc.filename:
        return f"{type(exc).__name__}: {exc.msg} ({exc.filename}, line {exc.lineno})"
    frames = traceback.extract_tb(exc.__traceback__)
    # importlib's own frames come last for an import inside the module; the user's line is the last of theirs
    mine = [f for f in frames if "importlib" not in f.filename]
    where = f" ({mine[-1].filename}, line {mine[-1].lineno})" if mine else ""
    return f"{type(exc).__name__}: {_one_line(exc)}{where}"


def keep_given(cfg: GymTaskConfig, given: set[str]) -> GymTaskConfig:
    """``cfg`` deriving only the defaults whose agent fields are not in ``given``."""
    return dataclasses.replace(cfg, derive=without_given(cfg.derive, given))


def resolve(cfg: GymTaskConfig) -> tuple[GymTaskConfig, list[str]]:
    """``cfg`` with the derived agent defaults filled in and ``derive = ()``, and a note per value."""
    env = cfg.make_env()
    agent_cfg = cfg.agent_config(env.observation_space.shape[0])
    if cfg.derive:
        with warnings.catch_warnings():  # its note says it, printed with the others once the run has begun
            warnings.simplefilter("ignore", UnboundedBoxWarning)
            agent_cfg, notes = derive_agent_config(cfg, env, agent_cfg)
    else:
        notes = []
    # what does not fit the spaces (a count per action dimension, obs bounds, a table too large) is one line
    # now, before the notes are printed, not an error in every seed's process
    aggregation(agent_cfg, env.observation_space, env.action_space)
    return dataclasses.replace(cfg, derive=(), **{cfg.agent: agent_cfg}), notes


def run(cfg: GymTaskConfig, out: Path | None = None, *, workers: int = 0, engine: str = "auto",
        progress: bool = True, overwrite: bool = False, stream_metrics: bool = False, label: str | None = None) -> dict:
    """Every seed on ``workers`` processes; ``engine`` is the agents' (their steps compiled unless ``reference``).

    The derived defaults are resolved first; they are printed once the run has begun (its output
    folder taken), before the progress bar, or without one after the run is written, so a run
    refused or failed prints its error alone. The summary's ``success_rule`` says
    how success was judged (None: the task defines none, and only returns are reported).
    The loop is Python on either engine, so the bar counts episodes and ``stream_metrics`` writes
    each checkpoint as it is evaluated (rvq.runs.monitor.live_streams) into ``OUT.live`` beside
    the folder, which links to it once the run is complete (rvq.runs.folders).
    """
    started = time.perf_counter()
    cfg.check_env()
    cfg, notes = resolve(cfg)
    derived = f"{cfg.env_id} {cfg.agent}: derived " + "; ".join(notes) if notes else None
    engine = resolve_engine(engine)  # here, so that a missing numba is one line before any work
    with output_folder(out, overwrite) as stage:  # written whole or not at all (rvq.runs.folders)
        if derived and progress:
            print(derived, file=sys.stderr)
        agent_dir = stage / "agents" if stage is not None else None
        seeds = list(range(cfg.seeds))
        streams = live_streams(stage, note=to_stderr) if stream_metrics else []
        monitor = RunMonitor(seeds, cfg.steps or cfg.episodes, label=f"{cfg.env_id} {cfg.agent}", progress=progress,
                             unit="env steps" if cfg.steps else "episodes", streams=streams)
        runs = map_seeds(train_gym_seed, seeds, cfg, agent_dir, engine, workers=workers, monitor=monitor)
        summary = summarise(cfg, runs, math.nan, 0, "gym")
        if cfg.steps:
            on_steps(summary, runs, cfg.steps)
        summary["env_id"] = cfg.env_id
        summary["success_rule"] = success_rule(cfg, runs)
        if summary["success_rule"] is None:
            # a success the task does not define is not a rate of 0: the summary carries returns only
            for key in ("first_success_median", "first_success", "never_succeeded"):
                summary[key] = None
        summary["derived"] = notes
        if label:  # the name legends and tables show (rvq.report.labels); results do not depend on it
            summary["label"] = label
        if stage is not None:
            write_outputs(stage, cfg, runs, summary)
            write_timing(stage, time.perf_counter() - started, workers, engine)
    if derived and not progress:
        print(derived, file=sys.stderr)
    return summary


def on_steps(summary: dict, runs: list, steps: int) -> None:
    """A step-budget run's summary: each checkpoint at the median over seeds of its episodes and env steps.

    Seeds reach a checkpoint after different numbers of episodes; ``episodes`` becomes the
    fewest any seed completed, and ``episodes_completed`` lists them all.
    """
    for i, entry in enumerate(summary["checkpoints"]):
        rows = [r.checkpoints[i] for r in runs]
        entry["episode"] = float(np.median([row["episode"] for row in rows]))
        entry["env_steps"] = float(np.median([row["env_steps"] for row in rows]))
    summary["final"] = dict(summary["checkpoints"][-1])
    completed = [len(r.episodes["steps"]) for r in runs]
    summary.update(steps=steps, episodes=min(completed), episodes_completed=completed)


def greedy_film(folder: Path, seed: int = 0, *, until: Callable[[Any], bool] | None = None):
    """Seed ``seed``'s saved agent of a ``rvq train gym:`` folder in one greedy episode, filmed.

    The episode is the first of the run's last evaluation (rvq.runs.seeding.evaluation_resets),
    so the film is one of the episodes the final greedy return averages. Returns the
    rvq.report.animation.FilmingTrace (its ``frames`` the env's rgb_array renders), the
    episode's rvq.runs.episodes.EpisodeStats and the run's config. ``until``: run_episode's.
    """
    import gymnasium as gym

    cfg = from_mapping(GymTaskConfig, load_toml(folder / "config.toml"))
    env = cfg.make_env(render_mode="rgb_array")
    modes = env.metadata.get("render_modes", [])
    if "rgb_array" not in modes:
        raise ConfigError(f"{cfg.env_id} draws no rgb_array frames (its render modes: {', '.join(modes) or 'none'}), "
                          "so rvq watch cannot film it")
    n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
    # one episode: interpreted steps, where compiling the agent's would take minutes
    agent = load_run_agent(folder / "agents" / f"seed_{seed:03d}.npz", kind=cfg.agent, role="robot",
                           config=cfg.agent_config(n_obs), obs_dims=n_obs, act_dims=n_act, engine="reference")
    eval_seed = run_seeds(cfg.base_seed, seed, 3)[2]
    first = evaluation_resets(eval_seed, cfg.checkpoints[-1], 1)[0]
    trace = FilmingTrace(env)
    try:
        stats = run_episode(env, agent, mode="greedy", max_steps=cfg.steps_cap(env), seed=first, trace=trace,
                            until=until)
    except gym.error.DependencyNotInstalled as exc:  # a renderer's own package, imported at its first frame
        raise ConfigError(f"{cfg.env_id} cannot draw its frames here: {_one_line(exc)}") from None
    return trace, stats, cfg


def success_rule(cfg: GymTaskConfig, runs: list) -> str | None:
    """``info["is_success"]`` where the environment reports it, else return >= the spec's reward_threshold."""
    threshold = cfg.reward_threshold(cfg.make_env())
    if threshold is not None:
        return f"info['is_success'] where given, else return >= reward_threshold {threshold:g}"
    reported = any("greedy_success" in c for r in runs for c in r.checkpoints)
    return "info['is_success']" if reported else None
