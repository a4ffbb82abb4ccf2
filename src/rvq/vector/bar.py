"""``rvq/BarCarryJoint-v0``'s native vector environment: N teams, one call of a rule per step."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector.utils import batch_space

from rvq.envs.bar_rules import AGENTS, MASTER, SLAVE, describe_violation, observe_master, observe_slave, team_start
from rvq.envs.bar_joint import BarCarryJointEnv, step_teams
from rvq.errors import ConfigError
from rvq.units.numerics import hypot
from rvq.vector.base import RuleVectorEnv, masked, positions

_FLAGS = 512  # every combination of the nine violation flags
# describe_violation of every flags value, per agent: the infos' violations in one gather
_VIOLATIONS = {a: np.array([describe_violation(f, a) for f in range(_FLAGS)], dtype=object) for a in AGENTS}


class BarJointVectorEnv(RuleVectorEnv):
    """``num_envs`` copies of :class:`rvq.envs.bar_joint.BarCarryJointEnv` (keyword arguments as there).

    Each step is one call of :func:`rvq.envs.bar_joint.step_teams`, compiled when numba
    is importable (``engine="auto"``; ``"reference"`` forces plain Python, ``"fast"``
    requires numba). Infos are SyncVectorEnv's batching of the joint env's: per robot
    ``violation``, ``position``, ``bar_length`` and ``past_wall``, and ``is_success``;
    ``infos=False`` returns empty ones (most of a compiled step's cost, as for navigation).
    """

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, engine: str = "auto",
                 infos: bool = True, **kwargs: Any) -> None:
        self._env = BarCarryJointEnv(**kwargs)  # checks the arguments; its rules' world and spaces
        if self._env.team.config.draws_gate:  # step_teams steps one fixed wall
            raise ConfigError("the native vector bar env runs the layout's gate only; for a drawn gate use "
                              "gymnasium.make_vec('rvq/BarCarryJoint-v0', vectorization_mode='sync', ...)")
        self._begin(num_envs, render_mode, engine, infos)
        world = self._env.team.world()
        self._world = world if self._kernels is not None else world.plain()
        self._plain_world = world.plain()
        self._weight = self._env.slave_reward_weight
        self.single_observation_space = self._env.observation_space
        self.single_action_space = self._env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._positions = np.zeros((n, 4))
        self._steps, self._flags = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self._reset_next = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, self.single_observation_space.shape[0]), dtype=np.float32)
        self._rewards, self._lengths = np.zeros(n), np.zeros(n)
        self._terminated, self._truncated = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        options, mask = self._reset_mask(options)
        # stricter than the PettingZoo env, which PettingZoo's api_test has take any option
        unknown = sorted(set(options or {}) - {"master_start", "slave_start"})
        if unknown:
            raise ConfigError(f"unknown reset option {unknown[0]!r}; the options are 'master_start' and 'slave_start'")
        master, slave = self._env.team.start_of(options)
        self._seed(seed, mask)
        w = self._plain_world
        for i in np.flatnonzero(mask):
            p = self._positions[i]
            p[:] = team_start(w, self._generators[i], master[0], master[1], slave[0], slave[1])
            self._steps[i] = self._flags[i] = 0
            self._reset_next[i] = self._terminated[i] = self._truncated[i] = False
            observe_master(w, p[0], p[1], self._obs[i])
            observe_slave(w, p[0], p[1], p[2], p[3], self._obs[i, 2:])
            self._lengths[i] = hypot(p[0] - p[2], p[1] - p[3])
        return self._obs.copy(), self._infos(mask)

    def step(self, actions):
        fractions = self._actions(actions, 2, self._reset_next)
        args = (self._world, self._rng_argument(), self._weight, fractions, self._positions, self._steps,
                self._reset_next, self._obs, self._rewards, self._terminated, self._truncated, self._flags,
                self._lengths)
        if self._kernels is None:
            step_teams(*args)
        else:
            # without numba's dispatch (rvq.fast.envs.entry): typing the world's fields cost 3-4 us a step
            if "step" not in self._entries:
                self._entries["step"] = self._kernels.entry(self._kernels.bar_joint_steps, args)
            self._entries["step"](*args)
        return (self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(),
                self._infos(np.ones(self.num_envs, dtype=np.bool_)))

    def _infos(self, mask: np.ndarray) -> dict[str, Any]:
        """The joint env's info of the sub-envs in ``mask``, batched as SyncVectorEnv batches them."""
        if not self._with_infos:
            return {}
        finish = self._plain_world.finish_x
        infos: dict[str, Any] = {}
        for agent, column in ((MASTER, 0), (SLAVE, 2)):
            x, y = self._positions[:, column], self._positions[:, column + 1]
            values = {"violation": _VIOLATIONS[agent][self._flags], "position": positions(x, y),
                      "bar_length": self._lengths.copy(), "past_wall": x > finish}
            infos[agent], infos[f"_{agent}"] = masked(values, mask), mask.copy()
        infos.update(masked({"is_success": self._terminated.copy()}, mask))
        return infos
