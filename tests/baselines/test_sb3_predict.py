"""Stable-Baselines3's own ``evaluate_policy`` on an rvq agent (rvq.agents.sb3_style).

Only ``make test-baselines`` runs this (marker ``baselines``); the default suite checks the
same calling convention with a local copy of the loop (tests/agents/test_sb3_style.py).
"""

import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

from rvq.agents import make_agent
from rvq.envs.navigation import NavigationEnv
from rvq.runs.episodes import run_episode

pytestmark = pytest.mark.baselines

CAP = 60


def test_evaluate_policy_takes_an_rvq_agent_unchanged():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    monitor = pytest.importorskip("stable_baselines3.common.monitor")
    agents = []
    for _ in range(2):
        env = NavigationEnv()
        agent = make_agent("rvq", env.observation_space, env.action_space, seed=3, engine="reference")
        agent.learn(TimeLimit(NavigationEnv(), CAP), 600, seed=1)
        agents.append(agent)
    eval_env = monitor.Monitor(TimeLimit(NavigationEnv(), CAP))
    eval_env.reset(seed=7)  # seeded once; SB3's DummyVecEnv resets it again without a seed
    returns, lengths = evaluation.evaluate_policy(agents[0], eval_env, n_eval_episodes=3, deterministic=True,
                                                  return_episode_rewards=True)
    env = NavigationEnv()
    env.reset(seed=7)
    expected = [run_episode(env, agents[1], mode="greedy", max_steps=CAP) for _ in range(3)]
    assert list(lengths) == [e.steps for e in expected]
    np.testing.assert_allclose(returns, [e.episode_return for e in expected], rtol=1e-5)


def test_evaluate_policy_on_an_agent_built_from_its_env_and_trained_by_learn():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    monitor = pytest.importorskip("stable_baselines3.common.monitor")
    import gymnasium as gym

    from rvq.agents.callbacks import evaluate
    from tests.agents.point_mass4 import ENV_ID

    agents = []
    for _ in range(2):
        agent = make_agent("rvq", gym.make(ENV_ID), seed=3, engine="reference")
        agent.learn(300)
        agents.append(agent)
    eval_env = monitor.Monitor(gym.make(ENV_ID))
    eval_env.reset(seed=7)
    returns, lengths = evaluation.evaluate_policy(agents[0], eval_env, n_eval_episodes=3, deterministic=True,
                                                  return_episode_rewards=True)
    env = gym.make(ENV_ID)
    env.reset(seed=7)
    expected_returns, expected_lengths = evaluate(agents[1], env, 3)
    assert list(lengths) == expected_lengths
    np.testing.assert_allclose(returns, expected_returns, rtol=1e-5)
