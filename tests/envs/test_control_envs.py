"""What every small continuous-control task must do: the Gymnasium checks, seeded resets, bounded observations."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rvq  # noqa: F401  (registers the rvq/ ids)
from rvq.errors import ActionError

# id: (observation dims, action dims, time limit, reward threshold)
TASKS = {
    "rvq/CartPoleContinuous-v0": (4, 1, 500, 475.0),
    "rvq/AcrobotContinuous-v0": (6, 1, 500, -100.0),
    "rvq/PointMass-v0": (4, 2, 200, 1.0),
    "rvq/PlanarReacher-v0": (8, 2, 100, None),
    "rvq/PointMassObstacle-v0": (4, 2, 300, 1.0),
}


@pytest.fixture(params=sorted(TASKS))
def env_id(request) -> str:
    return request.param


def test_passes_gymnasiums_env_checker(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    if env_id == "rvq/CartPoleContinuous-v0":
        # its two velocities are unbounded, as in CartPole-v1; the checker says so and nothing else
        assert len(messages) == 2 and all("infinity" in m for m in messages)
    else:
        assert messages == []


def test_spaces_and_registration(env_id):
    n_obs, n_act, steps, threshold = TASKS[env_id]
    env = gymnasium.make(env_id)
    assert env.observation_space.shape == (n_obs,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (n_act,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    assert env.spec.max_episode_steps == steps and env.spec.reward_threshold == threshold


def test_reset_is_determined_by_the_seed(env_id):
    env = gymnasium.make(env_id)
    first, _ = env.reset(seed=7)
    again, _ = env.reset(seed=7)
    other, _ = env.reset(seed=8)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    # and so is the episode: the same seed and actions give the same trajectory
    actions = np.random.default_rng(0).uniform(-1, 1, size=(30, TASKS[env_id][1])).astype(np.float32)
    trajectories = []
    for _ in range(2):
        env.reset(seed=7)
        trajectories.append([env.step(a)[:3] for a in actions])
    for (o1, r1, t1), (o2, r2, t2) in zip(*trajectories):
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1) == (r2, t2)


def test_observations_stay_in_the_box_under_random_and_extreme_actions(env_id):
    env = gymnasium.make(env_id)
    env.action_space.seed(1)
    n_act = TASKS[env_id][1]
    for episode, policy in enumerate(["random", "full", "bang"]):
        obs, _ = env.reset(seed=episode)
        assert env.observation_space.contains(obs)
        for t in range(env.spec.max_episode_steps):
            if policy == "random":
                action = env.action_space.sample()
            elif policy == "full":
                action = np.full(n_act, 3.0, dtype=np.float32)  # clipped to 1
            else:
                action = np.full(n_act, 1.0 if (t // 10) % 2 else -1.0, dtype=np.float32)
            obs, reward, terminated, truncated, _ = env.step(action)
            assert env.observation_space.contains(obs), (policy, t, obs)
            assert np.isfinite(reward)
            if terminated or truncated:
                break


def test_actions_outside_the_box_are_clipped_and_malformed_ones_refused(env_id):
    n_act = TASKS[env_id][1]
    results = []
    for value in (1.0, 5.0):
        env = gymnasium.make(env_id)
        env.reset(seed=3)
        results.append(env.step(np.full(n_act, value, dtype=np.float32))[0])
    np.testing.assert_array_equal(results[0], results[1])
    env = gymnasium.make(env_id).unwrapped
    env.reset(seed=3)
    with pytest.raises(ActionError, match="finite"):
        env.step(np.full(n_act, np.nan, dtype=np.float32))
    with pytest.raises(ActionError, match="shape"):
        env.step(np.zeros(n_act + 1, dtype=np.float32))


def test_rgb_array_frames_change_as_the_state_does(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    for _ in range(10):
        env.step(np.ones(TASKS[env_id][1], dtype=np.float32))
    assert not np.array_equal(first, env.render())
