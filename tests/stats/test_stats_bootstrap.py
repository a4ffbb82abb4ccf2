import numpy as np
import pytest

from rvq.stats import bootstrap_ci, iqm, resample_indices


def test_ci_of_the_mean_of_a_standard_normal_covers_zero_with_the_textbook_width():
    sample = np.random.default_rng(2).normal(0, 1, 400)
    point, low, high = bootstrap_ci(sample, np.mean, rng=np.random.default_rng(3))
    assert point == pytest.approx(sample.mean())
    assert low < 0 < high
    assert high - low == pytest.approx(2 * 1.96 / np.sqrt(400), rel=0.2)


def test_default_statistic_is_the_iqm():
    sample = np.random.default_rng(4).normal(0, 1, 50)
    point, low, high = bootstrap_ci(sample, rng=np.random.default_rng(5))
    assert point == pytest.approx(iqm(sample))
    assert low < point < high


@pytest.mark.parametrize("statistic", [np.mean, iqm])
def test_95_percent_interval_covers_the_true_centre_about_95_percent_of_the_time(statistic):
    data_rng = np.random.default_rng(6)
    boot_rng = np.random.default_rng(7)
    mu = 3.0
    covered = 0
    for _ in range(200):
        sample = data_rng.normal(mu, 1, 60)
        _, low, high = bootstrap_ci(sample, statistic, rng=boot_rng, n_resamples=1000)
        covered += low <= mu <= high
    assert 0.88 <= covered / 200 <= 0.99


def test_a_statistic_without_axis_gives_the_same_interval_as_a_vectorised_one():
    sample = np.random.default_rng(8).normal(size=30)
    vectorised = bootstrap_ci(sample, np.median, rng=np.random.default_rng(9), n_resamples=300)
    looped = bootstrap_ci(sample, lambda s: np.median(s), rng=np.random.default_rng(9), n_resamples=300)
    assert vectorised == pytest.approx(looped)


def test_same_generator_seed_gives_the_same_interval():
    sample = np.random.default_rng(10).exponential(size=40)
    first = bootstrap_ci(sample, rng=np.random.default_rng(11), strata=np.arange(40) % 3)
    second = bootstrap_ci(sample, rng=np.random.default_rng(11), strata=np.arange(40) % 3)
    assert first == second


def test_stratified_resamples_keep_every_stratum_size():
    strata = np.array(["a"] * 7 + ["b"] * 3 + ["c"] * 5)
    rng = np.random.default_rng(12)
    for block in resample_indices(len(strata), rng=rng, n_resamples=200, strata=strata):
        for label in "abc":
            # Each position keeps its own stratum, so the counts cannot change.
            assert (strata[block] == label).sum(axis=1).tolist() == [(strata == label).sum()] * len(block)


def test_stratified_mean_of_stratum_indicators_does_not_vary():
    # 1 for stratum A, 0 for B: with stratum sizes fixed every resample has the same mean.
    samples = np.array([1.0] * 6 + [0.0] * 4)
    strata = ["A"] * 6 + ["B"] * 4
    assert bootstrap_ci(samples, np.mean, rng=np.random.default_rng(13), strata=strata) == (0.6, 0.6, 0.6)
    _, low, high = bootstrap_ci(samples, np.mean, rng=np.random.default_rng(13))
    assert low < 0.6 < high


def test_large_samples_are_resampled_in_blocks_with_the_requested_count():
    rows = sum(len(b) for b in resample_indices(300_000, rng=np.random.default_rng(14), n_resamples=7))
    assert rows == 7


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"samples": []}, "at least one value"),
        ({"samples": [1.0, np.nan]}, "NaN"),
        ({"samples": [[1.0, 2.0]]}, "1-D"),
        ({"confidence": 1.0}, "confidence"),
        ({"n_resamples": 0}, "n_resamples"),
        ({"rng": 3}, "Generator"),
        ({"strata": [0, 1]}, "one label per sample"),
    ],
)
def test_bad_input_is_a_one_line_value_error(kwargs, message):
    arguments = {"samples": [1.0, 2.0, 3.0], "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(ValueError, match=message) as info:
        bootstrap_ci(**arguments)
    assert "\n" not in str(info.value)
