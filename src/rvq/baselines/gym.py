"""Stable-Baselines3 on a Gymnasium task, on the budget and yardstick of ``rvq train gym:ENV_ID --set steps=N``.

The environment is the one ``rvq train gym:`` builds (rvq.experiments.gym_task.GymTaskConfig.make_env,
the env's own time limit), and each checkpoint is rvq's gym evaluation
(rvq.runs.gym.greedy_metrics): the deterministic policy's mean return over ``eval_episodes``
episodes, and success where the task defines it. The output folder has the layout of a
step-budgeted ``rvq train gym:`` run, so rvq's reports read both. stable_baselines3 and torch are
imported only when a seed starts (rvq.baselines.sb3.require_sb3).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from rvq.baselines.config import PPOConfig, SACConfig, TD3Config
from rvq.baselines.sb3 import (DETERMINISM, DeterministicPolicy, SummaryView, build_model, checkpoint_callback,
                               learn_and_save, require_sb3)
from rvq.config import check_seed
from rvq.errors import ConfigError
from rvq.experiments.gym_task import GymTaskConfig, success_rule
from rvq.report.summary import summarise
from rvq.runs.episodes import SeedRun
from rvq.runs.gym import greedy_metrics
from rvq.runs.outputs import write_outputs
from rvq.runs.pool import map_seeds
from rvq.runs.seeding import evaluation_resets, run_seeds


@dataclass(frozen=True)
class GymBaselineConfig:
    """An SB3 algorithm on a Gymnasium task with box spaces, ``steps`` environment steps per seed."""

    env_id: str = "Pendulum-v1"
    algo: Literal["sac", "td3", "ppo"] = "sac"
    seeds: int = 5
    steps: int = 20_000
    """Environment steps of training per seed (evaluation episodes are not counted)."""
    base_seed: int = 0
    eval_every_steps: int = 2_000
    """Environment steps between evaluations of the deterministic policy (and one at the end)."""
    eval_episodes: int = 20
    """Greedy evaluation episodes per checkpoint, as ``rvq train gym:`` evaluates."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gymnasium.make``."""
    sac: SACConfig = field(default_factory=SACConfig)
    td3: TD3Config = field(default_factory=TD3Config)
    ppo: PPOConfig = field(default_factory=PPOConfig)

    def __post_init__(self) -> None:
        for name in ("seeds", "steps", "eval_every_steps", "eval_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        check_seed("base_seed", self.base_seed)

    @property
    def hyperparameters(self) -> SACConfig | TD3Config | PPOConfig:
        return getattr(self, self.algo)

    @property
    def task(self) -> GymTaskConfig:
        """The ``rvq train gym:`` view of the task: its environment, time limit and reward threshold."""
        return GymTaskConfig(env_id=self.env_id, env_kwargs=self.env_kwargs, seeds=self.seeds, base_seed=self.base_seed)

    @property
    def checkpoints(self) -> list[int]:
        points = list(range(self.eval_every_steps, self.steps + 1, self.eval_every_steps))
        return points if points and points[-1] == self.steps else points + [self.steps]


@dataclass
class GymBaselineSeedRun(SeedRun):
    env_steps: int = 0
    wall_clock_s: float = 0.0


def train_seed(cfg: GymBaselineConfig, out: Path | None, seed: int) -> GymBaselineSeedRun:
    """Train and evaluate one seed: the model seeded as rvq.baselines.sb3.train_seed seeds it, the evaluation
    episodes those of rvq's own run of the seed."""
    sb3, torch = require_sb3()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor

    torch.set_num_threads(1)  # small networks: the cores belong to the seeds
    clock_start = time.perf_counter()
    # the third stream is the evaluation seed of rvq's own run of this seed (rvq.runs.gym.train_gym_seed)
    algo_seed, _, eval_seed = run_seeds(cfg.base_seed, seed, 3)
    task = cfg.task
    train_env = Monitor(task.make_env())
    model = build_model(cfg, train_env, algo_seed, sb3)
    eval_env = task.make_env()
    cap, threshold = task.steps_cap(eval_env), task.reward_threshold(eval_env)
    policy = DeterministicPolicy(model)
    # the same evaluation episodes at each mark as rvq's run of the same seed (rvq.runs.gym)
    callback = checkpoint_callback(
        BaseCallback, cfg.checkpoints,
        lambda model: greedy_metrics(eval_env, policy, evaluation_resets(eval_seed, model.num_timesteps, cfg.eval_episodes),
                                     cap, threshold),
        clock_start)
    agent_path = learn_and_save(model, cfg.steps, callback, out, seed)
    returns = np.array([ep["r"] for ep in callback.episodes], dtype=np.float64)
    success = np.array([math.nan if threshold is None else float(r >= threshold) for r in returns])
    episodes = {"steps": np.array([ep["l"] for ep in callback.episodes], dtype=np.int64), "return": returns,
                "success": success}
    hits = np.flatnonzero(success == 1.0)
    return GymBaselineSeedRun(seed, episodes, callback.rows, int(hits[0]) + 1 if hits.size else None, agent_path,
                              env_steps=int(model.num_timesteps), wall_clock_s=time.perf_counter() - clock_start)


def run(cfg: GymBaselineConfig, out: Path | None = None, *, workers: int = 1, progress: bool = True,
        overwrite: bool = False, label: str | None = None) -> dict:
    """Every seed, then the folder of a step-budgeted ``rvq train gym:`` run (written whole when ``out`` is given)."""
    from rvq.runs.folders import output_folder

    sb3, torch = require_sb3()
    with output_folder(out, overwrite) as stage:
        runs = map_seeds(train_seed, list(range(cfg.seeds)), cfg, stage, workers=workers,
                         label=f"{cfg.env_id} {cfg.algo}", progress=progress)
        completed = [len(r.episodes["steps"]) for r in runs]
        view = SummaryView(cfg.algo, cfg.seeds, min(completed), cfg.base_seed, cfg.checkpoints)
        summary = summarise(view, runs, math.nan, 0, "gym")
        for i, entry in enumerate(summary["checkpoints"]):
            rows = [r.checkpoints[i] for r in runs]
            entry["episode"] = float(np.median([row["episode"] for row in rows]))
            entry["env_steps"] = rows[0]["env_steps"]
        summary["final"] = dict(summary["checkpoints"][-1])
        summary.update({
            "env_id": cfg.env_id, "algo": cfg.algo, "label": label or f"{cfg.algo.upper()} (SB3)",
            "steps": cfg.steps, "eval_every_steps": cfg.eval_every_steps, "episodes_completed": completed,
            "success_rule": success_rule(cfg.task, runs),
            # the last episode of a seed may be unfinished: episodes.csv holds finished ones only
            "training_steps_total_median": float(np.median([r.env_steps for r in runs])),
            "wall_clock_s": float(sum(r.wall_clock_s for r in runs)),
            "wall_clock_s_per_seed": [r.wall_clock_s for r in runs],
            "versions": {"stable_baselines3": sb3.__version__, "torch": torch.__version__},
            "determinism": DETERMINISM,
        })
        if summary["success_rule"] is None:
            for key in ("first_success_median", "first_success", "never_succeeded"):
                summary[key] = None
        if stage is not None:
            write_outputs(stage, cfg, runs, summary)
    return summary
