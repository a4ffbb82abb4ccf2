"""One seed of an rvq agent on a Gymnasium environment with box spaces (``rvq train gym:ENV_ID``).

The loop runs in Python; the agent's own steps are compiled unless ``engine`` is
``reference`` (rvq.agents.base.CommandAgent). ``cfg`` is duck-typed (rvq.experiments.gym_task.GymTaskConfig is one);
this reads its ``agent``, ``base_seed``, ``episodes``, ``checkpoints``, ``eval_episodes``,
``steps`` (optional, 0 or missing: none), ``make_env()``, ``agent_config(n_obs)``, ``reward_threshold(env)`` and ``steps_cap(env)``.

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
from rvq.agents.schedule import Anneal
from rvq.runs import monitor
from rvq.runs.episodes import EpisodeStats, SeedRun, run_episode, save_seed_agent
from rvq.runs.seeding import evaluation_resets, run_seeds


def judged_success(stats: EpisodeStats, threshold: float | None) -> float:
    """1.0 / 0.0 for a success or a failure, NaN where the task does not define success."""
    if stats.reported_success is not None:
        return float(stats.reported_success)
    if threshold is not None:
        return float(stats.episode_return >= threshold)
    return math.nan


def greedy_metrics(eval_env: Any, agent: Any, resets: list[int], cap: int, threshold: float | None) -> dict:
    """A checkpoint's metrics: the mean greedy return over one episode per seed of ``resets``
    (rvq.runs.seeding.evaluation_resets), success where the task defines it.

    ``agent`` needs ``reset()`` and ``greedy(obs)``: an rvq agent, or a baseline's deterministic policy.
    """
    evals = [run_episode(eval_env, agent, mode="greedy", max_steps=cap, seed=s) for s in resets]
    judged = np.array([judged_success(e, threshold) for e in evals])
    entry: dict[str, Any] = {}
    defined = judged[~np.isnan(judged)]
    if defined.size:
        entry["greedy_success"] = float(np.mean(defined))
    entry["greedy_return"] = float(np.mean([e.episode_return for e in evals]))
    ok = [e.steps for e, s in zip(evals, judged) if s == 1.0]
    entry["greedy_steps"] = float(np.median(ok)) if ok else math.nan
    return entry


def train_gym_seed(cfg: Any, agent_dir: Path | None, engine: str, seed: int) -> SeedRun:
    """``cfg.episodes`` training episodes, or, where ``cfg.steps`` is set, exactly that many environment steps.

    With a step budget the last episode is cut where the budget ends (a truncation, as a time
    limit is), ``cfg.checkpoints`` are environment steps, and the agent is evaluated after the
    episode that reaches each of them (between episodes, so a training episode is never
    interrupted); each checkpoint records the ``env_steps`` actually taken by then. An episode
    that passes two checkpoints is followed by both evaluations, so every seed has every checkpoint.
    Each checkpoint plays the evaluation episodes of its own mark (rvq.runs.seeding.evaluation_resets),
    so its score does not depend on the schedule around it. An agent's ``learn`` runs the same budget
    a step at a time (rvq.agents.learn_loop.run_learn; tests/agents/test_from_env.py keeps them equal).
    """
    env_seed, agent_seed, eval_seed = run_seeds(cfg.base_seed, seed, 3)
    env, eval_env = cfg.make_env(), cfg.make_env()
    agent_cfg = cfg.agent_config(env.observation_space.shape[0])
    agent = make_agent(cfg.agent, env.observation_space, env.action_space, agent_cfg, seed=agent_seed, engine=engine)
    cap = cfg.steps_cap(env)
    threshold = cfg.reward_threshold(env)
    budget = getattr(cfg, "steps", 0)
    cols: dict[str, list] = {"steps": [], "return": [], "success": []}
    env.reset(seed=env_seed)
    checkpoints, first_success = [], None
    marks = list(cfg.checkpoints)  # episodes, or environment steps with a budget
    done = 0  # environment steps so far
    anneal = Anneal(agent, getattr(cfg, "alpha_end", 1.0), getattr(cfg, "epsilon_end", 1.0))
    while (done < budget) if budget else (len(cols["steps"]) < cfg.episodes):
        anneal.to(done / budget if budget else len(cols["steps"]) / cfg.episodes)
        stats = run_episode(env, agent, mode="learn", max_steps=min(cap, budget - done) if budget else cap)
        done += stats.steps
        episode = len(cols["steps"]) + 1
        success = judged_success(stats, threshold)
        for key, value in (("steps", stats.steps), ("return", stats.episode_return), ("success", success)):
            cols[key].append(value)
        if success == 1.0 and first_success is None:
            first_success = episode
        reached = done if budget else episode
        while len(checkpoints) < len(marks) and marks[len(checkpoints)] <= reached:
            resets = evaluation_resets(eval_seed, marks[len(checkpoints)], cfg.eval_episodes)
            checkpoints.append({"episode": episode, **({"env_steps": done} if budget else {}),
                                **greedy_metrics(eval_env, agent, resets, cap, threshold)})
            monitor.checkpoint_done(seed, checkpoints[-1])
        monitor.episode_done(seed, stats.steps if budget else 1)
    path = save_seed_agent(agent, agent_dir, seed)
    episodes = {"steps": np.array(cols["steps"], dtype=np.int64), "return": np.array(cols["return"], dtype=np.float64),
                "success": np.array(cols["success"], dtype=np.float64)}
    return SeedRun(seed, episodes, checkpoints, first_success, path)
