"""The continuous-force cart-pole: CartPole-v1's physics to the bit, its termination, its force scale."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from rvq.envs.cartpole_continuous import CartPoleContinuousEnv


def _forces_and_gym(env: CartPoleContinuousEnv, actions, seed: int):
    """Step ``env`` and Gymnasium's CartPole-v1 from the same seeded start, CartPole-v1 pushed by the same force.

    CartPole-v1 pushes with ``force_mag`` to the right for action 1 and to the left for 0,
    so setting its ``force_mag`` to |F| before each step applies exactly F.
    """
    ref = gymnasium.make("CartPole-v1").unwrapped
    obs, _ = env.reset(seed=seed)
    ref_obs, _ = ref.reset(seed=seed)
    np.testing.assert_array_equal(obs, ref_obs)
    steps = 0
    for a in actions:
        force = env.force_mag * float(np.clip(a[0], -1.0, 1.0))
        ref.force_mag = abs(force)
        obs, reward, terminated, _, _ = env.step(a)
        ref_obs, ref_reward, ref_terminated, _, _ = ref.step(int(force > 0))
        # bit-equal, not merely close: the float64 state is updated by the same numpy operations in the same order
        np.testing.assert_array_equal(env.state, ref.state)
        np.testing.assert_array_equal(obs, ref_obs)
        assert (reward, terminated) == (ref_reward, ref_terminated)
        steps += 1
        if terminated:
            break
    return steps


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dynamics_equal_cartpole_v1_for_the_same_force_sequence(seed):
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.3, 1.3, size=(500, 1)).astype(np.float32)  # some outside the box: clipped to +-10 N
    assert _forces_and_gym(CartPoleContinuousEnv(), actions, seed) > 5


def test_a_balancing_force_sequence_stays_bit_equal_for_the_whole_episode():
    # a proportional controller keeps the pole up for 500 steps, so the comparison covers a full episode
    env = CartPoleContinuousEnv()
    ref = gymnasium.make("CartPole-v1").unwrapped
    env.reset(seed=5)
    ref.reset(seed=5)
    for _ in range(500):
        x, x_dot, theta, theta_dot = env.state
        a = np.array([np.clip(2.0 * theta + 0.5 * theta_dot + 0.05 * x + 0.1 * x_dot, -1, 1)], dtype=np.float32)
        force = 10.0 * float(a[0])
        ref.force_mag = abs(force)
        _, _, terminated, _, _ = env.step(a)
        ref.step(int(force > 0))
        np.testing.assert_array_equal(env.state, ref.state)
        assert not terminated


def test_the_action_scales_to_ten_newtons():
    env = CartPoleContinuousEnv()
    env.reset(seed=0)
    env.state = np.zeros(4)
    env.step(np.array([0.5], dtype=np.float32))
    # at rest and upright: xacc = F / (m_cart + m_pole) = 5 / 1.1 ... and x_dot = tau * xacc after an Euler step,
    # minus the pole's reaction: thetaacc = -F / 1.1 / (0.5 * (4/3 - 0.1 / 1.1)); xacc = F/1.1 - 0.05 thetaacc / 1.1
    temp = 5.0 / 1.1
    thetaacc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1))
    xacc = temp - 0.05 * thetaacc / 1.1
    assert env.state[1] == pytest.approx(0.02 * xacc, rel=1e-12)
    assert env.state[3] == pytest.approx(0.02 * thetaacc, rel=1e-12)
    assert env.state[0] == 0.0 and env.state[2] == 0.0  # explicit Euler: positions move with the old velocities


@pytest.mark.parametrize("state, ends", [
    ((2.39, 1.0, 0.0, 0.0), True),    # x = 2.39 + 0.02 * 1.0 = 2.41 > 2.4
    ((2.37, 1.0, 0.0, 0.0), False),   # x = 2.39
    ((-2.39, -1.0, 0.0, 0.0), True),
    ((0.0, 0.0, 0.2, 1.0), True),     # theta = 0.2 + 0.02 = 0.22 > 12 degrees = 0.2094
    ((0.0, 0.0, 0.18, 1.0), False),   # theta = 0.2
    ((0.0, 0.0, -0.2, -1.0), True),
])
def test_terminates_when_the_pole_falls_or_the_cart_leaves_the_track(state, ends):
    env = CartPoleContinuousEnv()
    env.reset(seed=0)
    env.state = np.array(state, dtype=np.float64)
    obs, reward, terminated, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
    assert terminated is ends and not truncated
    assert reward == 1.0  # every step earns 1, the last one too
    assert env.observation_space.contains(obs)


def test_the_observation_box_is_finite_in_position_and_angle_only():
    space = CartPoleContinuousEnv().observation_space
    np.testing.assert_allclose(space.high[[0, 2]], [4.8, 24 * np.pi / 180], rtol=1e-6)
    assert np.all(np.isinf(space.high[[1, 3]])) and np.all(space.low == -space.high)


def test_the_time_limit_truncates_at_500_steps():
    env = gymnasium.make("rvq/CartPoleContinuous-v0")
    env.reset(seed=0)
    env.unwrapped.state = np.zeros(4)  # upright at rest, unpushed: an equilibrium, so only the time limit ends it
    for t in range(1, 501):
        _, _, terminated, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
        assert not terminated and truncated == (t == 500)
