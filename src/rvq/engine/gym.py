"""One seed of an rvq agent on a Gymnasium environment with box spaces (``rvq train gym:ENV_ID``).

The loop runs in Python; the agent's own steps are compiled unless ``engine`` is
``reference`` (rvq.agents.base.CommandAgent). ``cfg`` is duck-typed (rvq.experiments.gym_task.GymTaskConfig is one);
this reads its ``agent``, ``base_seed``, ``episodes``, ``checkpoints``, ``eval_episodes``,
``make_env()``, ``agent_config(n_obs)``, ``reward_threshold(env)`` and ``steps_cap(env)``.

Success is what the task defines: ``info["is_success"]`` at an episode's last step where the
environment reports it, else a return at or above the spec's ``reward_threshold``, else
nothing (NaN in episodes.csv, no success rate at the checkpoints). A termination alone is
no success: falling off a task also terminates it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents import make_agent
from rvq.engine import monitor
from rvq.engine.episodes import EpisodeStats, SeedRun, run_episode, save_seed_agent
from rvq.engine.seeding import run_seeds


def judged_success(stats: EpisodeStats, threshold: float | None) -> float:
    """1.0 / 0.0 for a success or a failure, NaN where the task does not define success."""
    if stats.reported_success is not None:
        return float(stats.reported_success)
    if threshold is not None:
        return float(stats.episode_return >= threshold)
    return math.nan


def train_gym_seed(cfg: Any, agent_dir: Path | None, engine: str, seed: int) -> SeedRun:
    env_seed, agent_seed, eval_seed = run_seeds(cfg.base_seed, seed, 3)
    env, eval_env = cfg.make_env(), cfg.make_env()
    agent_cfg = cfg.agent_config(env.observation_space.shape[0])
    agent = make_agent(cfg.agent, env.observation_space, env.action_space, agent_cfg, seed=agent_seed, engine=engine)
    cap = cfg.steps_cap(env)
    threshold = cfg.reward_threshold(env)
    n = cfg.episodes
    cols = {k: np.zeros(n, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("success", np.float64))}
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    checkpoints, first_success = [], None
    marks = set(cfg.checkpoints)
    for ep in range(n):
        stats = run_episode(env, agent, mode="learn", max_steps=cap)
        success = judged_success(stats, threshold)
        cols["steps"][ep], cols["return"][ep], cols["success"][ep] = stats.steps, stats.episode_return, success
        if success == 1.0 and first_success is None:
            first_success = ep + 1
        if ep + 1 in marks:
            evals = [run_episode(eval_env, agent, mode="greedy", max_steps=cap) for _ in range(cfg.eval_episodes)]
            judged = np.array([judged_success(e, threshold) for e in evals])
            entry: dict[str, Any] = {"episode": ep + 1}
            defined = judged[~np.isnan(judged)]
            if defined.size:
                entry["greedy_success"] = float(np.mean(defined))
            entry["greedy_return"] = float(np.mean([e.episode_return for e in evals]))
            ok = [e.steps for e, s in zip(evals, judged) if s == 1.0]
            entry["greedy_steps"] = float(np.median(ok)) if ok else math.nan
            checkpoints.append(entry)
            monitor.checkpoint_done(seed, checkpoints[-1])
        monitor.episode_done(seed)
    path = save_seed_agent(agent, agent_dir, seed)
    return SeedRun(seed, cols, checkpoints, first_success, path)
