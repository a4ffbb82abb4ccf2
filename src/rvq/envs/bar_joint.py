"""The bar-carrying task as one Gymnasium agent steering both robots (centralised baselines).

Gymnasium id ``rvq/BarCarryJoint-v0``. The action is ``[master, slave]`` (each the
heading command of :class:`rvq.envs.bar_carry.BarCarryEnv`), the observation the two
agents' observations concatenated (master first: 2 + 5 values, or 2 + 4 with
``slave_observation="relative"``) and the reward ``master + slave_reward_weight * slave``.
``info`` holds each agent's info under its name and ``is_success`` (the episode ended in
the goal), which Stable-Baselines3 logs as a success rate. Truncation at ``max_cycles``
comes from the wrapped environment, so the registration needs no ``max_episode_steps``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from rvq.config import check_finite
from rvq.envs.bar_carry import AGENTS, MASTER, SLAVE, BarCarryEnv
from rvq.errors import ActionError


class BarCarryJointEnv(gymnasium.Env):
    """Both robots of the bar task driven by one policy; keyword arguments as in :class:`BarCarryEnv`."""

    metadata = {"render_modes": BarCarryEnv.metadata["render_modes"], "render_fps": BarCarryEnv.metadata["render_fps"]}

    def __init__(self, render_mode: str | None = None, slave_reward_weight: float = 1.0, **kwargs: Any) -> None:
        check_finite("slave_reward_weight", slave_reward_weight)
        self.slave_reward_weight = float(slave_reward_weight)
        self.team = BarCarryEnv(render_mode=render_mode, **kwargs)
        self.render_mode = render_mode
        master_dim = self.team.observation_space(MASTER).shape[0]
        slave_dim = self.team.observation_space(SLAVE).shape[0]
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, (master_dim + slave_dim,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (len(AGENTS),), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observations, infos = self.team.reset(seed=seed, options=options)
        # One generator for both views, so seeding either one seeds the episode.
        self._np_random, self._np_random_seed = self.team.np_random, self.team.np_random_seed
        return self._joint(observations), self._joint_info(infos, success=False)

    def step(self, action: Any):
        values = np.asarray(action, dtype=np.float64)
        if values.shape != (len(AGENTS),):
            raise ActionError(f"joint action must have shape (2,) [master, slave], got shape {values.shape}")
        master_action, slave_action = values.tolist()
        observations, rewards, terminations, truncations, infos = self.team.step({MASTER: master_action, SLAVE: slave_action})
        reward = rewards[MASTER] + self.slave_reward_weight * rewards[SLAVE]
        terminated = terminations[MASTER]
        return self._joint(observations), reward, terminated, truncations[MASTER], self._joint_info(infos, success=terminated)

    @staticmethod
    def _joint(observations: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([observations[MASTER], observations[SLAVE]])

    @staticmethod
    def _joint_info(infos: dict[str, dict], success: bool) -> dict[str, Any]:
        return {**infos, "is_success": success}

    def render(self) -> np.ndarray | None:
        return self.team.render()

    def close(self) -> None:
        self.team.close()
