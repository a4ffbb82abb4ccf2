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

``learn(total_timesteps, env=None, callback=None, progress_bar=False, log_interval=4,
reset_num_timesteps=True, *, seed=None) -> self``: ``total_timesteps`` environment steps of reset /
``act`` / step / ``update`` on a single-agent Gymnasium env, a new episode whenever one ends. ``env``
is the one given here, else the agent's own (``make_agent(kind, env)``, ``load(path, env=env)``,
``set_env``). ``seed`` seeds the environment at its first reset (Gymnasium's convention).

- ``reset_num_timesteps=True`` counts ``num_timesteps`` from 0 and starts a new episode; ``False``
  counts on and carries on the episode the last call left unfinished on the same env, as SB3 does.
  ``num_timesteps`` is saved with the agent.
- The agent's ``schedule`` (rvq.agents.schedule.LearnSchedule) anneals alpha and epsilon over each
  call's ``total_timesteps`` and cuts episodes at its time limit, as ``rvq train gym:`` does for an
  agent built from an env; the agent's own values are back when the call returns. An agent built from
  spaces has the schedule that changes nothing.
- ``progress_bar=True`` draws rvq's own bar (rvq.progress) over the steps; the agent's ``logger``
  (``set_logger(rvq.agents.logger.configure(...))``) gets the rollout's statistics every
  ``log_interval`` episodes.
- The older form ``learn(env, total_timesteps, callback)`` still works as it always did: each call
  starts a new episode and counts ``num_timesteps`` on from the last (unless ``reset_num_timesteps``
  is given).

The callback contract:

- ``callback(step)`` is called after every ``update``, with ``step`` a dict holding
  ``timestep`` (1 for the first step of this call), ``num_timesteps``, ``episode`` (episodes
  finished in this call), ``obs``, ``action``, ``reward``, ``next_obs``, ``terminated``,
  ``truncated``, ``info``, ``episode_return`` and ``episode_steps`` (of the episode so far, this
  step included), and ``agent``;
- returning ``False`` (exactly, as SB3's ``_on_step``) stops learning after that step;
  any other return value (``None`` included) continues;
- a list of callbacks calls each in turn, and stops when any says stop;
- rvq.agents.callbacks holds an evaluation callback and a checkpoint callback of this shape.

SB3's ``BaseCallback`` objects need an SB3 model (its logger, a VecEnv) and are not taken.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from rvq.agents.inputs import describe
from rvq.agents.learn_loop import check_env, learn_arguments, run_learn
from rvq.agents.schedule import LearnSchedule
from rvq.config import from_mapping, to_dict
from rvq.errors import CheckpointError, ConfigError


class Sb3StyleMixin:
    """SB3-style ``predict`` and ``learn`` for any class with the agent protocol's public methods."""

    num_timesteps: int = 0
    """Environment steps ``learn`` has taken (saved with the agent)."""
    schedule: LearnSchedule = LearnSchedule()
    env: Any = None
    logger: Any = None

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

    def learn(self, total_timesteps: Any = None, /, env: Any = None, callback: Any = None, progress_bar: bool = False,
              log_interval: int = 4, reset_num_timesteps: bool | None = None, **kwargs: Any):
        """Train for ``total_timesteps`` environment steps; returns the agent (see the module docstring)."""
        return run_learn(self, *learn_arguments(self, total_timesteps, env, callback, log_interval,
                                                reset_num_timesteps, kwargs), progress_bar=progress_bar)

    def set_env(self, env: Any) -> None:
        """The environment ``learn`` trains on when it is given none; its spaces must be the agent's."""
        check_env(self, env)
        self.env = env

    def get_env(self) -> Any:
        return self.env

    def set_logger(self, logger: Any) -> None:
        """Where ``learn`` records its statistics (rvq.agents.logger.configure); None: nowhere."""
        self.logger = logger

    def learn_meta(self) -> dict[str, Any]:
        """What ``save`` records of training besides the tables: the step count and the schedule."""
        return {"num_timesteps": int(self.num_timesteps), "schedule": to_dict(self.schedule)}

    def restore_learn_meta(self, meta: dict[str, Any], path: Any) -> None:
        steps = meta.get("num_timesteps", 0)
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise CheckpointError(f"{path}: num_timesteps must be a non-negative integer, got {steps!r}")
        try:
            self.schedule = from_mapping(LearnSchedule, meta.get("schedule") or {})
        except ConfigError as exc:
            raise CheckpointError(f"{path}: the agent file's schedule is not valid ({exc})") from None
        self.num_timesteps = steps

    def __repr__(self) -> str:
        cfg = self.config
        default = type(cfg)()
        changed = ", ".join(f"{f.name}={getattr(cfg, f.name)!r}" for f in dataclasses.fields(cfg)
                            if getattr(cfg, f.name) != getattr(default, f.name))
        parts = [f"kind={self.kind!r}", f"observation_shape={self.observation_space.shape}",
                 f"action_shape={self.action_space.shape}", f"commands={self.commands.n}",
                 f"engine={self.engine!r}", f"num_timesteps={self.num_timesteps}"]
        if self.schedule != LearnSchedule():
            parts.append(f"schedule={self.schedule!r}")
        parts.append(f"config={type(cfg).__name__}({changed})")
        return f"{type(self).__name__}({', '.join(parts)})"


def _starts(episode_start: Any, i: int) -> bool:
    if episode_start is None:
        return False
    flags = np.atleast_1d(np.asarray(episode_start, dtype=bool))
    return bool(flags[i]) if i < flags.size else False
