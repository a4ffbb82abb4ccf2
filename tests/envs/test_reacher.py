"""The planar reacher: its forward kinematics, its joints' speed limit, its reward and its targets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rvq.envs.reacher import PlanarReacherEnv


def test_fingertip_and_observation_follow_the_joint_angles():
    env = PlanarReacherEnv()
    env.reset(seed=0)
    env.joints = np.array([0.0, math.pi / 2, 0.0, 0.0])  # first link along +x, second straight up
    env.target = (0.0, 0.5)
    elbow, tip = env.elbow_and_tip()
    assert elbow == pytest.approx((0.5, 0.0)) and tip == pytest.approx((0.5, 0.5))
    assert env.distance() == pytest.approx(0.5)
    np.testing.assert_allclose(env._observe(), [1, 0, 0, 1, 0, 0, -0.5, 0.0], atol=1e-7)


def test_full_torque_spins_a_joint_up_to_four_radians_a_second():
    env = PlanarReacherEnv()
    env.reset(seed=0)
    env.joints = np.zeros(4)
    speeds = []
    for _ in range(60):
        env.step(np.array([1.0, -1.0], dtype=np.float32))
        speeds.append((env.joints[2], env.joints[3]))
    assert speeds[0] == pytest.approx((0.5, -0.5))  # dt * 10 from rest
    assert speeds[1] == pytest.approx((0.95, -0.95))  # 0.5 + 0.05 * (10 - 2 * 0.5)
    assert speeds[-1] == (4.0, -4.0)  # the terminal speed 10 / 2 = 5 is cut at 4
    assert -math.pi <= env.joints[0] <= math.pi  # turned more than a full turn, wrapped


def test_reward_is_minus_the_distance_minus_the_control_cost():
    env = PlanarReacherEnv(control_cost=0.1)
    env.reset(seed=0)
    env.joints = np.array([0.0, 0.0, 0.0, 0.0])
    env.target = (0.0, 0.8)
    _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.6], dtype=np.float32))
    # the first joint stays put; the second turns by dt * dt * 10 * 0.6 = 0.015 rad
    tip = (0.5 + 0.5 * math.cos(0.015), 0.5 * math.sin(0.015))
    distance = math.hypot(tip[0], tip[1] - 0.8)
    assert reward == pytest.approx(-distance - 0.1 * 0.36, rel=1e-6)
    assert info["distance"] == pytest.approx(distance) and not info["is_success"]
    assert not terminated and not truncated


def test_reaching_the_target_is_a_success_and_the_targets_are_within_reach():
    env = PlanarReacherEnv()
    radii = []
    for seed in range(50):
        env.reset(seed=seed)
        radii.append(math.hypot(*env.target))
    assert 0.2 <= min(radii) and max(radii) <= 0.9
    env.joints = np.array([0.3, 0.4, 0.0, 0.0])
    env.target = env.elbow_and_tip()[1]
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert info["is_success"] and info["distance"] == 0.0
