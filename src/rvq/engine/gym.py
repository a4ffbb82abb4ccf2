"""One seed of an rvq agent on a Gymnasium environment with box spaces (``rvq train gym:ENV_ID``).

The loop runs in Python; the agent's own steps are compiled unless ``engine`` is
``reference`` (rvq.agents.base.CommandAgent). ``cfg`` is duck-typed (rvq.experiments.gym_task.GymTaskConfig is one);
this reads its ``agent``, ``base_seed``, ``episodes``, ``checkpoints``, ``eval_episodes``,
``make_env()``, ``agent_config(n_obs)`` and ``steps_cap(env)``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents import make_agent
from rvq.engine import monitor
from rvq.engine.episodes import SeedRun, run_episode
from rvq.engine.seeding import run_seeds


def train_gym_seed(cfg: Any, agent_dir: Path | None, engine: str, seed: int) -> SeedRun:
    env_seed, agent_seed, eval_seed = run_seeds(cfg.base_seed, seed, 3)
    env, eval_env = cfg.make_env(), cfg.make_env()
    agent_cfg = cfg.agent_config(env.observation_space.shape[0])
    agent = make_agent(cfg.agent, env.observation_space, env.action_space, agent_cfg, seed=agent_seed, engine=engine)
    cap = cfg.steps_cap(env)
    n = cfg.episodes
    cols = {k: np.zeros(n, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("success", np.bool_))}
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    checkpoints, first_success = [], None
    marks = set(cfg.checkpoints)
    for ep in range(n):
        stats = run_episode(env, agent, mode="learn", max_steps=cap)
        cols["steps"][ep], cols["return"][ep], cols["success"][ep] = stats.steps, stats.episode_return, stats.success
        if stats.success and first_success is None:
            first_success = ep + 1
        if ep + 1 in marks:
            evals = [run_episode(eval_env, agent, mode="greedy", max_steps=cap) for _ in range(cfg.eval_episodes)]
            ok = [e.steps for e in evals if e.success]
            checkpoints.append({
                "episode": ep + 1,
                "greedy_success": float(np.mean([e.success for e in evals])),
                "greedy_return": float(np.mean([e.episode_return for e in evals])),
                "greedy_steps": float(np.median(ok)) if ok else math.nan,
            })
            monitor.checkpoint_done(seed, checkpoints[-1])
        monitor.episode_done(seed)
    path = None
    if agent_dir is not None:
        agent_dir.mkdir(parents=True, exist_ok=True)
        path = str(agent_dir / f"seed_{seed:03d}.npz")
        agent.save(path, role="robot")
    return SeedRun(seed, cols, checkpoints, first_success, path)
