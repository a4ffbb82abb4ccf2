"""``rvq/BarCarryJoint-v0``'s native vector environment: N teams, one call of a rule per step."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector.utils import batch_space

from rvq.envs.bar_chain import FLAG_VALUES, chain_start, describe_robot, observe_chain, step_chains
from rvq.envs.bar_joint import BarCarryJointEnv, step_teams
from rvq.envs.bar_rules import (AGENTS, MASTER, MASTER_UNDONE_BITS, SLAVE_UNDONE_BITS, describe_violation, observe_master,
                                observe_slave, team_start, undone_by_bar)
from rvq.errors import ConfigError
from rvq.units.numerics import hypot
from rvq.vector.base import RuleVectorEnv, masked, positions

_FLAGS = 512  # every combination of the nine violation flags
# describe_violation of every flags value, per agent: the infos' violations in one gather
_VIOLATIONS = {a: np.array([describe_violation(f, a) for f in range(_FLAGS)], dtype=object) for a in AGENTS}
_CHAIN_VIOLATIONS = np.array([describe_robot(f) for f in range(FLAG_VALUES)], dtype=object)
_UNDONE = {a: np.array([undone_by_bar(f, *(MASTER_UNDONE_BITS if a == MASTER else SLAVE_UNDONE_BITS))
                        for f in range(_FLAGS)]) for a in AGENTS}
_CHAIN_UNDONE = np.array([undone_by_bar(f, *MASTER_UNDONE_BITS) for f in range(FLAG_VALUES)])


class BarJointVectorEnv(RuleVectorEnv):
    """``num_envs`` copies of :class:`rvq.envs.bar_joint.BarCarryJointEnv` (keyword arguments as there).

    Each step is one call of :func:`rvq.envs.bar_joint.step_teams`, compiled when numba
    is importable (``engine="auto"``; ``"reference"`` forces plain Python, ``"fast"``
    requires numba). Infos are SyncVectorEnv's batching of the joint env's: per robot
    ``violation``, ``undone_by_bar``, ``position``, ``bar_length`` and ``past_wall``, and ``is_success``;
    ``infos=False`` returns empty ones (most of a compiled step's cost, as for navigation).

    With ``n_robots >= 3`` a step is one call of :func:`rvq.envs.bar_chain.step_chains`. It is
    compiled only on ``engine="fast"``: no kernel of rvq.compiled holds it, so it is compiled from the
    rule (rvq.compiled.rules) anew in every process that asks, and ``"auto"`` steps it in plain Python.
    """

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, engine: str = "auto",
                 infos: bool = True, **kwargs: Any) -> None:
        self._env = BarCarryJointEnv(**kwargs)  # checks the arguments; its rules' world and spaces
        team = self._env.team
        if team.config.draws_gate:  # step_teams steps one fixed wall
            raise ConfigError("the native vector bar env runs the layout's gate only; for a drawn gate use "
                              "gymnasium.make_vec('rvq/BarCarryJoint-v0', vectorization_mode='sync', ...)")
        self._robots = team.n_robots
        self._agents = tuple(team.possible_agents)
        self._chain = self._robots > 2
        self._begin(num_envs, render_mode, "reference" if self._chain and engine == "auto" else engine, infos)
        world = team.world()
        self._world = world if self._kernels is not None else world.plain()
        self._plain_world = world.plain()
        self._weight = self._env.slave_reward_weight
        self.single_observation_space = self._env.observation_space
        self.single_action_space = self._env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n, robots = self.num_envs, self._robots
        self._steps = np.zeros(n, dtype=np.int64)
        self._reset_next = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, self.single_observation_space.shape[0]), dtype=np.float32)
        self._rewards, self._lengths = np.zeros(n), np.zeros(n)
        self._terminated, self._truncated = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        if self._chain:
            self._starts = np.array(team.starts, dtype=np.float64)
            self._positions, self._prev = np.zeros((n, robots, 2)), np.zeros((n, robots, 2))
            self._headings, self._robot_rewards = np.zeros((n, robots)), np.zeros((n, robots))
            self._flags, self._faults = np.zeros((n, robots), dtype=np.int64), np.zeros((n, robots), dtype=np.int64)
        else:
            self._positions = np.zeros((n, 4))
            self._flags = np.zeros(n, dtype=np.int64)

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        options, mask = self._reset_mask(options)
        # stricter than the PettingZoo env, which PettingZoo's api_test has take any option
        known = {"starts"} if self._chain else {"master_start", "slave_start"}
        unknown = sorted(set(options or {}) - known)
        if unknown:
            raise ConfigError(f"unknown reset option {unknown[0]!r}; the options are "
                              f"{' and '.join(repr(k) for k in sorted(known))}")
        starts = self._env.team.start_of(options)
        self._seed(seed, mask)
        w = self._plain_world
        if self._chain:
            points = np.array(starts, dtype=np.float64)
        for i in np.flatnonzero(mask):
            self._steps[i] = self._flags[i] = 0
            self._reset_next[i] = self._terminated[i] = self._truncated[i] = False
            p = self._positions[i]
            if self._chain:
                chain_start(w, self._generators[i], points, p)
                observe_chain(w, p, self._obs[i])
                continue
            (mx, my), (sx, sy) = starts
            p[:] = team_start(w, self._generators[i], mx, my, sx, sy)
            observe_master(w, p[0], p[1], self._obs[i])
            observe_slave(w, p[0], p[1], p[2], p[3], self._obs[i, 2:])
            self._lengths[i] = hypot(p[0] - p[2], p[1] - p[3])
        return self._obs.copy(), self._infos(mask)

    def step(self, actions):
        fractions = self._actions(actions, self._robots, self._reset_next)
        if self._chain:
            args = (self._world, self._rng_argument(), self._weight, self._starts, fractions, self._positions,
                    self._prev, self._headings, self._steps, self._reset_next, self._obs, self._robot_rewards,
                    self._rewards, self._terminated, self._truncated, self._flags, self._faults)
            if self._kernels is None:
                step_chains(*args)
            else:
                if "chain" not in self._entries:
                    from rvq.compiled.rules import compiled  # imports numba, which only this engine needs

                    self._entries["chain"] = compiled(step_chains)
                self._entries["chain"](*args)
        else:
            args = (self._world, self._rng_argument(), self._weight, fractions, self._positions, self._steps,
                    self._reset_next, self._obs, self._rewards, self._terminated, self._truncated, self._flags,
                    self._lengths)
            if self._kernels is None:
                step_teams(*args)
            else:
                # without numba's dispatch (rvq.compiled.envs.entry): typing the world's fields at every
                # step is the cost avoided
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
        team = self._positions.reshape(self.num_envs, self._robots, 2)
        if self._chain:  # the PettingZoo env's lengths, math.hypot of each link
            links = [np.array([hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(t[:-1], t[1:])]) for t in team.tolist()]
            lengths = np.array(links).reshape(self.num_envs, self._robots - 1)
        infos: dict[str, Any] = {}
        for k, agent in enumerate(self._agents):
            x, y = team[:, k, 0], team[:, k, 1]
            if self._chain:
                violation, length = _CHAIN_VIOLATIONS[self._flags[:, k]], lengths[:, max(k, 1) - 1].copy()
                undone = _CHAIN_UNDONE[self._flags[:, k]]
            else:
                violation, length = _VIOLATIONS[agent][self._flags], self._lengths.copy()
                undone = _UNDONE[agent][self._flags]
            values = {"violation": violation, "undone_by_bar": undone, "position": positions(x, y), "bar_length": length,
                      "past_wall": x > finish}
            infos[agent], infos[f"_{agent}"] = masked(values, mask), mask.copy()
        infos.update(masked({"is_success": self._terminated.copy()}, mask))
        return infos
