"""The environments' rules and their public worlds, in plain Python (the compiled side: tests/compiled/test_env_rules.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.bar_layouts import check_team_start, team_may_start
from rvq.envs.navigation import NavigationEnv, World, in_goal, step_robot
from rvq.errors import ConfigError


def test_team_may_start_agrees_with_the_validator():
    env = BarCarryEnv()
    world = env.world().plain()
    rng = np.random.default_rng(0)
    allowed = 0
    for _ in range(4000):
        mx, my = float(rng.uniform(-20.0, 920.0)), float(rng.uniform(-20.0, 520.0))
        angle, length = rng.uniform(-math.pi, math.pi), rng.uniform(150.0, 330.0)
        sx, sy = float(mx + length * math.cos(angle)), float(my + length * math.sin(angle))
        try:
            check_team_start(env.layout, (mx, my), (sx, sy), env.bar_min, env.bar_max)
            valid = True
        except ConfigError:
            valid = False
        assert team_may_start(world.field, world.obstacles, mx, my, sx, sy, env.bar_min, env.bar_max) == valid
        allowed += valid
    assert 100 < allowed < 3900


@pytest.mark.parametrize("make", [lambda: NavigationEnv(layout="cluttered"), lambda: BarCarryEnv()])
def test_world_is_a_copy_in_arrays_and_plain_gives_tuples(make):
    env = make()
    world = env.world()
    assert isinstance(world.obstacles, np.ndarray) and world.obstacles.dtype == np.float64
    assert world.obstacles.shape[1] == 4 and world.obstacles.flags.c_contiguous
    world.obstacles[:] = 0.0  # the caller's copy
    assert env.world().obstacles.any()
    plain = env.world().plain()
    assert all(type(v) is float for row in plain.obstacles for v in row)
    assert plain.obstacles == tuple(map(tuple, env.world().obstacles.tolist()))


def test_the_env_steps_by_its_rule():
    env = NavigationEnv(heading_noise=0.2)
    env.reset(seed=3)
    world = env.world().plain()
    assert isinstance(world, World)
    twin = np.random.default_rng(0)
    env.np_random = np.random.default_rng(0)
    x, y = env.position
    for action in np.random.default_rng(1).uniform(-1.5, 1.5, size=200):
        _, reward, terminated, _, info = env.step(np.array([action], dtype=np.float32))
        x, y, r, t, bumped, _ = step_robot(world, twin, x, y, float(np.float32(action)))
        assert (x, y, r, t, bumped) == (*info["position"], reward, terminated, info["bumped"])
        assert info["is_success"] == in_goal(world, x, y)
        if terminated:
            break
