"""The maximum-likelihood action evaluation unit, eqs. (9)-(15)."""

import math

import numpy as np
import pytest

from rvq.units import ml_mean, ml_update, ml_variance


def test_mean_and_variance_eqs9_10():
    u, v, x = np.array([0.2, 0.4]), np.array([0.5, -2.0]), np.array([1.0, 0.5])
    assert ml_mean(u, x) == pytest.approx(0.4)  # 0.2 + 0.2
    # exponent 0.5 - 1.0 + v_th(0.25) = -0.25
    assert ml_variance(v, x, 0.25) == pytest.approx(math.exp(-0.25))


def test_update_hand_computed_two_inputs():
    # u = [0.2, 0.4], x = [1, 0.5]: mu_r = 0.4
    # v = [0, 0], v_th = ln 0.25: sigma_r^2 = 0.25, sigma_r = 0.5
    # r = 1.4: error = 1.0
    # u <- u + eta (1 / 0.5) * 1.0 * x = u + 0.1 * 2 * [1, 0.5] = [0.4, 0.5]
    # v <- v + beta (1 / 0.25) (1.0^2 - 0.25) x = v + 0.1 * 3 * [1, 0.5] = [0.3, 0.15]
    u, v, x = np.array([0.2, 0.4]), np.zeros(2), np.array([1.0, 0.5])
    new_u, new_v = ml_update(u, v, x, r=1.4, v_th=math.log(0.25), eta=0.1, beta=0.1)
    np.testing.assert_allclose(new_u, [0.4, 0.5], rtol=0, atol=1e-12)
    np.testing.assert_allclose(new_v, [0.3, 0.15], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(u, [0.2, 0.4])  # inputs are not modified
    np.testing.assert_array_equal(v, [0.0, 0.0])


def test_update_hand_computed_variance_shrinks_when_error_is_small():
    # u = [0.5], v = [ln 4], x = [1]: mu_r = 0.5, sigma_r^2 = 4, sigma_r = 2; r = 1.5: error = 1
    # u <- 0.5 + 0.1 * (1 / 2) * 1 = 0.55
    # v <- ln 4 + 0.2 * (1 - 4) / 4 = ln 4 - 0.15
    new_u, new_v = ml_update(np.array([0.5]), np.array([math.log(4.0)]), np.array([1.0]), 1.5, 0.0, 0.1, 0.2)
    assert new_u[0] == pytest.approx(0.55, abs=1e-12)
    assert new_v[0] == pytest.approx(math.log(4.0) - 0.15, abs=1e-12)
    assert ml_variance(new_v, np.array([1.0]), 0.0) < 4.0


def _recover(mean, std, seed, steps=40_000, eta=0.001, beta=0.002):
    rng = np.random.default_rng(seed)
    x = np.array([1.0])
    u, v = np.zeros(1), np.zeros(1)
    for r in rng.normal(mean, std, steps):
        u, v = ml_update(u, v, x, float(r), 0.0, eta, beta)
    return ml_mean(u, x), ml_variance(v, x, 0.0)


@pytest.mark.parametrize(
    "mean, std, seed",
    [(0.3, 0.1, 0), (-0.5, 0.3, 1)],
)
def test_recovers_mean_and_variance_of_noisy_reinforcement(mean, std, seed):
    mu_r, var_r = _recover(mean, std, seed)
    assert mu_r == pytest.approx(mean, abs=0.02)
    assert var_r == pytest.approx(std**2, rel=0.25)


def test_variance_exponent_is_clamped():
    x = np.array([1.0])
    big = ml_variance(np.array([1e6]), x, 0.0)
    small = ml_variance(np.array([-1e6]), x, 0.0)
    assert math.isfinite(big) and big == pytest.approx(math.exp(50.0))
    assert small > 0.0 and small == pytest.approx(math.exp(-50.0))
    assert ml_variance(np.array([0.0]), x, 1e9) == pytest.approx(math.exp(50.0))


def test_update_stays_finite_for_huge_inputs():
    x = np.array([1.0])
    for v0 in (1e6, -1e6):
        new_u, new_v = ml_update(np.array([0.0]), np.array([v0]), x, r=1e3, v_th=0.0, eta=0.1, beta=0.1)
        assert np.all(np.isfinite(new_u)) and np.all(np.isfinite(new_v))
