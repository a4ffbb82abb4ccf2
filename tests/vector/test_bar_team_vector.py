"""The native vector bar env for teams of N robots against Gymnasium's SyncVectorEnv, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import rvq  # noqa: F401  (registers the environments)
from rvq import fast
from rvq.errors import ConfigError
from rvq.vector import BarJointVectorEnv

BAR = "rvq/BarCarryJoint-v0"
NEEDS_NUMBA = pytest.mark.skipif(not fast.available(), reason="needs numba")


def _same(a, b) -> bool:
    return data_equivalence(a, b, exact=True)


@pytest.mark.parametrize("engine, n, kwargs, steps", [
    ("reference", 3, {"heading_noise": 0.2, "start_noise": 10.0, "max_cycles": 40}, 200),
    ("reference", 4, {"slave_observation": "relative", "slave_reward_weight": 0.5, "max_cycles": 25}, 120),
    ("reference", 6, {"bar_scale": 1.2, "chain_stagger": 30.0, "start_noise": 5.0, "max_cycles": 30}, 120),
    pytest.param("fast", 4, {"heading_noise": 0.2, "start_noise": 10.0, "max_cycles": 40}, 200, marks=NEEDS_NUMBA),
])
def test_native_equals_sync_bit_for_bit(engine, n, kwargs, steps):
    m = 4
    sync = gym.make_vec(BAR, num_envs=m, vectorization_mode="sync", n_robots=n, **kwargs)
    native = gym.make_vec(BAR, num_envs=m, vectorization_mode="vector_entry_point", engine=engine, n_robots=n, **kwargs)
    assert native.unwrapped.engine == engine
    assert native.single_action_space.shape == (n,) and native.single_observation_space == sync.single_observation_space
    assert _same(sync.reset(seed=3), native.reset(seed=3))
    rng = np.random.default_rng(n)
    ends = violations = 0
    for t in range(steps):
        actions = rng.uniform(-1.2, 1.2, size=sync.action_space.shape).astype(np.float32)
        expected, got = sync.step(actions), native.step(actions)
        for name, a, b in zip(("obs", "rewards", "terminations", "truncations", "infos"), expected, got):
            assert _same(a, b), (t, name)
        ends += int(expected[2].sum() + expected[3].sum())
        violations += sum(v is not None for v in expected[4][f"robot_{n - 1}"]["violation"])
        if t == steps // 2:
            assert _same(sync.reset(seed=[9 + i for i in range(m)]), native.reset(seed=[9 + i for i in range(m)]))
    assert ends >= m and violations > 0  # the autoresets and the undo rule were exercised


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
