import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rvq.stats import iqm, median_iqr

try:  # rliable's IQM is scipy's trim_mean; rvq does not need scipy, the comparison does
    from scipy import stats as scipy_stats
except ImportError:
    scipy_stats = None
needs_scipy = pytest.mark.skipif(scipy_stats is None, reason="scipy is not installed: rliable's trim_mean cannot be compared")

finite_floats = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


def test_iqm_matches_rliable_on_the_issue_example_by_hand():
    # rliable: scipy.stats.trim_mean(x, 0.25) drops int(6 * 0.25) = 1 value from each end
    x = [90, 40, 50, 43, 46, 44]
    assert iqm(x) == pytest.approx((43 + 44 + 46 + 50) / 4) == 45.75


def test_iqm_of_ten_values_drops_two_whole_values_each_end():
    x = np.array([1, 2, 4, 8, 16, 32, 64, 128, 256, 512], dtype=float)
    expected = (4 + 8 + 16 + 32 + 64 + 128) / 6
    assert iqm(x) == pytest.approx(expected)
    assert iqm(x[::-1]) == pytest.approx(expected)


@pytest.mark.parametrize("n, kept", [(1, 1), (3, 3), (4, 2), (5, 3), (7, 5), (8, 4)])
def test_iqm_averages_the_middle_n_minus_twice_floor_quarter_values(n, kept):
    x = np.arange(n, dtype=float)
    cut = (n - kept) // 2
    assert iqm(x) == pytest.approx(x[cut:n - cut].mean())
    # the dropped top values can be anything at all
    spoiled = x.copy()
    spoiled[n - cut:] = 1e9
    assert iqm(spoiled) == pytest.approx(iqm(x))


def test_iqm_with_a_multiple_of_four_drops_a_quarter_each_end():
    x = np.arange(12.0) ** 2
    assert iqm(x) == pytest.approx(np.sort(x)[3:9].mean())


@needs_scipy
@settings(deadline=None)
@given(arrays(float, st.integers(1, 40), elements=finite_floats))
def test_iqm_equals_scipy_trim_mean(x):
    assert iqm(x) == pytest.approx(scipy_stats.trim_mean(x, 0.25), rel=1e-9, abs=1e-6)


@needs_scipy
def test_iqm_along_an_axis_equals_scipy_trim_mean_along_it():
    stats = scipy_stats
    rows = np.random.default_rng(2).normal(size=(4, 11))
    assert np.allclose(iqm(rows, axis=1), stats.trim_mean(rows, 0.25, axis=1))
    assert np.allclose(iqm(rows, axis=0), stats.trim_mean(rows, 0.25, axis=0))


def test_iqm_of_a_uniform_sample_is_its_mean():
    grid = np.linspace(0.0, 1.0, 101)
    assert iqm(grid) == pytest.approx(grid.mean())
    sample = np.random.default_rng(0).uniform(0, 1, 100_000)
    assert iqm(sample) == pytest.approx(sample.mean(), abs=0.005)


def test_iqm_ignores_a_huge_outlier():
    x = np.arange(1.0, 21.0)
    spoiled = x.copy()
    spoiled[-1] = 1e12
    assert iqm(spoiled) == pytest.approx(iqm(x))
    assert np.mean(spoiled) > 1e10


def test_iqm_along_an_axis_matches_row_by_row():
    rows = np.random.default_rng(1).normal(size=(5, 13))
    assert np.allclose(iqm(rows, axis=1), [iqm(r) for r in rows])
    assert np.allclose(iqm(rows.T, axis=0), [iqm(r) for r in rows])


def test_iqm_of_one_value_is_that_value():
    assert iqm([3.5]) == 3.5


def test_median_iqr_of_a_known_sample():
    assert median_iqr([1, 2, 3, 4, 5]) == (3.0, 2.0, 4.0)
    median, q25, q75 = median_iqr(np.arange(101.0))
    assert (median, q25, q75) == (50.0, 25.0, 75.0)


@pytest.mark.parametrize("function", [iqm, median_iqr])
@pytest.mark.parametrize("bad, message", [([], "at least one value"), ([1.0, np.nan], "NaN"), ([np.inf], "NaN or infinite")])
def test_bad_input_is_a_one_line_value_error(function, bad, message):
    with pytest.raises(ValueError, match=message) as info:
        function(bad)
    assert "\n" not in str(info.value)
    assert function.__name__ in str(info.value)


def test_non_numeric_input_is_refused():
    with pytest.raises(ValueError, match="array of numbers"):
        iqm(["a", "b"])
