"""The shared arithmetic's rules against numpy, on the readable path (the compiled one: tests/compiled)."""

from __future__ import annotations

import numpy as np
import pytest

from rvq.units.numerics import pairwise_sum, weighted_sum

SIZES = (0, 1, 7, 8, 9, 15, 16, 17, 127, 128, 129, 255, 256, 1000, 4099)


@pytest.mark.parametrize("n", SIZES)
def test_pairwise_sum_is_numpys_sum(n):
    # values over twelve orders of magnitude: any other order of addition shows in the last bits
    rng = np.random.default_rng(n)
    values = rng.standard_normal(n) * 10.0 ** rng.integers(-6, 6, n)
    assert pairwise_sum(values, n) == values.sum()
    weights = rng.random(n)
    assert pairwise_sum(weights * values, n) == weighted_sum(weights, values)
    if n > 1:
        assert pairwise_sum(values, n - 1) == values[:-1].sum()


def test_the_order_is_not_left_to_right():
    # the check above could pass by chance for a plain loop: here it cannot
    values = np.array([1.0] + [1e-16] * 15)
    total = 0.0
    for v in values:
        total += v
    assert total == 1.0 and values.sum() > 1.0
    assert pairwise_sum(values, 16) == values.sum()
