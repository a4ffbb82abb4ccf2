"""The native vector environments (rvq.vector) against Gymnasium's SyncVectorEnv of the same envs.

The main check: random actions through several autoresets, noise on, must give the same
observations, rewards, terminations, truncations and infos, bit for bit, on both engines.
Gymnasium ships no checker for vector environments, so the API contract is tested here.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space
from gymnasium.vector.vector_env import AutoresetMode

import rvq  # noqa: F401  (registers the environments)
from rvq import compiled
from rvq.errors import ActionError, ConfigError
from rvq.vector import BarJointVectorEnv, NavigationVectorEnv

NEAR_GOAL = str(Path(__file__).parents[1] / "compiled" / "near_goal.toml")
ENGINES = ["reference", pytest.param("fast", marks=pytest.mark.skipif(not compiled.available(), reason="needs numba"))]
NAV, BAR = "rvq/Navigation-v0", "rvq/BarCarryJoint-v0"

CASES = [
    (NAV, {"layout": "cluttered", "heading_noise": 0.3, "distance_noise": 0.2, "max_episode_steps": 120}, 8, 600),
    (NAV, {"layout": NEAR_GOAL, "heading_noise": 0.2, "bump_terminates": True, "observation": "polar",
           "max_episode_steps": 40}, 8, 300),
    (BAR, {"heading_noise": 0.2, "start_noise": 10.0, "max_cycles": 60}, 6, 300),
    (BAR, {"slave_observation": "relative", "slave_reward_weight": 0.5, "bar_scale": 1.5, "max_cycles": 25}, 5, 200),
    # teams of more robots: a chain of bars (rvq.envs.bar_chain)
    (BAR, {"n_robots": 3, "heading_noise": 0.2, "start_noise": 10.0, "max_cycles": 40}, 4, 200),
    (BAR, {"n_robots": 6, "slave_observation": "relative", "slave_reward_weight": 0.5, "bar_scale": 1.2,
           "chain_stagger": 30.0, "start_noise": 5.0, "follower_reward": "close", "max_cycles": 30}, 4, 150),
    (BAR, {"n_robots": 4, "follower_reward": "aligned", "start_noise": 5.0, "max_cycles": 30}, 3, 120),
]


def _same(a, b) -> bool:
    return data_equivalence(a, b, exact=True)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("env_id, kwargs, n, steps", CASES)
def test_native_equals_sync_bit_for_bit(engine, env_id, kwargs, n, steps):
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", engine=engine, **kwargs)
    assert native.unwrapped.engine == engine
    assert _same(sync.reset(seed=11), native.reset(seed=11))
    rng = np.random.default_rng(3)
    ends = 0
    for t in range(steps):
        actions = rng.uniform(-1.2, 1.2, size=sync.action_space.shape).astype(np.float32)
        expected, got = sync.step(actions), native.step(actions)
        for name, a, b in zip(("obs", "rewards", "terminations", "truncations", "infos"), expected, got):
            assert _same(a, b), (t, name)
        ends += int(expected[2].sum() + expected[3].sum())
        if t == steps // 2:  # a reseed midway, as a training loop might
            assert _same(sync.reset(seed=[5 + i for i in range(n)]), native.reset(seed=[5 + i for i in range(n)]))
    assert ends >= n  # the autoresets were exercised
    sync.close()
    native.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_reset_options_and_mask_match_sync(engine):
    sync = gym.make_vec(NAV, num_envs=3, vectorization_mode="sync", heading_noise=0.1)
    native = NavigationVectorEnv(num_envs=3, max_episode_steps=500, engine=engine, heading_noise=0.1)
    options = {"start": (300.0, 100.0)}
    assert _same(sync.reset(seed=1, options=options), native.reset(seed=1, options=options))
    actions = np.full((3, 1), 0.25, dtype=np.float32)
    assert _same(sync.step(actions), native.step(actions))
    mask = np.array([False, True, False])
    assert _same(sync.reset(options={"reset_mask": mask.copy()}), native.reset(options={"reset_mask": mask.copy()}))
    assert _same(sync.step(actions), native.step(actions))
    team_sync = gym.make_vec(BAR, num_envs=2, vectorization_mode="sync", start_noise=5.0)
    team = BarJointVectorEnv(num_envs=2, engine=engine, start_noise=5.0)
    options = {"master_start": (150.0, 380.0)}
    assert _same(team_sync.reset(seed=4, options=options), team.reset(seed=4, options=options))


@pytest.mark.parametrize("env_id, single", [(NAV, {"obs": (2,), "act": (1,)}), (BAR, {"obs": (7,), "act": (2,)})])
def test_api_contract(env_id, single):
    n = 5
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    assert isinstance(env, VectorEnv) and env.num_envs == n
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.single_observation_space == gym.spaces.Box(-1.0, 1.0, single["obs"], np.float32)
    assert env.single_action_space == gym.spaces.Box(-1.0, 1.0, single["act"], np.float32)
    assert env.observation_space == batch_space(env.single_observation_space, n)
    assert env.action_space == batch_space(env.single_action_space, n)
    obs, infos = env.reset(seed=0)
    assert obs.shape == (n, *single["obs"]) and obs.dtype == np.float32 and obs in env.observation_space
    env.action_space.seed(0)
    obs, rewards, terminated, truncated, infos = env.step(env.action_space.sample())
    assert obs.dtype == np.float32 and obs in env.observation_space
    assert rewards.dtype == np.float64 and rewards.shape == (n,)
    assert terminated.dtype == truncated.dtype == np.bool_ and terminated.shape == truncated.shape == (n,)
    assert all(infos[f"_{key}"].all() for key in infos if not key.startswith("_"))
    obs[:] = 9.0  # returned arrays are the caller's
    assert env.step(env.action_space.sample())[0].max() <= 1.0
    # the default vectorisation of an id with a vector entry point is the native one
    assert isinstance(gym.make_vec(env_id, num_envs=2).unwrapped, (NavigationVectorEnv, BarJointVectorEnv))
    env.close()
    assert env.closed
    env.close()  # twice is fine


def test_autoreset_is_next_step():
    env = NavigationVectorEnv(num_envs=2, max_episode_steps=3, engine="reference")
    start, _ = env.reset(seed=0)
    actions = np.zeros((2, 1), dtype=np.float32)
    for _ in range(3):
        obs, rewards, terminated, truncated, infos = env.step(actions)
    assert truncated.all() and not terminated.any() and (infos["steps"] == 3).all()
    obs, rewards, terminated, truncated, infos = env.step(np.full((2, 1), np.nan, dtype=np.float32))
    np.testing.assert_array_equal(obs, start)  # the reset step ignores its actions, NaN included
    assert (rewards == 0.0).all() and not truncated.any() and (infos["steps"] == 0).all()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("cls, width", [(NavigationVectorEnv, 1), (BarJointVectorEnv, 2)])
def test_bad_input_raises_the_projects_errors(cls, width, engine):
    env = cls(num_envs=3, engine=engine)
    env.reset(seed=0)
    with pytest.raises(ActionError, match="shape"):
        env.step(np.zeros((3, width + 1)))
    with pytest.raises(ActionError, match="shape"):
        env.step(np.zeros(3))
    for dtype in (np.float64, np.float32):  # the compiled navigation step checks an agent's float32 batch itself
        bad = np.zeros((3, width), dtype=dtype)
        bad[1, 0] = np.nan
        with pytest.raises(ActionError, match=r"sub-environment 1 must be finite, got \[nan"):
            env.step(bad)
    with pytest.raises(ActionError):
        env.step([["a"] * width] * 3)
    with pytest.raises(ConfigError, match="render_mode"):
        cls(num_envs=2, render_mode="rgb_array")
    with pytest.raises(ConfigError, match="num_envs"):
        cls(num_envs=0)
    with pytest.raises(ConfigError, match="engine"):
        cls(num_envs=2, engine="turbo")
    with pytest.raises(ConfigError, match="seed"):
        env.reset(seed=[1, 2])


def test_without_infos_the_steps_are_the_same():
    with_infos = gym.make_vec("rvq/Navigation-v0", num_envs=3, vectorization_mode="vector_entry_point",
                                    heading_noise=0.2)
    without = gym.make_vec("rvq/Navigation-v0", num_envs=3, vectorization_mode="vector_entry_point",
                                 heading_noise=0.2, infos=False)
    rng = np.random.default_rng(0)
    a, _ = with_infos.reset(seed=1)
    b, info = without.reset(seed=1)
    assert info == {}
    for _ in range(80):
        action = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        *first, infos = with_infos.step(action)
        *second, none = without.step(action)
        assert none == {} and "position" in infos
        for x, y in zip(first, second):
            np.testing.assert_array_equal(x, y)


def test_chain_starts_option_and_auto_engine():
    env = BarJointVectorEnv(num_envs=2, n_robots=3)
    assert env.engine == "reference"  # no cached kernel holds the chain step: compiled only when asked for
    starts = [(220.0, 380.0), (180.0, 150.0), (140.0, 380.0)]
    obs, infos = env.reset(seed=0, options={"starts": starts})
    assert infos["robot_2"]["position"][1] == (140.0, 380.0)
    with pytest.raises(ConfigError, match="unknown reset option 'master_start'"):
        env.reset(options={"master_start": (100.0, 100.0)})
    with pytest.raises(ConfigError, match="3 finite pairs"):
        env.reset(options={"starts": starts[:2]})


@pytest.mark.parametrize("env_id", [NAV, BAR])
@pytest.mark.parametrize("n, why", [(0, "a positive integer"), (2.0, "a positive integer"),
                                    (10**9, r"at most 4,194,304 \(MAX_NUM_ENVS\)")])
def test_a_num_envs_it_cannot_hold_is_refused_before_any_sub_environment_is_made(env_id, n, why):
    with pytest.raises(ConfigError, match=f"num_envs must be {why}"):
        gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", engine="reference")
