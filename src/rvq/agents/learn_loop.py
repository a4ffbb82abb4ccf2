"""The loop of ``learn`` (rvq.agents.sb3_style): its arguments, old and new forms, and the steps.

It is the loop of ``rvq train gym:`` with a step budget (rvq.runs.gym.train_gym_seed): the
schedule's annealing set before each episode from the share of the budget done, each episode cut
at the schedule's time limit, and no evaluation inside it (a callback evaluates between episodes).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from rvq.agents.inputs import is_env
from rvq.agents.schedule import Anneal
from rvq.errors import ConfigError
from rvq.progress import ProgressBar

STATS_WINDOW = 100
"""Episodes over which the logged ``rollout/ep_rew_mean`` and ``ep_len_mean`` are averaged (SB3's window)."""


def check_env(agent: Any, env: Any) -> None:
    """Refuse an environment whose spaces are not the ones the agent was built for."""
    if not (hasattr(env, "reset") and hasattr(env, "step")):
        raise ConfigError(f"learn needs a Gymnasium environment (reset and step), got {type(env).__name__}")
    if hasattr(env, "num_envs") and hasattr(env, "single_observation_space"):
        raise ConfigError(f"learn runs one environment, got a vector environment of {env.num_envs}: step it "
                          "with act / update on its batches (the loop in the README)")
    for what, mine in (("observation", agent.observation_space), ("action", agent.action_space)):
        theirs = getattr(env, f"{what}_space", None)
        shape = getattr(theirs, "shape", None)
        if shape is not None and tuple(shape) != tuple(mine.shape):
            raise ConfigError(f"the environment's {what} space has shape {tuple(shape)}, the agent's {mine.shape}: "
                              "pass the environment the agent was built for")
    low, high = getattr(env.action_space, "low", None), getattr(env.action_space, "high", None)
    if low is not None and not (np.array_equal(low, agent.action_space.low) and np.array_equal(high, agent.action_space.high)):
        raise ConfigError(f"the environment's action box [{low.tolist()}, {high.tolist()}] is not the agent's "
                          f"[{agent.action_space.low.tolist()}, {agent.action_space.high.tolist()}]: its commands "
                          "cut the box it was built for; pass that environment")


def learn_arguments(agent: Any, first: Any, env: Any, callback: Any, log_interval: Any, reset: bool | None,
                    kwargs: dict) -> tuple:
    """``(env, total_timesteps, callbacks, log_interval, (from_zero, carry_on), seed)`` from any of ``learn``'s
    call forms."""
    seed = kwargs.pop("seed", None)
    if "total_timesteps" in kwargs:
        if first is not None and not is_env(first):
            raise ConfigError("total_timesteps given twice: pass it once, learn(total_timesteps)")
        if first is not None:
            env = first  # learn(env, total_timesteps=N), the older form
        first, legacy = kwargs.pop("total_timesteps"), first is not None
    elif is_env(first):  # learn(env, N[, callback]), the older form
        first, env, legacy = env, first, True
    else:
        legacy = False
    if kwargs:
        raise ConfigError(f"learn got an unexpected argument '{sorted(kwargs)[0]}' (it takes total_timesteps, env, "
                          "callback, progress_bar, log_interval, reset_num_timesteps and seed)")
    if callable(env) and not is_env(env) and callback is None:
        env, callback = None, env  # learn(N, callback), SB3's positional order
    total = first
    if isinstance(total, bool) or not isinstance(total, (int, np.integer)) or total < 1:
        raise ConfigError(f"total_timesteps must be a positive integer, got {total!r}: learn(10_000) trains 10,000 steps")
    if isinstance(log_interval, bool) or not isinstance(log_interval, (int, np.integer)) or log_interval < 1:
        raise ConfigError(f"log_interval must be a positive integer (episodes between logs), got {log_interval!r}")
    if env is None:
        env = agent.env
        if env is None:
            raise ConfigError("learn needs an environment: build the agent with make_agent(kind, env), or pass "
                              "learn(total_timesteps, env=env), or call set_env(env) first")
    else:
        check_env(agent, env)
        agent.env = env
    # (count from 0, carry on the unfinished episode): the older form counted on from a new episode
    counting = (not legacy, False) if reset is None else (bool(reset), not reset)
    return env, int(total), callbacks_of(callback), int(log_interval), counting, seed


def callbacks_of(callback: Any) -> list[Callable[[dict], Any]]:
    if callback is None:
        return []
    found = list(callback) if isinstance(callback, (list, tuple)) else [callback]
    for c in found:
        if not callable(c):
            raise ConfigError(f"callback must be callable, a list of callables, or None, got {c!r}: "
                              "pass a function of the step dict, or rvq.agents.callbacks' EvalCallback / CheckpointCallback")
    return found


def run_learn(agent: Any, env: Any, total: int, callbacks: list, log_interval: int, counting: tuple[bool, bool],
              seed: Any, *, progress_bar: bool = False) -> Any:
    schedule = agent.schedule
    cap = schedule.episode_steps
    anneal = Anneal(agent, schedule.alpha_end, schedule.epsilon_end)
    carried = getattr(agent, "_unfinished", None)
    agent._unfinished = None
    from_zero, carry_on = counting
    if from_zero:
        agent.num_timesteps = 0
    bar = ProgressBar(total, enabled=bool(progress_bar), label="learn", unit="steps")
    stats = RolloutStats(agent, log_interval)
    done_before = agent.num_timesteps
    try:
        anneal.to(0.0)
        if carried is not None and carry_on and carried[0] is env:
            _, obs, episode_return, episode_steps = carried
        else:
            obs, _ = env.reset(seed=seed)
            agent.reset()
            episode_return, episode_steps = 0.0, 0
        episode, ended = 0, False
        for t in range(1, total + 1):
            action = agent.act(obs)
            next_obs, reward, terminated, truncated, info = env.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated)
            episode_return += float(reward)
            episode_steps += 1
            truncated = bool(truncated) or episode_steps == cap
            agent.num_timesteps = done_before + t
            ended = bool(terminated) or truncated
            episode += ended
            bar.advance()
            step = {"timestep": t, "num_timesteps": agent.num_timesteps, "episode": episode, "obs": obs,
                    "action": action, "reward": float(reward), "next_obs": next_obs, "terminated": bool(terminated),
                    "truncated": truncated, "info": info, "episode_return": episode_return,
                    "episode_steps": episode_steps, "agent": agent} if callbacks else None
            keep_going = all([c(step) is not False for c in callbacks])  # every callback sees every step
            if ended:
                stats.episode_done(episode_return, episode_steps)
            if not keep_going:
                break
            if ended:
                if t < total:
                    anneal.to(t / total)
                    obs, _ = env.reset()
                    agent.reset()
                episode_return, episode_steps = 0.0, 0
            else:
                obs = next_obs
        if not ended:
            agent._unfinished = (env, next_obs, episode_return, episode_steps)
    finally:
        anneal.restore()
        bar.close()
        stats.flush()
    return agent


class RolloutStats:
    """The rollout's statistics, written to the agent's logger every ``log_interval`` episodes."""

    def __init__(self, agent: Any, log_interval: int) -> None:
        self.agent, self.log_interval = agent, log_interval
        self.returns: deque[float] = deque(maxlen=STATS_WINDOW)
        self.lengths: deque[int] = deque(maxlen=STATS_WINDOW)
        self.episodes, self.started, self.steps_at_start = 0, time.monotonic(), agent.num_timesteps
        self.pending = False

    def episode_done(self, episode_return: float, episode_steps: int) -> None:
        self.returns.append(episode_return)
        self.lengths.append(episode_steps)
        self.episodes += 1
        self.pending = True
        if self.episodes % self.log_interval == 0:
            self.flush()

    def flush(self) -> None:
        logger = self.agent.logger
        if logger is None or not self.pending:
            return
        self.pending = False
        elapsed = max(time.monotonic() - self.started, 1e-9)
        cfg = self.agent.config
        logger.record("rollout/ep_rew_mean", float(np.mean(self.returns)))
        logger.record("rollout/ep_len_mean", float(np.mean(self.lengths)))
        logger.record("rollout/exploration_rate", float(cfg.epsilon))
        logger.record("train/learning_rate", float(cfg.alpha))
        logger.record("time/episodes", self.episodes)
        logger.record("time/fps", int((self.agent.num_timesteps - self.steps_at_start) / elapsed))
        logger.record("time/total_timesteps", int(self.agent.num_timesteps))
        logger.dump(step=int(self.agent.num_timesteps))
