"""The point mass and its walled variant: friction, walls, the wall in the middle, the goal, the start."""

from __future__ import annotations

import numpy as np
import pytest

from rvq.envs.point_mass import PointMassEnv
from rvq.envs.point_mass_obstacle import PointMassObstacleEnv
from rvq.errors import ConfigError

ZERO = np.zeros(2, dtype=np.float32)


def _at(env, x, y, vx=0.0, vy=0.0):
    env.reset(seed=0)
    env.state = np.array([x, y, vx, vy])
    return env


def test_without_force_friction_slows_the_mass_by_a_fixed_factor():
    env = _at(PointMassEnv(), 0.0, 0.0, 0.8, -0.4)
    obs, reward, terminated, _, _ = env.step(ZERO)
    # v <- v (1 - dt damping) = v * 0.975, then x <- x + dt v
    np.testing.assert_allclose(env.state, [0.05 * 0.78, -0.05 * 0.39, 0.78, -0.39], rtol=1e-12)
    assert reward == 0.0 and not terminated


def test_a_force_accelerates_up_to_the_speed_limit():
    env = _at(PointMassEnv(), -0.9, 0.0)
    speeds = []
    for _ in range(80):
        env.step(np.array([1.0, 0.0], dtype=np.float32))
        speeds.append(env.state[2])
    assert speeds[0] == pytest.approx(0.05)  # dt * f from rest
    assert speeds[1] == pytest.approx(0.05 + 0.05 * (1 - 0.5 * 0.05))
    assert max(speeds) == 1.0  # the terminal speed f / damping = 2 is cut at 1


def test_a_wall_stops_the_mass_and_its_velocity_across_it():
    env = _at(PointMassEnv(), 0.99, 0.0, 1.0, 0.5)
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    x, y, vx, vy = env.state
    assert x == 1.0 and vx == 0.0  # would have been 0.99 + 0.05 * 1.0
    assert vy == pytest.approx(0.5 * 0.975) and y == pytest.approx(0.05 * vy)


def test_reaching_the_goal_pays_the_goal_reward_and_ends_the_episode():
    env = _at(PointMassEnv(), 0.6 - 0.16, 0.6, 1.0, 0.0)  # 0.16 from the centre, radius 0.15
    obs, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and reward == 1.0 and info["is_success"]
    assert info["distance"] == pytest.approx(0.16 - 0.05, abs=1e-12)


def test_starts_at_rest_in_the_starting_square():
    env = PointMassEnv()
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        assert np.all(np.abs(obs[:2] - (-0.7)) <= 0.1) and np.all(obs[2:] == 0.0) and not info["is_success"]


def test_the_wall_in_the_middle_blocks_the_straight_way_up():
    env = _at(PointMassObstacleEnv(), -0.6, -0.12, 0.0, 0.6)
    env.step(np.array([0.0, 1.0], dtype=np.float32))  # would end at y = -0.12 + 0.05 * 0.635 = -0.088: in the wall
    np.testing.assert_array_equal(env.state, [-0.6, -0.12, 0.0, 0.0])
    env = _at(PointMassObstacleEnv(), 0.7, -0.12, 0.0, 0.6)  # through the gap right of x = 0.4 it passes
    env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert env.state[1] == pytest.approx(-0.12 + 0.05 * (0.6 + 0.05 * (1 - 0.5 * 0.6))) and env.state[3] > 0


def test_pushing_straight_at_the_goal_never_reaches_it_past_the_wall():
    env = PointMassObstacleEnv()
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        assert not terminated
    assert env.state[1] < -0.1 and not info["is_success"]


@pytest.mark.parametrize("kwargs", [{"goal": (2.0, 0.0)}, {"start": (0.95, 0.0)}, {"goal_radius": 0.0},
                                    {"start": "x"}])
def test_bad_arguments_are_config_errors(kwargs):
    with pytest.raises(ConfigError):
        PointMassEnv(**kwargs)


def test_a_start_inside_the_wall_is_refused():
    with pytest.raises(ConfigError, match="obstacle"):
        PointMassObstacleEnv(start=(0.0, 0.0))
