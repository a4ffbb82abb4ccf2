"""Running episodes of a single-agent Gymnasium environment with an rvq agent, and what a seed's run records.

Environment-agnostic: navigation uses it, and so does ``rvq train gym:ENV_ID``. Metrics
the environment does not report (``distance_travelled``, ``bumped``) come out as NaN / 0.
A :class:`SeedRun` is what one seed of any task produced, on either engine.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from rvq.errors import ConfigError, NumericError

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


class CycleWatch:
    """Tells a greedy replay that it goes round a loop: its observations repeat with a period.

    A greedy policy without memory, in a deterministic environment whose observation is its
    state, that meets an observation again goes round the same loop to the time limit (a robot
    pushing into a wall, a heading swinging between two sectors). The watch waits until the
    loop has gone round twice, the last 2p + 1 observations showing period p, so that one
    repetition by chance in an observation that hides part of the state does not end it.
    Called with the observation after the reset and after every step; True: stop here.
    """

    def __init__(self) -> None:
        self.history: list[bytes] = []
        self.last_seen: dict[bytes, int] = {}
        self.cycle: tuple[int, int] | None = None
        """(the step the loop was first entered, its period in steps), once found."""

    def __call__(self, obs: Any) -> bool:
        key = np.ascontiguousarray(obs, dtype=np.float64).tobytes()
        t = len(self.history)
        self.history.append(key)
        before = self.last_seen.get(key)
        self.last_seen[key] = t
        if before is None:
            return False
        period = t - before
        start = t - 2 * period
        if start < 0 or self.history[start:before + 1] != self.history[before:t + 1]:
            return False
        self.cycle = (start, period)
        return True


def env_reward(reward: Any) -> float:
    """An environment's reward as a float: a bool, a string or a non-finite value is the environment's mistake,
    refused before it reaches a return (episodes.csv) or a table."""
    try:
        if isinstance(reward, (bool, np.bool_, str, bytes)):
            raise TypeError
        value = float(reward)
    except (TypeError, ValueError):
        raise ConfigError(f"the environment's reward must be a number, got {reward!r}") from None
    if not math.isfinite(value):
        raise NumericError(f"the environment returned a reward of {value}: rewards must be finite")
    return value


def run_episode(env: Any, agent: Any, *, mode: Mode, max_steps: int, seed: int | None = None,
                rng: np.random.Generator | None = None, epsilon: float = 0.05,
                trace: list | None = None, until: Callable[[Any], bool] | None = None) -> EpisodeStats:
    """One episode; ``learn`` explores and updates, ``greedy`` and ``epsilon`` only evaluate.

    The compiled twins of a navigation episode are rvq.compiled.episodes.learn_episode and eval_episode.

    ``epsilon`` replaces the greedy action by a uniform random one with that probability
    (drawn from ``rng``), the usual epsilon = 0.05 evaluation policy. ``trace``, when given,
    collects the positions the environment reports in ``info["position"]``. ``until``, when given,
    sees every observation and ends the episode (as a truncation) where it answers True.
    """
    obs, info = env.reset(seed=seed)
    agent.reset()
    total, bumps, success = 0.0, 0, False
    low, high = env.action_space.low, env.action_space.high
    if trace is not None:
        trace.append(info.get("position"))
    if until is not None:
        until(obs)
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
        total += env_reward(reward)
        bumps += bool(info.get("bumped", False))
        if trace is not None:
            trace.append(info.get("position"))
        obs = next_obs
        if terminated:
            success = bool(info.get("is_success", True))
            break
        if truncated or (until is not None and until(obs)):
            break
    if not math.isfinite(total):
        raise NumericError(f"the episode's return overflowed to {total}: the environment's rewards are too large "
                           "to add up; scale them down (a reward_scale or a wrapper)")
    path = info.get("distance_travelled", math.nan)
    reported = bool(info["is_success"]) if "is_success" in info else None
    return EpisodeStats(steps, total, success, float(path), bumps, reported)
