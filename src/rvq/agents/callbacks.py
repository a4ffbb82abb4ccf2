"""Callbacks for ``learn`` (rvq.agents.sb3_style): evaluating the greedy policy, saving checkpoints.

Each is a callable of the step dict ``learn`` hands every callback, so it goes wherever a plain
function does, alone or in a list beside others. They act between episodes, after the step that
ends the episode reaching each multiple of their frequency: an evaluation plays whole episodes and
resets the agent's per-episode memory, which the training episode under way still needs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents.inputs import folder_to_make, make_folder
from rvq.errors import ConfigError, reporting


def evaluate(agent: Any, env: Any, n_episodes: int = 10, *, deterministic: bool = True,
             max_steps: int = 0) -> tuple[list[float], list[int]]:
    """The returns and lengths of ``n_episodes`` episodes of ``greedy`` (``act`` if not ``deterministic``).

    ``max_steps``: cut an episode after that many steps (0: the environment ends it). No learning.
    """
    returns, lengths = [], []
    choose = agent.greedy if deterministic else agent.act
    for _ in range(n_episodes):
        obs, _ = env.reset()
        agent.reset()
        total, steps, over = 0.0, 0, False
        while not over:
            obs, reward, terminated, truncated, _ = env.step(choose(obs))
            total += float(reward)
            steps += 1
            over = bool(terminated or truncated) or steps == max_steps
        returns.append(total)
        lengths.append(steps)
    return returns, lengths


def _frequency(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ConfigError(f"{name} must be a positive number of environment steps, got {value!r}: "
                          f"set {name} = 10_000 to act every 10,000 steps")
    return int(value)


class PeriodicCallback:
    """Calls ``run(step)`` after the episode that reaches each multiple of ``every`` steps of ``num_timesteps``."""

    def __init__(self, every: int) -> None:
        self.every = every
        self.next_mark: int | None = None

    def __call__(self, step: dict) -> Any:
        if self.next_mark is None or step["timestep"] == 1:
            self.next_mark = (step["num_timesteps"] - 1) // self.every * self.every + self.every
        if not (step["terminated"] or step["truncated"]) or step["num_timesteps"] < self.next_mark:
            return None
        self.next_mark = step["num_timesteps"] // self.every * self.every + self.every
        return self.run(step)

    def run(self, step: dict) -> Any:
        raise NotImplementedError


class EvalCallback(PeriodicCallback):
    """The greedy policy's mean return over ``n_eval_episodes`` on ``eval_env``, every ``eval_freq`` steps.

    ``evaluations`` lists ``(num_timesteps, mean_return, mean_length)``; ``best_mean_reward`` is the best
    mean so far. ``best_model_save_path``: the agent is saved there as ``best_model.npz`` at each new best;
    ``log_path``: ``evaluations.npz`` (timesteps, results, ep_lengths, SB3's names) is rewritten there after
    each evaluation. With the agent's logger set, ``eval/mean_reward`` and ``eval/mean_ep_length`` go to it.
    ``eval_env`` should be another instance than the training env, which is mid-episode when it runs.
    """

    def __init__(self, eval_env: Any, eval_freq: int = 10_000, n_eval_episodes: int = 5, *, deterministic: bool = True,
                 best_model_save_path: str | Path | None = None, log_path: str | Path | None = None,
                 verbose: int = 0) -> None:
        super().__init__(_frequency("eval_freq", eval_freq))
        if not (hasattr(eval_env, "reset") and hasattr(eval_env, "step")):
            raise ConfigError(f"eval_env must be a Gymnasium environment, got {type(eval_env).__name__}: "
                              "pass gymnasium.make(...) of the training task")
        if isinstance(n_eval_episodes, bool) or not isinstance(n_eval_episodes, int) or n_eval_episodes < 1:
            raise ConfigError(f"n_eval_episodes must be a positive integer, got {n_eval_episodes!r}")
        self.eval_env, self.n_eval_episodes, self.deterministic = eval_env, n_eval_episodes, deterministic
        self.best_model_save_path = None if best_model_save_path is None else folder_to_make(
            best_model_save_path, "best_model_save_path")
        self.log_path = None if log_path is None else folder_to_make(log_path, "log_path")
        self.verbose = verbose
        self.evaluations: list[tuple[int, float, float]] = []
        self.results: list[list[float]] = []
        self.ep_lengths: list[list[int]] = []
        self.best_mean_reward = -math.inf

    def run(self, step: dict) -> None:
        agent = step["agent"]
        returns, lengths = evaluate(agent, self.eval_env, self.n_eval_episodes, deterministic=self.deterministic,
                                    max_steps=agent.schedule.episode_steps)
        mean_return, mean_length = float(np.mean(returns)), float(np.mean(lengths))
        t = int(step["num_timesteps"])
        self.evaluations.append((t, mean_return, mean_length))
        self.results.append(returns)
        self.ep_lengths.append(lengths)
        if agent.logger is not None:
            agent.logger.record("eval/mean_reward", mean_return)
            agent.logger.record("eval/mean_ep_length", mean_length)
            agent.logger.dump(step=t)
        if self.verbose:
            print(f"eval at {t} steps: mean return {mean_return:.4g} over {len(returns)} episodes, "
                  f"mean length {mean_length:.4g}")
        if self.log_path is not None:
            make_folder(self.log_path)
            with reporting("write", self.log_path / "evaluations.npz"):
                np.savez(self.log_path / "evaluations.npz", timesteps=np.array([e[0] for e in self.evaluations]),
                         results=np.array(self.results), ep_lengths=np.array(self.ep_lengths))
        if mean_return > self.best_mean_reward:
            self.best_mean_reward = mean_return
            if self.best_model_save_path is not None:
                make_folder(self.best_model_save_path)
                agent.save(self.best_model_save_path / "best_model.npz")


class CheckpointCallback(PeriodicCallback):
    """The agent saved as ``{name_prefix}_{num_timesteps}_steps.npz`` in ``save_path`` every ``save_freq`` steps."""

    def __init__(self, save_freq: int, save_path: str | Path, name_prefix: str = "rvq_model", verbose: int = 0) -> None:
        super().__init__(_frequency("save_freq", save_freq))
        if not isinstance(name_prefix, str) or not name_prefix or Path(name_prefix).name != name_prefix:
            raise ConfigError(f"name_prefix must be a file name's start, not a path, got {name_prefix!r}: put the "
                              "folder in save_path")
        self.save_path, self.name_prefix, self.verbose = folder_to_make(save_path, "save_path"), name_prefix, verbose
        self.saved: list[Path] = []

    def run(self, step: dict) -> None:
        make_folder(self.save_path)
        path = self.save_path / f"{self.name_prefix}_{int(step['num_timesteps'])}_steps.npz"
        step["agent"].save(path)
        self.saved.append(path)
        if self.verbose:
            print(f"saved {path}")
