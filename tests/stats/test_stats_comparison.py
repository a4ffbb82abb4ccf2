import math

import numpy as np
import pytest

from rvq.stats import probability_of_improvement


def normal_cdf(z):
    return 0.5 * (1 + math.erf(z / math.sqrt(2)))


def test_identical_samples_tie_at_one_half():
    x = np.random.default_rng(0).normal(size=50)
    assert probability_of_improvement(x, x) == 0.5
    assert probability_of_improvement([2.0, 2.0], [2.0]) == 0.5


def test_disjoint_ranges_give_certainty():
    low, high = np.arange(10.0), np.arange(10.0) + 100
    assert probability_of_improvement(high, low) == 1.0
    assert probability_of_improvement(low, high) == 0.0


def test_counts_every_pair_with_ties_as_half():
    x, y = np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0])
    pairs = [(a > b) + 0.5 * (a == b) for a in x for b in y]
    assert probability_of_improvement(x, y) == pytest.approx(np.mean(pairs))
    assert probability_of_improvement(x, y) + probability_of_improvement(y, x) == pytest.approx(1.0)


@pytest.mark.parametrize("shift", [0.0, 0.5, 1.5])
def test_shifted_normals_match_phi_of_d_over_root_two(shift):
    rng = np.random.default_rng(1)
    x, y = rng.normal(shift, 1, 3000), rng.normal(0, 1, 3000)
    assert probability_of_improvement(x, y) == pytest.approx(normal_cdf(shift / math.sqrt(2)), abs=0.02)


def test_bootstrap_interval_brackets_the_estimate_and_is_deterministic():
    rng = np.random.default_rng(2)
    x, y = rng.normal(0.5, 1, 100), rng.normal(0, 1, 100)
    point, low, high = probability_of_improvement(x, y, rng=np.random.default_rng(3), n_resamples=500)
    assert point == probability_of_improvement(x, y)
    assert low < point < high
    assert low < normal_cdf(0.5 / math.sqrt(2)) < high
    again = probability_of_improvement(x, y, rng=np.random.default_rng(3), n_resamples=500)
    assert again == (point, low, high)


@pytest.mark.parametrize("x, y, message", [([], [1.0], "at least one value"), ([np.nan], [1.0], "NaN")])
def test_bad_input_is_a_one_line_value_error(x, y, message):
    with pytest.raises(ValueError, match=message) as info:
        probability_of_improvement(x, y)
    assert "\n" not in str(info.value)
