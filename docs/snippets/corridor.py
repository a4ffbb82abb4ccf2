"""A cart on a rail, pushed from near the left end to a goal near the right end."""

import gymnasium as gym
import numpy as np


class Corridor(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, goal: float = 0.8):
        self.goal = goal
        # the cart's position, and a push to the left or right
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)  # seeds self.np_random, the env's one source of chance
        self.x = float(self.np_random.uniform(-0.9, -0.5))
        return np.array([self.x]), {}

    def step(self, action):
        self.x = float(np.clip(self.x + 0.1 * float(action[0]), -1.0, 1.0))
        arrived = abs(self.x - self.goal) < 0.05
        reward = -abs(self.x - self.goal)  # each step costs its distance to the goal
        return np.array([self.x]), reward, arrived, False, {"is_success": arrived}


# gym.make("Corridor-v0") and `rvq train gym:corridor:Corridor-v0` find it by this id
gym.register("Corridor-v0", entry_point=Corridor, max_episode_steps=100)
