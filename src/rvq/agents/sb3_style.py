"""``predict`` and ``learn`` with Stable-Baselines3's calling conventions, on top of the agent protocol.

rvq's core is ``act`` / ``greedy`` / ``update`` / ``reset`` (rvq.agents.base.Agent); these two
methods translate SB3's habits onto it, so ``stable_baselines3.common.evaluation.evaluate_policy``
and other tools written against SB3's ``predict`` take an rvq agent unchanged.

``predict(observation, state=None, episode_start=None, deterministic=False) -> (action, None)``:

- ``deterministic=True`` is ``greedy``, ``False`` is ``act`` (the exploring behaviour policy),
  SB3's default included.
- One observation (shape ``(n_obs,)``) gives one action (``(n_act,)``).
- A batch (shape ``(n_envs, n_obs)``, what a VecEnv hands out and what ``evaluate_policy`` passes)
  gives ``(n_envs, n_act)``, one row at a time. An rvq agent has one per-episode memory (the
  greedy deadlock record of ``greedy_unstick``, the pending step): with one environment
  (``n_envs == 1``, what ``evaluate_policy`` makes of a plain ``gym.Env``) that memory follows
  the episode, and ``episode_start`` (SB3's "this row starts a new episode") calls ``reset``.
  With several environments the memory cannot belong to all of them, so every row is acted on
  after a ``reset``: each row's action depends on that row's observation alone, without the
  deadlock remedy's memory (evaluate one environment at a time to keep it).
- ``state`` is SB3's recurrent state; rvq's agents have none, so it is ignored and None comes back.

``learn(env, total_timesteps, callback=None, *, seed=None) -> self``: ``total_timesteps``
environment steps of reset / ``act`` / step / ``update`` on a single-agent Gymnasium env, a
new episode whenever one ends. ``seed`` seeds the environment at its first reset (Gymnasium's
convention). The callback contract:

- ``callback(step)`` is called after every ``update``, with ``step`` a dict holding
  ``timestep`` (1 for the first step of this call), ``num_timesteps`` (every learn call's steps
  so far), ``episode`` (episodes finished in this call), ``obs``, ``action``, ``reward``,
  ``next_obs``, ``terminated``, ``truncated``, ``info``, ``episode_return`` and
  ``episode_steps`` (of the episode so far, this step included);
- returning ``False`` (exactly, as SB3's ``_on_step``) stops learning after that step;
  any other return value (``None`` included) continues.

SB3's ``BaseCallback`` objects need an SB3 model (a logger, a training env) and are not taken.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from rvq.agents.inputs import describe
from rvq.errors import ConfigError


class Sb3StyleMixin:
    """SB3-style ``predict`` and ``learn`` for any class with the agent protocol's public methods."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[np.ndarray, None]:
        """An action for one observation or for a batch of them; see the module docstring."""
        n_obs = self.observation_space.shape[0]
        try:
            x = np.asarray(observation, dtype=np.float64)
        except (TypeError, ValueError):
            x = None
        if x is None or x.ndim not in (1, 2) or x.shape[-1] != n_obs or (x.ndim == 2 and x.shape[0] < 1):
            raise ConfigError(f"predict takes one observation of {n_obs} numbers or a batch of shape (n, {n_obs}), "
                              f"got {describe(observation)}")
        choose = self.greedy if deterministic else self.act
        dtype = self.action_space.dtype
        if x.ndim == 1:
            if _starts(episode_start, 0):
                self.reset()
            return np.asarray(choose(x), dtype=dtype), None
        if x.shape[0] == 1:
            if _starts(episode_start, 0):
                self.reset()
            return np.asarray(choose(x[0]), dtype=dtype)[None, :], None
        finite = np.isfinite(x).all(axis=1)
        if not finite.all():  # refused before any row acts, as act refuses a batch
            bad = int(np.flatnonzero(~finite)[0])
            raise ConfigError(f"row {bad} of the batch: observation must be finite numbers, got {x[bad].tolist()!r}")
        rows = []
        for row in x:
            self.reset()  # the one per-episode memory cannot follow several environments
            rows.append(np.asarray(choose(row), dtype=dtype))
        return np.stack(rows), None

    def learn(self, env: Any, total_timesteps: int, callback: Callable[[dict], Any] | None = None,
              *, seed: int | None = None):
        """Train on ``env`` for ``total_timesteps`` steps; returns the agent (see the module docstring)."""
        if isinstance(total_timesteps, bool) or not isinstance(total_timesteps, (int, np.integer)) or total_timesteps < 1:
            raise ConfigError(f"total_timesteps must be a positive integer, got {total_timesteps!r}")
        if callback is not None and not callable(callback):
            raise ConfigError(f"callback must be callable (or None), got {callback!r}")
        if not (hasattr(env, "reset") and hasattr(env, "step")):
            raise ConfigError(f"learn needs a Gymnasium environment (reset and step), got {type(env).__name__}")
        if isinstance(env, gym.vector.VectorEnv):
            raise ConfigError(f"learn runs one environment, got a vector environment of {env.num_envs}: step it "
                              "with act / update on its batches (the loop in the README)")
        done_before = getattr(self, "num_timesteps", 0)
        obs, _ = env.reset(seed=seed)
        self.reset()
        episode, episode_return, episode_steps = 0, 0.0, 0
        for t in range(1, int(total_timesteps) + 1):
            action = self.act(obs)
            next_obs, reward, terminated, truncated, info = env.step(action)
            self.update(obs, action, reward, next_obs, terminated, truncated)
            episode_return += float(reward)
            episode_steps += 1
            self.num_timesteps = done_before + t
            ended = bool(terminated or truncated)
            episode += ended
            keep_going = True
            if callback is not None:
                keep_going = callback({
                    "timestep": t, "num_timesteps": self.num_timesteps, "episode": episode, "obs": obs,
                    "action": action, "reward": float(reward), "next_obs": next_obs,
                    "terminated": bool(terminated), "truncated": bool(truncated), "info": info,
                    "episode_return": episode_return, "episode_steps": episode_steps,
                }) is not False
            if not keep_going:
                break
            if ended:
                obs, _ = env.reset()
                self.reset()
                episode_return, episode_steps = 0.0, 0
            else:
                obs = next_obs
        return self


def _starts(episode_start: Any, i: int) -> bool:
    if episode_start is None:
        return False
    flags = np.atleast_1d(np.asarray(episode_start, dtype=bool))
    return bool(flags[i]) if i < flags.size else False
