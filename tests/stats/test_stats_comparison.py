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


def _interval_one_resample_at_a_time(x, y, rng, n_resamples):
    # the bootstrap written out plainly: each resample drawn, then scored over all pairs
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    replicates = []
    for _ in range(n_resamples):
        rx, ry = x[rng.integers(0, len(x), size=len(x))], y[rng.integers(0, len(y), size=len(y))]
        wins = ((rx[:, None] > ry[None, :]) + 0.5 * (rx[:, None] == ry[None, :])).sum()
        replicates.append(float(wins) / (len(x) * len(y)))
    low, high = np.quantile(replicates, [0.025, 0.975])
    return float(low), float(high)


@pytest.mark.parametrize("x, y", [
    (np.random.default_rng(4).normal(size=7), np.random.default_rng(5).normal(size=11)),
    ([1.0, 0.0, 1.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0, 1.0, 1.0]),  # 0/1 outcomes: ties everywhere
    ([-1e9, -40.0, -42.0, -1e9], [-41.0, -1e9, -40.0, -39.0, -44.0]),  # failed seeds tie at the worst
])
def test_the_interval_is_the_plain_bootstrap_bit_for_bit(x, y):
    _, low, high = probability_of_improvement(x, y, rng=np.random.default_rng(9), n_resamples=300)
    assert (low, high) == _interval_one_resample_at_a_time(x, y, np.random.default_rng(9), 300)
