"""The continuous-torque acrobot: Acrobot-v1's physics to the bit, its goal line, its velocity limits."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

from rvq.envs.acrobot_continuous import AcrobotContinuousEnv


@pytest.mark.parametrize("seed", [0, 4])
def test_dynamics_equal_acrobot_v1_for_the_same_torque_sequence(seed):
    # Acrobot-v1 applies AVAIL_TORQUE[action]; a one-entry list set before each step applies any torque
    env, ref = AcrobotContinuousEnv(), gymnasium.make("Acrobot-v1").unwrapped
    obs, _ = env.reset(seed=seed)
    ref_obs, _ = ref.reset(seed=seed)
    np.testing.assert_array_equal(obs, ref_obs)
    # torque along the second joint's motion pumps energy in, so the run reaches the goal line (some
    # magnitudes above 1, clipped); the random factor makes the torques arbitrary reals
    sizes = np.random.default_rng(seed).uniform(0.6, 1.4, 500)
    for size in sizes:
        a = np.float32((1.0 if env.state[3] >= 0 else -1.0) * size)
        ref.AVAIL_TORQUE = [float(np.clip(a, -1.0, 1.0))]
        obs, reward, terminated, _, _ = env.step(np.array([a]))
        ref_obs, ref_reward, ref_terminated, _, _ = ref.step(0)
        # bit-equal: the same numpy operations on float64 in the same order (rk4 over the 4 state variables)
        np.testing.assert_array_equal(env.state, ref.state)
        np.testing.assert_array_equal(obs, ref_obs)
        assert (reward, terminated) == (ref_reward, ref_terminated)
        if terminated:
            break
    assert terminated, "the swing never reached the goal line: the comparison missed the terminal step"


@pytest.mark.parametrize("theta1, theta2, height", [
    (0.0, 0.0, -2.0),                 # hanging straight down
    (math.pi, 0.0, 2.0),              # straight up
    (math.pi / 2, 0.0, 0.0),          # both links horizontal
    (2.0, -0.5, -math.cos(2.0) - math.cos(1.5)),
])
def test_tip_height_is_minus_the_two_link_cosines(theta1, theta2, height):
    env = AcrobotContinuousEnv()
    env.state = np.array([theta1, theta2, 0.0, 0.0])
    assert env.tip_height() == pytest.approx(height, abs=1e-12)


def test_the_episode_ends_above_the_line_with_reward_zero_and_not_below():
    env = AcrobotContinuousEnv()
    env.reset(seed=0)
    env.state = np.array([math.pi, 0.0, 0.0, 0.0])  # upright at rest: the (unstable) equilibrium, height 2
    _, reward, terminated, _, _ = env.step(np.zeros(1, dtype=np.float32))
    assert terminated and reward == 0.0
    env.state = np.array([math.pi / 2, 0.0, 0.0, 0.0])  # horizontal, falls: height 0 then lower
    _, reward, terminated, _, _ = env.step(np.zeros(1, dtype=np.float32))
    assert not terminated and reward == -1.0


def test_velocities_are_clipped_to_4_pi_and_9_pi_and_angles_wrapped():
    env = AcrobotContinuousEnv()
    env.reset(seed=0)
    env.state = np.array([3.0, -3.0, 100.0, -100.0])
    obs, _, _, _, _ = env.step(np.ones(1, dtype=np.float32))
    assert abs(obs[4]) == np.float32(4 * math.pi) and abs(obs[5]) == np.float32(9 * math.pi)
    assert -math.pi <= env.state[0] <= math.pi and -math.pi <= env.state[1] <= math.pi
    assert env.observation_space.contains(obs)


def test_without_torque_energy_is_nearly_conserved():
    # a frictionless pendulum: one RK4 step of 0.2 s changes the energy by far less than the swing's
    env = AcrobotContinuousEnv()
    env.reset(seed=0)
    env.state = np.array([1.0, 0.5, 0.0, 0.0])

    def energy():
        t1, t2, w1, w2 = env.state
        # heights of the centres of mass below the pivot are -0.5 cos t1 and -cos t1 - 0.5 cos(t1 + t2)
        potential = 9.8 * (-0.5 * math.cos(t1) - math.cos(t1) - 0.5 * math.cos(t1 + t2))
        d1 = 0.25 + (1 + 0.25 + math.cos(t2)) + 2  # the book's d1 with m = 1, l1 = 1, lc = 0.5, I = 1
        d2 = (0.25 + 0.5 * math.cos(t2)) + 1
        kinetic = 0.5 * (d1 * w1 * w1 + 2 * d2 * w1 * w2 + 1.25 * w2 * w2)
        return potential + kinetic

    start = energy()
    for _ in range(10):
        env.step(np.zeros(1, dtype=np.float32))
    assert abs(env.state[2]) > 0.1  # it did swing
    assert energy() == pytest.approx(start, abs=0.02 * abs(start))
