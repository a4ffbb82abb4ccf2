"""The moving goal : its path, its jumps, the polar observation, reaching it."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from rvq.envs.moving_goal import MovingGoalEnv, goal_at, next_goal, path_lengths
from rvq.envs.navigation import NavigationEnv
from rvq.errors import ConfigError

STAY = np.array([1.0], dtype=np.float32)  # west, into the field's edge from a start near it: a bump


def test_goal_at_walks_the_polyline():
    path = ((0.0, 0.0), (30.0, 40.0), (30.0, 100.0))
    lengths = path_lengths(path)
    assert lengths == (0.0, 50.0, 110.0)
    assert goal_at(path, lengths, 0.0) == (0.0, 0.0)
    assert goal_at(path, lengths, 25.0) == pytest.approx((15.0, 20.0))
    assert goal_at(path, lengths, 80.0) == pytest.approx((30.0, 70.0))
    assert goal_at(path, lengths, 110.0) == pytest.approx((30.0, 100.0))


def test_the_path_is_travelled_to_and_fro():
    s, d = 0.0, 1.0
    seen = []
    for _ in range(8):
        s, d = next_goal("path", s, d, 10.0, 4.0, 0.0, None)
        seen.append(s)
    assert seen == pytest.approx([4, 8, 8, 4, 0, 4, 8, 8])  # past an end it folds back: 12 -> 8, -4 -> 4


def test_the_env_moves_the_goal_by_its_speed_after_each_step_and_observes_it_in_polar_form():
    env = MovingGoalEnv(goal_motion="path", goal_speed=5.0)
    obs, info = env.reset(seed=0)
    assert info["goal"] == (835.0, 125.0)
    for k in range(1, 6):
        obs, _, terminated, _, info = env.step(STAY)
        assert info["goal"] == pytest.approx((835.0, 125.0 + 5.0 * k)) and not terminated
        x, y = info["position"]
        gx, gy = info["goal"]
        distance = math.hypot(gx - x, gy - y) / math.hypot(900, 500) * 2 - 1
        bearing = math.atan2(gy - y, gx - x) / math.pi
        np.testing.assert_allclose(obs, [distance, bearing], atol=1e-6)


def test_cartesian_polar_is_the_position_then_the_goal():
    env = MovingGoalEnv(observation="cartesian_polar")
    obs, _ = env.reset(seed=0)
    plain, _ = NavigationEnv().reset(seed=0)
    np.testing.assert_array_equal(obs[:2], plain)
    polar, _ = MovingGoalEnv().reset(seed=0)
    np.testing.assert_array_equal(obs[2:], polar)


def test_jumps_are_seeded_land_on_the_path_and_happen_at_their_rate():
    def goals(seed, p):
        env = MovingGoalEnv(goal_motion="jump", goal_jump_probability=p)
        env.reset(seed=seed)
        return np.array([env.step(STAY)[4]["goal"] for _ in range(400)])

    a = goals(0, 0.1)
    np.testing.assert_array_equal(a, goals(0, 0.1))
    assert not np.array_equal(a, goals(1, 0.1))
    assert np.all(a[:, 0] == 835.0) and a[:, 1].min() >= 125.0 and a[:, 1].max() <= 375.0
    jumps = np.count_nonzero(np.diff(a[:, 1]))
    assert 20 < jumps < 65  # 40 expected
    assert np.ptp(goals(0, 0.0)[:, 1]) == 0.0


def test_reaching_the_goal_where_it_stood_terminates_with_success():
    # the goal (70 x 100) moves along x = 150, west edge at 115: the robot steps east from x = 90
    env = MovingGoalEnv(layout="empty", goal_path=((150.0, 250.0), (150.0, 300.0)), goal_speed=10.0)
    env.reset(seed=0, options={"start": (90.0, 250.0)})
    east = np.array([0.0], dtype=np.float32)
    _, reward, terminated, _, info = env.step(east)  # x = 110: short of the goal, which then moves up 10
    assert not terminated and not info["is_success"] and info["goal"] == (150.0, 260.0)
    _, reward, terminated, _, info = env.step(east)  # x = 130: inside; the goal stays where it was reached
    assert terminated and info["is_success"] and reward == env.goal_reward and info["goal"] == (150.0, 260.0)


def test_random_start_draws_along_the_path():
    env = MovingGoalEnv(goal_start="random", goal_motion="none")
    starts = {env.reset(seed=s)[1]["goal"][1] for s in range(20)}
    assert len(starts) == 20 and min(starts) >= 125.0 and max(starts) <= 375.0


@pytest.mark.parametrize("kwargs, message", [
    ({"observation": "cartesian"}, "must be observed"),
    ({"goal_motion": "orbit"}, "goal_motion"),
    ({"goal_path": ((835.0, 20.0), (835.0, 300.0))}, "leaves the field"),
    ({"goal_path": ((440.0, 250.0),)}, "overlaps obstacle"),
    ({"goal_jump_probability": 1.5}, "goal_jump_probability"),
])
def test_bad_moving_goals_are_one_line_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        MovingGoalEnv(**kwargs)


@pytest.mark.parametrize("kwargs", [{}, {"goal_motion": "jump", "goal_jump_probability": 0.3,
                                        "observation": "cartesian_polar", "goal_start": "random"}])
def test_gymnasium_s_checker_passes(kwargs):
    check_env(gymnasium.make("rvq/NavigationMovingGoal-v0", **kwargs).unwrapped)
    frame = gymnasium.make("rvq/NavigationMovingGoal-v0", render_mode="rgb_array", **kwargs)
    frame.reset(seed=0)
    assert frame.render().ndim == 3
