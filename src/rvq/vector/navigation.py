"""``rvq/Navigation-v0``'s native vector environment: N robots, one call of a rule per step."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector.utils import batch_space

from rvq.envs.navigation import NavigationEnv, in_goal, observe, step_robots
from rvq.errors import ActionError
from rvq.vector.base import RuleVectorEnv, masked, positions, step_limit

_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


class NavigationVectorEnv(RuleVectorEnv):
    """``num_envs`` copies of :class:`rvq.envs.navigation.NavigationEnv` (keyword arguments as there).

    ``max_episode_steps`` truncates as ``gymnasium.wrappers.TimeLimit`` does (``make_vec``
    passes the registration's 500). Each step is one call of
    :func:`rvq.envs.navigation.step_robots`, compiled when numba is importable
    (``engine="auto"``; ``"reference"`` forces plain Python, ``"fast"`` requires numba).
    Infos are SyncVectorEnv's: ``position`` (an object array of ``(x, y)``), ``bumped``,
    ``steps``, ``distance_travelled`` and ``is_success``, each with its ``_key`` mask;
    ``infos=False`` returns empty ones instead (building them costs several times the compiled
    step itself).
    """

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None,
                 engine: str = "auto", infos: bool = True, **kwargs: Any) -> None:
        self._env = NavigationEnv(**kwargs)  # checks the arguments; its rules' world and spaces
        self._begin(num_envs, render_mode, engine, infos)
        world = self._env.world()
        self._world = world if self._kernels is not None else world.plain()
        self._plain_world = world.plain()
        self._max_steps = step_limit(max_episode_steps)
        self.single_observation_space = self._env.observation_space
        self.single_action_space = self._env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._x, self._y = np.full(n, world.start_x), np.full(n, world.start_y)
        self._steps, self._travelled = np.zeros(n, dtype=np.int64), np.zeros(n)
        self._reset_next = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, 2), dtype=np.float32)
        self._rewards = np.zeros(n)
        self._terminated, self._truncated = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        self._bumped, self._success = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        self._fractions = np.zeros(n)
        self._no_success = np.zeros(0, dtype=np.bool_)  # infos=False: the step skips in_goal

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        options, mask = self._reset_mask(options)
        start = self._env.start_of(options)
        self._seed(seed, mask)
        for i in np.flatnonzero(mask):
            self._x[i], self._y[i] = float(start[0]), float(start[1])
            self._steps[i], self._travelled[i] = 0, 0.0
            self._reset_next[i] = self._terminated[i] = self._truncated[i] = self._bumped[i] = False
            observe(self._plain_world, self._x[i], self._y[i], self._obs[i])
            self._success[i] = in_goal(self._plain_world, self._x[i], self._y[i])
        return self._obs.copy(), self._infos(mask)

    def step(self, actions):
        n = self.num_envs
        if self._kernels is None:
            fractions = self._actions(actions, 1, self._reset_next)[:, 0].copy()
            step_robots(self._world, self._rng_argument(), fractions, self._x, self._y, self._steps, self._travelled,
                        self._reset_next, self._max_steps, self._obs, self._rewards, self._terminated,
                        self._truncated, self._bumped, self._success if self._with_infos else self._no_success)
        else:
            # an agent's float32 batch goes to the kernel as it is: it takes the fractions and checks them
            if not (type(actions) is np.ndarray and actions.shape == (n, 1) and actions.dtype in _DTYPES
                    and actions.flags.c_contiguous and actions.flags.aligned):
                actions = np.require(self._actions(actions, 1, self._reset_next), requirements="CA")
            args = (self._world, self._rng_argument(), actions, self._fractions, self._x, self._y, self._steps,
                    self._travelled, self._reset_next, self._max_steps, self._obs, self._rewards, self._terminated,
                    self._truncated, self._bumped, self._success if self._with_infos else self._no_success)
            step = self._entries.get(actions.dtype)
            if step is None:
                step = self._entries[actions.dtype] = self._kernels.entry(self._kernels.navigation_steps, args)
            bad = step(*args)
            if bad >= 0:
                raise ActionError(f"action of sub-environment {bad} must be finite, got "
                                  f"{np.asarray(actions[bad], dtype=np.float64).tolist()}")
        return (self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(),
                self._infos(np.ones(n, dtype=np.bool_)) if self._with_infos else {})

    def _infos(self, mask: np.ndarray) -> dict[str, Any]:
        """NavigationEnv's info of the sub-envs in ``mask``, batched as SyncVectorEnv batches them."""
        if not self._with_infos:
            return {}
        values = {"position": positions(self._x, self._y), "bumped": self._bumped.copy(),
                  "steps": self._steps.copy(), "distance_travelled": self._travelled.copy(),
                  "is_success": self._success.copy()}
        return masked(values, mask)
