"""Running episodes of a single-agent Gymnasium environment with an rvq agent, and what a seed's run records.

Environment-agnostic: navigation uses it, and so does ``rvq train gym:ENV_ID``. Metrics
the environment does not report (``distance_travelled``, ``bumped``) come out as NaN / 0.
A :class:`SeedRun` is what one seed of any task produced, on either engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

Mode = Literal["learn", "greedy", "epsilon"]


@dataclass
class SeedRun:
    """What one seed produced: per-episode arrays and per-checkpoint evaluations."""

    seed: int
    episodes: dict[str, np.ndarray]
    checkpoints: list[dict]
    first_success: int | None
    agent_path: str | None = None


def checkpoint_schedule(total: int, every: int) -> list[int]:
    """Evaluate every ``every`` episodes and always after the last one."""
    points = list(range(every, total + 1, every))
    return points if points and points[-1] == total else points + [total]


@dataclass(frozen=True)
class EpisodeStats:
    steps: int
    episode_return: float
    success: bool
    path_length: float
    bumps: int
    reported_success: bool | None = None
    """``info["is_success"]`` of the episode's last step, None where the environment does not say
    (a gym task then judges success by the spec's reward_threshold, or not at all)."""


def save_seed_agent(agent: Any, agent_dir: Path | None, seed: int) -> str | None:
    """Save a single-robot run's agent as ``agent_dir/seed_NNN.npz``; its path, or None without a folder."""
    if agent_dir is None:
        return None
    agent_dir.mkdir(parents=True, exist_ok=True)
    path = str(agent_dir / f"seed_{seed:03d}.npz")
    agent.save(path, role="robot")
    return path


def run_episode(env: Any, agent: Any, *, mode: Mode, max_steps: int, seed: int | None = None,
                rng: np.random.Generator | None = None, epsilon: float = 0.05,
                trace: list | None = None) -> EpisodeStats:
    """One episode; ``learn`` explores and updates, ``greedy`` and ``epsilon`` only evaluate.

    The compiled twins of a navigation episode are rvq.fast.episodes.learn_episode and eval_episode.

    ``epsilon`` replaces the greedy action by a uniform random one with that probability
    (drawn from ``rng``), the usual epsilon = 0.05 evaluation policy. ``trace``, when given,
    collects the positions the environment reports in ``info["position"]``.
    """
    obs, info = env.reset(seed=seed)
    agent.reset()
    total, bumps, success = 0.0, 0, False
    low, high = env.action_space.low, env.action_space.high
    if trace is not None:
        trace.append(info.get("position"))
    steps = 0
    for steps in range(1, max_steps + 1):
        if mode == "learn":
            action = agent.act(obs)
        elif mode == "epsilon" and rng.random() < epsilon:
            action = rng.uniform(low, high).astype(np.float32)
        else:
            action = agent.greedy(obs)
        next_obs, reward, terminated, truncated, info = env.step(action)
        truncated = truncated or steps == max_steps
        if mode == "learn":
            agent.update(obs, action, reward, next_obs, terminated, truncated)
        total += float(reward)
        bumps += bool(info.get("bumped", False))
        if trace is not None:
            trace.append(info.get("position"))
        obs = next_obs
        if terminated:
            success = bool(info.get("is_success", True))
            break
        if truncated:
            break
    path = info.get("distance_travelled", math.nan)
    reported = bool(info["is_success"]) if "is_success" in info else None
    return EpisodeStats(steps, total, success, float(path), bumps, reported)
