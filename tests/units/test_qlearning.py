"""Q-learning, eq. (20), the policies and the state value."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rvq.units import policy_probabilities, q_update, state_value

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)


def test_q_update_eq20_hand_computed():
    # (1 - 0.1) * 0.5 + 0.1 * (1.0 + 0.9 * 2.0) = 0.45 + 0.28 = 0.73
    assert q_update(0.5, 1.0, 2.0, alpha=0.1, gamma=0.9) == pytest.approx(0.73)
    # alpha = 1 replaces by the target; alpha = 0 keeps the old value
    assert q_update(0.5, 1.0, 2.0, alpha=1.0, gamma=0.9) == pytest.approx(2.8)
    assert q_update(0.5, 1.0, 2.0, alpha=0.0, gamma=0.9) == 0.5
    # gamma = 0: the reward alone; (0.5) * -1 + 0.5 * 3 = 1
    assert q_update(-1.0, 3.0, 100.0, alpha=0.5, gamma=0.0) == pytest.approx(1.0)


def test_epsilon_policy_hand_computed():
    p = policy_probabilities(np.array([1.0, 3.0, 2.0]), "epsilon", epsilon=0.3)
    np.testing.assert_allclose(p, [0.1, 0.8, 0.1])


def test_ties_share_the_greedy_mass():
    q = np.array([2.0, 2.0, 0.0, 1.0])
    np.testing.assert_allclose(policy_probabilities(q, "greedy"), [0.5, 0.5, 0.0, 0.0])
    # 0.8 * [0.5, 0.5, 0, 0] + 0.2 / 4
    np.testing.assert_allclose(policy_probabilities(q, "epsilon", epsilon=0.2), [0.45, 0.45, 0.05, 0.05])
    np.testing.assert_allclose(policy_probabilities(np.zeros(4), "greedy"), [0.25] * 4)


def test_boltzmann_hand_computed():
    q = np.array([0.0, np.log(2.0)])
    np.testing.assert_allclose(policy_probabilities(q, "boltzmann", temperature=1.0), [1 / 3, 2 / 3])
    # temperature 0.5: weights 1 and exp(2 ln 2) = 4
    np.testing.assert_allclose(policy_probabilities(q, "boltzmann", temperature=0.5), [0.2, 0.8])


def test_boltzmann_does_not_overflow():
    p = policy_probabilities(np.array([1000.0, 1001.0]), "boltzmann", temperature=0.001)
    assert np.all(np.isfinite(p))
    np.testing.assert_allclose(p, [0.0, 1.0], atol=1e-12)


def test_unknown_exploration_is_rejected():
    with pytest.raises(ValueError):
        policy_probabilities(np.zeros(3), "softmax")


q_rows = arrays(float, st.integers(1, 8), elements=st.floats(-1e3, 1e3, allow_nan=False))


@SEEDED
@given(q_rows, st.floats(0, 1), st.floats(1e-2, 100))
def test_policies_are_distributions(q, epsilon, temperature):
    for p in (
        policy_probabilities(q, "greedy"),
        policy_probabilities(q, "epsilon", epsilon=epsilon),
        policy_probabilities(q, "boltzmann", temperature=temperature),
    ):
        assert p.shape == q.shape
        assert np.all(p >= 0)
        assert p.sum() == pytest.approx(1.0)
    # the greedy mass sits on the maximisers only
    g = policy_probabilities(q, "greedy")
    assert np.all(g[q < q.max()] == 0)


def test_state_value():
    q = np.array([1.0, 3.0, 2.0])
    # 0.1 * 1 + 0.8 * 3 + 0.1 * 2 = 2.7
    assert state_value(q, policy_probabilities(q, "epsilon", epsilon=0.3)) == pytest.approx(2.7)
    assert state_value(q, policy_probabilities(q, "greedy")) == pytest.approx(3.0)
    assert state_value(q, np.array([0.5, 0.0, 0.5])) == pytest.approx(1.5)
