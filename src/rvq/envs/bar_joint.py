"""The bar-carrying task as one Gymnasium agent steering every robot (centralised baselines).

Gymnasium id ``rvq/BarCarryJoint-v0``. The action is ``[master, slave]`` (each the
heading command of :class:`rvq.envs.bar_carry.BarCarryEnv`), the observation the two
agents' observations concatenated (master first: 2 + 5 values, or 2 + 4 with
``slave_observation="relative"``) and the reward ``master + slave_reward_weight * slave``.
With ``n_robots = N``, the action is the N robots' in chain order, the observation their
N observations concatenated (2 + 5 (N - 1) values) and the reward the master's plus
``slave_reward_weight`` times the mean of the other robots' (the slave's alone for N = 2).
``info`` holds each agent's info under its name and ``is_success`` (the episode ended in
the goal), which Stable-Baselines3 logs as a success rate. Truncation at ``max_cycles``
comes from the wrapped environment, so the registration needs no ``max_episode_steps``.

:func:`step_teams` is the rule the native vector environment (rvq.vector.bar) steps
``n`` of these with, in plain Python or compiled (rvq.compiled.rules); with more robots it steps
them with :func:`rvq.envs.bar_chain.step_chains`, in plain Python.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from rvq.config import check_finite
from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.bar_chain import step_chains  # noqa: F401  (imported here so that rvq.compiled.rules reaches its rules)
from rvq.envs.bar_rules import MASTER, bar_step, observe_master, observe_slave, team_start
from rvq.errors import ActionError
from rvq.rule import rule
from rvq.units.numerics import generator_at, hypot


class BarCarryJointEnv(gymnasium.Env):
    """Every robot of the bar task driven by one policy; keyword arguments as in :class:`BarCarryEnv`."""

    metadata = {"render_modes": BarCarryEnv.metadata["render_modes"], "render_fps": BarCarryEnv.metadata["render_fps"]}

    def __init__(self, render_mode: str | None = None, slave_reward_weight: float = 1.0, **kwargs: Any) -> None:
        check_finite("slave_reward_weight", slave_reward_weight)
        self.slave_reward_weight = float(slave_reward_weight)
        self.team = BarCarryEnv(render_mode=render_mode, **kwargs)
        self.render_mode = render_mode
        self.robots = tuple(self.team.possible_agents)
        width = sum(self.team.observation_space(a).shape[0] for a in self.robots)
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, (width,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (len(self.robots),), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observations, infos = self.team.reset(seed=seed, options=options)
        # One generator for both views, so seeding either one seeds the episode.
        self._np_random, self._np_random_seed = self.team.np_random, self.team.np_random_seed
        return self._joint(observations), self._joint_info(infos, success=False)

    def step(self, action: Any):
        try:
            values = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):  # a string, a dict, a ragged list: not two numbers
            raise ActionError(f"joint action must be {len(self.robots)} numbers, one heading a robot (master first), "
                              f"got {action!r}") from None
        if values.shape != (len(self.robots),):
            raise ActionError(f"joint action must have shape ({len(self.robots)},), one heading a robot (master first), "
                              f"got shape {values.shape}")
        observations, rewards, terminations, truncations, infos = self.team.step(dict(zip(self.robots, values.tolist())))
        total = 0.0
        for agent in self.robots[1:]:  # step_chains' sum, in its order
            total += rewards[agent]
        reward = rewards[MASTER] + self.slave_reward_weight * (total / (len(self.robots) - 1))
        terminated = terminations[MASTER]
        return self._joint(observations), reward, terminated, truncations[MASTER], self._joint_info(infos, success=terminated)

    def _joint(self, observations: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([observations[a] for a in self.robots])

    @staticmethod
    def _joint_info(infos: dict[str, dict], success: bool) -> dict[str, Any]:
        return {**infos, "is_success": success}

    def render(self) -> np.ndarray | None:
        return self.team.render()

    def close(self) -> None:
        self.team.close()


@rule
def step_teams(world, generators, slave_reward_weight, fractions, positions, steps, reset_next, obs, rewards,
               terminated, truncated, flags, lengths) -> None:
    """One step of ``n`` joint bar environments, autoreset as Gymnasium 1.x's vector envs do.

    Team ``i`` (``positions[i]`` = master x, y, slave x, y, after ``steps[i]`` steps) takes
    :func:`rvq.envs.bar_rules.bar_step` on ``fractions[i]`` = (master, slave), drawing from
    ``generator_at(generators, i)``; a team whose episode ended on its previous step
    (``reset_next[i]``) instead starts anew (:func:`rvq.envs.bar_rules.team_start`) with
    reward 0 (the next-step autoreset mode). Writes each team's joint observation, reward
    (master's plus ``slave_reward_weight`` times the slave's), terminated, truncated,
    violation flags and bar length, and whether it resets next.
    """
    for i in range(positions.shape[0]):
        p = positions[i]
        rng = generator_at(generators, i)
        if reset_next[i]:
            p[0], p[1], p[2], p[3] = team_start(world, rng, world.master_start_x, world.master_start_y,
                                                world.slave_start_x, world.slave_start_y)
            steps[i], flags[i] = 0, 0
            rewards[i], terminated[i], truncated[i] = 0.0, False, False
        else:
            mx, my, sx, sy, f, master_reward, slave_reward, ended, cut = bar_step(
                world, rng, p[0], p[1], p[2], p[3], steps[i], fractions[i, 0], fractions[i, 1])
            p[0], p[1], p[2], p[3] = mx, my, sx, sy
            steps[i], flags[i] = steps[i] + 1, f
            rewards[i] = master_reward + slave_reward_weight * slave_reward
            terminated[i], truncated[i] = ended, cut
        o = obs[i]
        observe_master(world, p[0], p[1], o)
        observe_slave(world, p[0], p[1], p[2], p[3], o[2:])
        lengths[i] = hypot(p[0] - p[2], p[1] - p[3])
        reset_next[i] = terminated[i] or truncated[i]
