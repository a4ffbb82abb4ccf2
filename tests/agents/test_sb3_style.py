"""SB3-style ``predict`` / ``learn`` (rvq.agents.sb3_style) without Stable-Baselines3.

``sb3_like_evaluate`` below calls ``predict`` the way SB3 2.x's ``evaluate_policy`` does: on a
VecEnv's batched observations (a plain env becomes a one-env DummyVecEnv), with
``state=states, episode_start=episode_starts, deterministic=...``, feeding the returned states
back and the VecEnv's ``dones`` in as the next ``episode_start``. tests/baselines runs SB3's own.
"""

import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

from rvq.agents import make_agent
from rvq.envs.navigation import NavigationEnv
from rvq.errors import ConfigError
from rvq.runs.episodes import run_episode

CAP = 60


def agent_pair(kind="rvq", seed=3):
    """Two agents built alike: what one does through predict/learn, the other does through the core."""
    env = NavigationEnv()
    return [make_agent(kind, env.observation_space, env.action_space, seed=seed, engine="reference") for _ in range(2)]


class OneEnvVec:
    """SB3's DummyVecEnv of one env, as far as evaluate_policy sees it: batched, auto-resetting, 4-tuples."""

    num_envs = 1

    def __init__(self, env, seed):
        self.env, self.seed = env, seed

    def reset(self):
        obs, _ = self.env.reset(seed=self.seed)
        return obs[None, :]

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions[0])
        done = terminated or truncated
        if done:
            info = dict(info, terminal_observation=obs)
            obs, _ = self.env.reset()
        return obs[None, :], np.array([reward]), np.array([done]), [info]


def sb3_like_evaluate(model, env, n_eval_episodes, deterministic=True):
    """evaluate_policy's loop (SB3 2.x) for one env: the per-episode returns and lengths."""
    n_envs = env.num_envs
    returns, lengths = [], []
    current_reward, current_length = np.zeros(n_envs), np.zeros(n_envs, dtype=int)
    observations = env.reset()
    states = None
    episode_starts = np.ones((n_envs,), dtype=bool)
    while len(returns) < n_eval_episodes:
        actions, states = model.predict(observations, state=states, episode_start=episode_starts,
                                        deterministic=deterministic)
        observations, rewards, dones, _ = env.step(actions)
        current_reward += rewards
        current_length += 1
        for i in range(n_envs):
            episode_starts[i] = dones[i]
            if dones[i]:
                returns.append(float(current_reward[i]))
                lengths.append(int(current_length[i]))
                current_reward[i], current_length[i] = 0, 0
    return returns, lengths


def trained(agent, episodes=15, seed=1):
    env = NavigationEnv()
    env.reset(seed=seed)
    for _ in range(episodes):
        run_episode(env, agent, mode="learn", max_steps=CAP)
    return agent


def test_predict_deterministic_is_greedy_and_stochastic_is_act():
    mine, twin = agent_pair()
    obs = NavigationEnv().reset(seed=0)[0]
    action, state = mine.predict(obs, deterministic=True)
    assert state is None and action.shape == (1,) and action.dtype == np.float32
    np.testing.assert_array_equal(action, np.float32(twin.greedy(obs)))
    # SB3's default is the stochastic policy: the same draws as act
    for _ in range(5):
        np.testing.assert_array_equal(mine.predict(obs)[0], np.float32(twin.act(obs)))


def test_predict_on_a_batch_acts_row_by_row_each_after_a_reset():
    mine, twin = trained(agent_pair()[0]), trained(agent_pair()[1])
    env = NavigationEnv()
    batch = np.stack([env.reset(seed=s)[0] for s in range(4)])
    actions, _ = mine.predict(batch, episode_start=np.zeros(4, dtype=bool), deterministic=True)
    assert actions.shape == (4, 1)
    for row, action in zip(batch, actions):
        twin.reset()
        np.testing.assert_array_equal(action, np.float32(twin.greedy(row)))


def test_sb3_style_evaluation_matches_rvqs_own_greedy_episodes():
    # episode_start must reach reset(): otherwise the deadlock record of one episode leaks
    # into the next and the returns part from run_episode's (which resets every episode)
    mine, twin = trained(agent_pair()[0]), trained(agent_pair()[1])
    returns, lengths = sb3_like_evaluate(mine, OneEnvVec(TimeLimit(NavigationEnv(), CAP), seed=7), 4)
    env = NavigationEnv()
    expected = [run_episode(env, twin, mode="greedy", max_steps=CAP, seed=7 if i == 0 else None) for i in range(4)]
    assert lengths == [e.steps for e in expected]
    np.testing.assert_allclose(returns, [e.episode_return for e in expected], rtol=1e-12)


def test_sb3_style_evaluation_resets_the_agent_at_each_episode_start_only():
    agent = trained(agent_pair()[0])
    resets = []
    core_reset = agent.reset
    agent.reset = lambda: (resets.append(agent.num_steps_seen), core_reset())
    agent.num_steps_seen = 0
    core_greedy = agent.greedy

    def counting_greedy(obs):
        agent.num_steps_seen += 1
        return core_greedy(obs)

    agent.greedy = counting_greedy
    _, lengths = sb3_like_evaluate(agent, OneEnvVec(TimeLimit(NavigationEnv(), CAP), seed=7), 3)
    # before the first step of each episode, never inside one
    assert resets == [0, lengths[0], lengths[0] + lengths[1]]


def test_predict_refuses_a_wrong_shape_naming_the_expected_one():
    agent = agent_pair()[0]
    for bad in ([0.1, 0.2, 0.3], np.zeros((2, 2, 2)), "left", np.zeros((0, 2))):
        with pytest.raises(ConfigError, match=r"predict takes one observation of 2 numbers"):
            agent.predict(bad)


def test_learn_is_reset_act_step_update_and_returns_the_agent():
    mine, twin = agent_pair()
    steps = []
    out = mine.learn(TimeLimit(NavigationEnv(), CAP), 150, callback=steps.append, seed=5)
    assert out is mine and mine.num_timesteps == 150
    assert [s["timestep"] for s in steps] == list(range(1, 151))
    env = TimeLimit(NavigationEnv(), CAP)
    obs, _ = env.reset(seed=5)
    twin.reset()
    ends = 0
    for t in range(150):
        action = twin.act(obs)
        nxt, reward, terminated, truncated, _ = env.step(action)
        twin.update(obs, action, reward, nxt, terminated, truncated)
        assert steps[t]["reward"] == reward and steps[t]["terminated"] == terminated
        ends += terminated or truncated
        assert steps[t]["episode"] == ends
        obs = env.reset()[0] if terminated or truncated else nxt
        if terminated or truncated:
            twin.reset()
    assert ends >= 2  # the loop did cross episode boundaries
    for name, table in mine.arrays().items():
        np.testing.assert_array_equal(table, twin.arrays()[name], err_msg=name)


def test_learn_stops_when_the_callback_returns_false_and_counts_on_across_calls():
    agent = agent_pair()[0]
    seen = []

    def stop_at_ten(step):
        seen.append(step["timestep"])
        return step["timestep"] < 10 and None  # None continues, False stops

    agent.learn(TimeLimit(NavigationEnv(), CAP), 100, callback=stop_at_ten)
    assert seen == list(range(1, 11)) and agent.num_timesteps == 10
    last = []
    agent.learn(TimeLimit(NavigationEnv(), CAP), 5, callback=lambda s: last.append(s["num_timesteps"]))
    assert last == [11, 12, 13, 14, 15]


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_learn_refuses_a_bad_budget(bad):
    with pytest.raises(ConfigError, match="total_timesteps must be a positive integer"):
        agent_pair()[0].learn(NavigationEnv(), bad)
