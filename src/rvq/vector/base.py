"""What the native vector environments share: the engine, the sub-environments' Generators, batched actions."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from rvq import compiled
from rvq.errors import ActionError, ConfigError


MAX_NUM_ENVS = 1 << 22
"""The most sub-environments one vector env takes: about 4 GiB of their Generators (a kilobyte each),
refused before any is made instead of the process running out of memory."""


class RuleVectorEnv(VectorEnv):
    """A VectorEnv whose step is one call of an environment rule over all sub-environments.

    Subclasses set the spaces and state arrays and call :meth:`_begin` in their constructor.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def _begin(self, num_envs: int, render_mode: str | None, engine: str, infos: bool) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ConfigError(f"num_envs must be a positive integer, got {num_envs!r}")
        if num_envs > MAX_NUM_ENVS:
            raise ConfigError(f"num_envs must be at most {MAX_NUM_ENVS:,} (MAX_NUM_ENVS), got {num_envs:,}: each "
                              "sub-environment holds a Generator of its own, about a kilobyte")
        if not isinstance(infos, (bool, np.bool_)):
            raise ConfigError(f"infos must be True or False, got {infos!r}")
        self._with_infos = bool(infos)
        if render_mode is not None:
            raise ConfigError(f"the native vector environment renders nothing: render_mode must be None, got {render_mode!r}")
        chosen = compiled.resolve_engine(engine)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.metadata = dict(self.metadata)
        # compiled: the kernels' namespace; None steps the rules in plain Python
        self._kernels = compiled.kernels() if chosen == "fast" else None
        self.engine = "fast" if self._kernels is not None else "reference"
        self._generators: list[np.random.Generator | None] = [None] * self.num_envs
        self._table: np.ndarray | None = None
        self._ready = False  # every sub-environment reset once (and not closed since)
        self._entries: dict = {}  # compiled steps, called without numba's dispatch (rvq.compiled.envs.entry)

    def __getstate__(self) -> dict[str, Any]:
        # the kernels' namespace is a module, and the compiled steps and Generator table are this process's
        state = self.__dict__.copy()
        state.update(_kernels=None, _table=None, _entries={})
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self.engine == "fast":
            self._kernels = compiled.kernels()

    def _seed(self, seed: int | Sequence[int | None] | None, mask: np.ndarray) -> None:
        """Seed the sub-environments in ``mask`` as SyncVectorEnv does: an int ``s`` gives sub-env ``i`` ``s + i``."""
        if seed is None:
            seeds: Sequence[int | None] = [None] * self.num_envs
        elif _is_seed(seed):
            seeds = [int(seed) + i for i in range(self.num_envs)]
            super().reset(seed=int(seed))
        else:
            seeds = list(seed) if isinstance(seed, (Sequence, np.ndarray)) and not isinstance(seed, str) else []
            if len(seeds) != self.num_envs or not all(s is None or _is_seed(s) for s in seeds):
                raise ConfigError(f"seed must be a non-negative int, None or a list of {self.num_envs} of them, "
                                  f"got {seed!r}")
        for i in np.flatnonzero(mask):
            # gymnasium.Env.reset: a new Generator for a seed, or for the first reset
            if seeds[i] is not None or self._generators[i] is None:
                self._generators[i], _ = seeding.np_random(None if seeds[i] is None else int(seeds[i]))
                self._table = None
        self._ready = all(g is not None for g in self._generators)
        self.closed = False  # VectorEnv.close does nothing to an env it closed before, reset or not

    def _reset_mask(self, options: dict[str, Any] | None) -> tuple[dict[str, Any] | None, np.ndarray]:
        if options is not None and not isinstance(options, Mapping):
            raise ConfigError(f"reset options must be a dict, got {type(options).__name__}")
        if options is None or "reset_mask" not in options:
            return options, np.ones(self.num_envs, dtype=np.bool_)
        options = dict(options)
        mask = options.pop("reset_mask")
        if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)):
            raise ConfigError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
        if not mask.any():
            raise ConfigError("options['reset_mask'] must reset at least one sub-environment")
        return options, mask

    def _rng_argument(self):
        """The sub-environments' Generators as the rule takes them: a table when compiled (rvq.compiled.numerics)."""
        if not self._ready:
            raise ConfigError("reset the vector environment (every sub-environment) before stepping it")
        if self._kernels is None:
            return self._generators
        if self._table is None:
            self._table = self._kernels.generator_table(self._generators)
        return self._table

    def _actions(self, actions: Any, width: int, resetting: np.ndarray) -> np.ndarray:
        """The batch as a contiguous float64 ``(num_envs, width)`` array; those of sub-envs about to reset go unread."""
        try:
            values = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ActionError(f"actions must be numbers in an array of shape ({self.num_envs}, {width})") from None
        if values.shape != (self.num_envs, width):
            raise ActionError(f"actions must have shape ({self.num_envs}, {width}), got shape {values.shape}")
        bad = ~np.isfinite(values).all(axis=1) & ~resetting
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ActionError(f"action of sub-environment {i} must be finite, got {values[i].tolist()}")
        return np.ascontiguousarray(values)

    def render(self) -> None:
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self._generators, self._table, self._ready = [None] * self.num_envs, None, False


def _is_seed(seed: Any) -> bool:
    return isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)) and seed >= 0


def step_limit(max_episode_steps: Any) -> int:
    """``max_episode_steps`` as TimeLimit takes it (a positive integer), or no limit for None."""
    if max_episode_steps is None:
        return np.iinfo(np.int64).max
    if isinstance(max_episode_steps, (bool, np.bool_)) or not isinstance(max_episode_steps, (int, np.integer)) \
            or not 0 < max_episode_steps < np.iinfo(np.int64).max:
        raise ConfigError(f"max_episode_steps must be a positive integer (or None), got {max_episode_steps!r}")
    return int(max_episode_steps)


def positions(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(x[i], y[i])`` tuples of Python floats in an object array, as SyncVectorEnv batches a tuple info."""
    # the costliest part of a compiled step's infos; fromiter is the quickest way numpy has
    return np.fromiter(zip(x.tolist(), y.tolist()), dtype=object, count=x.shape[0])


def masked(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """``values`` as SyncVectorEnv's infos: each key with its ``_key`` mask, unmasked entries empty."""
    out: dict[str, Any] = {}
    absent = None if mask.all() else ~mask  # once, not per key: a step's infos cost more than its robots
    for key, value in values.items():
        if absent is not None:
            value[absent] = None if value.dtype == object else 0
        out[key], out[f"_{key}"] = value, mask.copy()
    return out
