import warnings

import numpy as np
import pytest

from rvq.stats import curve_band


def test_band_of_known_curves():
    curves = np.array([[0.0, 10.0], [1.0, 20.0], [2.0, 30.0], [3.0, 40.0], [4.0, 50.0]])
    median, low, high = curve_band(curves)
    assert median.tolist() == [2.0, 30.0]
    assert low.tolist() == [1.0, 20.0]
    assert high.tolist() == [3.0, 40.0]
    _, low, high = curve_band(curves, low=0, high=100)
    assert (low.tolist(), high.tolist()) == ([0.0, 10.0], [4.0, 50.0])


def test_seeds_that_stopped_early_are_left_out_and_unreached_points_are_nan():
    curves = np.array([[1.0, 5.0, np.nan], [3.0, np.nan, np.nan], [2.0, np.nan, np.nan]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        median, low, high = curve_band(curves)
    assert median[:2].tolist() == [2.0, 5.0]
    assert (low[1], high[1]) == (5.0, 5.0)
    assert np.isnan([median[2], low[2], high[2]]).all()


@pytest.mark.parametrize(
    "curves, kwargs, message",
    [
        (np.ones(3), {}, "shape"),
        (np.ones((0, 3)), {}, "at least one seed"),
        (np.array([[np.inf, 1.0]]), {}, "infinite"),
        (np.ones((2, 2)), {"low": 80, "high": 20}, "low <= high"),
    ],
)
def test_bad_input_is_a_one_line_value_error(curves, kwargs, message):
    with pytest.raises(ValueError, match=message) as info:
        curve_band(curves, **kwargs)
    assert "\n" not in str(info.value)
