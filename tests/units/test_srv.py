"""The SRV unit, eqs. (3)-(8), against hand-computed steps."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rvq.units import (
    map_reward,
    srv_critic_update,
    srv_mean,
    srv_mean_update,
    srv_predicted_reinforcement,
    srv_sample,
    srv_sigma,
)

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)

W = np.array([0.2, 0.5])
X = np.array([1.0, 0.5])


def test_mean_is_the_weighted_sum_of_the_inputs_eq3():
    # mu = 0.2 * 1 + 0.5 * 0.5 = 0.45
    assert srv_mean(W, X) == pytest.approx(0.45)
    assert srv_mean(np.array([-1.0, 2.0, 0.25]), np.array([0.5, 0.25, 4.0])) == pytest.approx(1.0)


def test_sigma_is_one_minus_predicted_reinforcement_eq4():
    assert srv_sigma(0.3) == pytest.approx(0.7)
    assert srv_sigma(0.0) == pytest.approx(1.0)
    assert srv_sigma(1.0) == 0.0  # no floor: s(1) = 0, the paper's example


def test_sigma_floor():
    assert srv_sigma(1.0, sigma_min=0.05) == pytest.approx(0.05)
    assert srv_sigma(0.99, sigma_min=0.05) == pytest.approx(0.05)
    assert srv_sigma(0.9, sigma_min=0.05) == pytest.approx(0.1)  # above the floor: untouched
    assert srv_sigma(0.3, sigma_min=0.05) == pytest.approx(0.7)


def test_mean_update_hand_computed_eqs6_7():
    # mu = 0.45, r = 0.8, r_hat = 0.3, sigma = 1 - 0.3 = 0.7, a = 0.8, alpha = 0.1
    # normalised perturbation (a - mu) / sigma = 0.35 / 0.7 = 0.5
    # delta_w = (0.8 - 0.3) * 0.5 = 0.25
    # w <- w + 0.1 * 0.25 * x = [0.2 + 0.025, 0.5 + 0.0125] = [0.225, 0.5125]
    new = srv_mean_update(W, X, r=0.8, r_hat=0.3, a=0.8, mu=0.45, sigma=0.7, scale=1.0, alpha=0.1)
    np.testing.assert_allclose(new, [0.225, 0.5125], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(W, [0.2, 0.5])  # the input is not modified in place


def test_mean_update_with_scaled_actions():
    # same step with scale = 0.5: (a - mu) / (sigma * scale) = 0.35 / 0.35 = 1
    # delta_w = 0.5 * 1 = 0.5;  w <- w + 0.1 * 0.5 * x = [0.25, 0.525]
    new = srv_mean_update(W, X, r=0.8, r_hat=0.3, a=0.8, mu=0.45, sigma=0.7, scale=0.5, alpha=0.1)
    np.testing.assert_allclose(new, [0.25, 0.525], rtol=0, atol=1e-12)


def test_mean_update_moves_against_the_perturbation_when_reward_is_worse():
    # r = 0.1 < r_hat = 0.3, perturbation +0.5: delta_w = -0.2 * 0.5 = -0.1
    # w <- w + 0.1 * (-0.1) * x = [0.19, 0.495]
    new = srv_mean_update(W, X, r=0.1, r_hat=0.3, a=0.8, mu=0.45, sigma=0.7, scale=1.0, alpha=0.1)
    np.testing.assert_allclose(new, [0.19, 0.495], rtol=0, atol=1e-12)
    assert srv_mean(new, X) < 0.45


def test_critic_update_hand_computed_eq8():
    # v = [0.1, 0.2]: r_hat = 0.1 + 0.1 = 0.2; r = 0.8, beta = 0.5
    # v <- v + 0.5 * (0.8 - 0.2) * x = v + 0.3 * [1, 0.5] = [0.4, 0.35]
    v = np.array([0.1, 0.2])
    r_hat = srv_predicted_reinforcement(v, X)
    assert r_hat == pytest.approx(0.2)
    new = srv_critic_update(v, X, r=0.8, r_hat=r_hat, beta=0.5)
    np.testing.assert_allclose(new, [0.4, 0.35], rtol=0, atol=1e-12)
    # the delta rule moved the prediction toward r: 0.4 + 0.175 = 0.575
    assert srv_predicted_reinforcement(new, X) == pytest.approx(0.575)


def test_predicted_reinforcement_is_kept_in_unit_interval():
    assert srv_predicted_reinforcement(np.array([2.0, 0.0]), X) == 1.0
    assert srv_predicted_reinforcement(np.array([-1.0, 0.0]), X) == 0.0
    assert srv_predicted_reinforcement(np.array([0.3, 0.4]), X) == pytest.approx(0.5)


def test_map_reward_affine_and_clipped():
    assert map_reward(0.5, 0.0, 2.0) == pytest.approx(0.25)
    assert map_reward(-0.5, -1.0, 1.0) == pytest.approx(0.25)
    assert map_reward(-1.0, -1.0, 1.0) == 0.0
    assert map_reward(1.0, -1.0, 1.0) == 1.0
    assert map_reward(-3.0, -1.0, 1.0) == 0.0  # below the range: clipped
    assert map_reward(7.0, -1.0, 1.0) == 1.0  # above the range: clipped


@SEEDED
@given(st.floats(-1e6, 1e6), st.floats(-100, 100), st.floats(1e-3, 100))
def test_map_reward_always_in_unit_interval(r, low, width):
    assert 0.0 <= map_reward(r, low, low + width) <= 1.0


def test_sample_uses_the_generator_and_is_reproducible():
    a1 = srv_sample(np.random.default_rng(7), mu=0.1, sigma=0.3, scale=2.0, low=-10, high=10)
    a2 = srv_sample(np.random.default_rng(7), mu=0.1, sigma=0.3, scale=2.0, low=-10, high=10)
    assert a1 == a2
    # exactly mu + sigma * scale * z with z the generator's next standard normal
    z = np.random.default_rng(7).standard_normal()
    assert a1 == pytest.approx(0.1 + 0.3 * 2.0 * z, abs=1e-12)
    # a generator advances: consecutive draws differ, and a different seed gives another draw
    rng = np.random.default_rng(7)
    draws = [srv_sample(rng, 0.1, 0.3, 2.0, -10, 10) for _ in range(5)]
    assert len(set(draws)) == 5
    assert draws[0] == a1
    assert srv_sample(np.random.default_rng(8), 0.1, 0.3, 2.0, -10, 10) != a1


def test_sample_is_clipped_to_the_range():
    rng = np.random.default_rng(0)
    draws = np.array([srv_sample(rng, mu=0.9, sigma=1.0, scale=10.0, low=0.0, high=1.0) for _ in range(2000)])
    assert draws.min() == 0.0 and draws.max() == 1.0  # both ends are hit, never passed
    assert np.all((draws >= 0.0) & (draws <= 1.0))


def test_sample_spread_is_sigma_times_scale():
    rng = np.random.default_rng(1)
    draws = np.array([srv_sample(rng, mu=0.5, sigma=0.25, scale=2.0, low=-100, high=100) for _ in range(20000)])
    assert draws.mean() == pytest.approx(0.5, abs=0.02)
    assert draws.std() == pytest.approx(0.5, rel=0.03)
    # sigma = 0 (full predicted reinforcement) gives the mean itself
    assert srv_sample(rng, mu=0.3, sigma=0.0, scale=2.0, low=-1, high=1) == 0.3
