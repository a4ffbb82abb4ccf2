"""The equivalence tests' bit comparison sees what ``==`` and ``equal_nan`` let through."""

import math

import numpy as np
import pytest

from tests.same_bits import assert_same_bits

NAN = np.array([math.nan])


@pytest.mark.parametrize("got, want", [
    (0.0, -0.0), (math.nan, -math.nan), (np.array([0.0]), np.array([-0.0])),
    (np.array([0.0], np.float32), np.array([-0.0], np.float32)), ((1.0, 0.0), (1.0, -0.0)),
    ({"a": [0.0]}, {"a": [-0.0]}), (NAN, NAN.view(np.int64) + 1), (NAN, (NAN.view(np.int64) + 1).view(np.float64)),
    (np.array([1.0]), np.array([1.0], np.float32)), (np.zeros(2), np.zeros((2, 1))), (1.0, 1), (np.zeros(1), [0.0]),
])
def test_what_equality_lets_through_is_not_the_same_bits(got, want):
    with pytest.raises(AssertionError):
        assert_same_bits(got, want)


def test_the_same_bits_pass():
    values = np.array([-0.0, 0.0, math.nan, -math.inf, 5e-324])
    assert_same_bits(values, values.copy())
    assert_same_bits(values.astype(np.float32)[::2], values.astype(np.float32)[::2].copy())
    assert_same_bits({"x": (math.nan, -0.0, 3, True)}, {"x": (math.nan, -0.0, 3, True)})
    assert_same_bits(np.float32(0.1), float(np.float32(0.1)))  # a float32 widens exactly
