"""rvq.units.single's agent steps: what they keep between an update and the next act."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq.agents import RVQConfig, make_agent
from rvq.units.single import HOME, NEXT_ENCODED, NEXT_HOME


@pytest.mark.parametrize("tilings", [1, 3])
def test_an_act_on_the_last_next_observation_reuses_its_encoding_and_gets_the_same_one(tilings):
    env = gym.make("rvq/Navigation-v0", heading_noise=0.05)
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(commands=8, tilings=tilings),
                       seed=0, engine="reference")
    pend = agent._pend
    obs, _ = env.reset(seed=1)
    reused = 0
    for _ in range(300):
        reused += int(pend.memory[NEXT_ENCODED] == 1 and np.array_equal(pend.next_obs, obs))
        action = agent.act(obs)
        home, indices, weights = agent.fcmac.encode(obs)
        # what the act took is the observation's own encoding, copied or computed
        assert pend.memory[HOME] == home
        np.testing.assert_array_equal(pend.indices, indices)
        np.testing.assert_array_equal(pend.weights, weights)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.update(obs, action, reward, next_obs, terminated, truncated)
        assert pend.memory[NEXT_ENCODED] == 1 and pend.memory[NEXT_HOME] == agent.fcmac.encode(next_obs)[0]
        np.testing.assert_array_equal(pend.next_obs, next_obs)
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
            agent.reset()
    assert reused > 250  # the loop's every act but the episodes' first reused the update's encoding
