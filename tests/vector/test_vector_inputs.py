"""What the native vector environments refuse, the same on both engines, and how they copy."""

from __future__ import annotations

import copy
import pickle
from types import MappingProxyType

import numpy as np
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq import compiled
from rvq.errors import ConfigError
from rvq.vector import BarJointVectorEnv, NavigationVectorEnv

ENGINES = ["reference", pytest.param("fast", marks=pytest.mark.skipif(not compiled.available(), reason="needs numba"))]
KINDS = [(NavigationVectorEnv, 1), (BarJointVectorEnv, 2)]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("cls,width", KINDS)
def test_stepping_before_reset_or_after_close_is_refused(engine, cls, width):
    envs = cls(num_envs=3, engine=engine, heading_noise=0.1)
    actions = np.zeros((3, width), np.float32)
    with pytest.raises(ConfigError, match="reset the vector environment"):
        envs.step(actions)
    envs.reset(seed=0, options={"reset_mask": np.array([True, False, True])})  # one never reset yet
    with pytest.raises(ConfigError, match="reset the vector environment"):
        envs.step(actions)
    envs.reset(seed=0)
    envs.step(actions)
    envs.close()
    with pytest.raises(ConfigError, match="reset the vector environment"):
        envs.step(actions)
    envs.reset(seed=1)
    envs.close()  # closed again after a reset: Gymnasium's close skips an env it closed before
    with pytest.raises(ConfigError, match="reset the vector environment"):
        envs.step(actions)
    with pytest.raises(ConfigError, match="reset options must be a dict"):
        envs.reset(seed=0, options=5)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("cls,width", KINDS)
def test_bad_seeds_and_arguments_are_one_line_errors(engine, cls, width):
    envs = cls(num_envs=2, engine=engine)
    for seed in (1.5, True, -1, "7", [0, -3], [0]):
        with pytest.raises(ConfigError, match="seed must be a non-negative int"):
            envs.reset(seed=seed)
    envs.reset(seed=[3, None])
    with pytest.raises(ConfigError, match="infos must be True or False"):
        cls(num_envs=2, engine=engine, infos="no")


@pytest.mark.parametrize("engine", ENGINES)
def test_max_episode_steps_must_be_a_positive_integer(engine):
    for limit in (0, -1, 1.7, 2 ** 70, float("inf"), True):
        with pytest.raises(ConfigError, match="max_episode_steps must be a positive integer"):
            NavigationVectorEnv(num_envs=2, max_episode_steps=limit, engine=engine)
    envs = NavigationVectorEnv(num_envs=2, max_episode_steps=2, engine=engine)
    envs.reset(seed=0)
    envs.step(np.zeros((2, 1)))
    assert envs.step(np.zeros((2, 1)))[3].all()


@pytest.mark.parametrize("engine", ENGINES)
def test_the_bar_refuses_reset_options_it_does_not_know(engine):
    envs = BarJointVectorEnv(num_envs=2, engine=engine)
    for options, match in (({"master_strat": (100.0, 250.0)}, "unknown reset option 'master_strat'"),
                           ({"start": (100.0, 250.0)}, "unknown reset option 'start'"),
                           ([1], "reset options must be a dict"),
                           (MappingProxyType({"start": (1.0, 2.0)}), "unknown reset option 'start'")):
        with pytest.raises(ConfigError, match=match):
            envs.reset(seed=0, options=options)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("cls,width", KINDS)
def test_a_pickled_or_copied_vector_env_steps_on_as_the_original(engine, cls, width):
    envs = cls(num_envs=3, engine=engine, heading_noise=0.2)
    envs.reset(seed=4)
    draw = np.random.default_rng(0)
    for _ in range(5):
        envs.step(draw.uniform(-1, 1, (3, width)))
    copies = [pickle.loads(pickle.dumps(envs)), copy.deepcopy(envs)]
    actions = draw.uniform(-1, 1, (20, 3, width))
    outs = [[e.step(a)[:4] for a in actions] for e in (envs, *copies)]
    for other in outs[1:]:
        for a, b in zip(outs[0], other):
            for x, y in zip(a, b):
                np.testing.assert_array_equal(x, y)
    assert copies[0].engine == engine
