"""A user's own environment for the tests of agents built from an env: a point mass with a 4-D
observation (position, velocity) and a 2-D force, registered under an id that the CLI's config can make."""

import gymnasium as gym
import numpy as np

ENV_ID = "rvqtest/PointMass4-v0"
LIMIT = 60


class PointMass4(gym.Env):
    """A puck on [-1, 1]^2 pushed by a 2-D force toward the origin; reward minus the distance.

    Reaching the origin ends an episode unless ``terminates`` is False: then only the time limit does.
    """

    def __init__(self, terminates: bool = True):
        self.terminates = terminates
        self.observation_space = gym.spaces.Box(np.array([-1, -1, -2, -2], np.float32), np.array([1, 1, 2, 2], np.float32))
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.state = np.zeros(4)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = np.concatenate([self.np_random.uniform(-0.9, 0.9, 2), np.zeros(2)])
        return self.state.astype(np.float32), {}

    def step(self, action):
        pos, vel = self.state[:2], self.state[2:]
        vel = np.clip(0.9 * vel + 0.2 * np.asarray(action, dtype=np.float64), -2, 2)
        pos = np.clip(pos + 0.1 * vel, -1, 1)
        self.state = np.concatenate([pos, vel])
        distance = float(np.hypot(*pos))
        return self.state.astype(np.float32), -distance, self.terminates and distance < 0.05, False, {}


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=PointMass4, max_episode_steps=LIMIT)
