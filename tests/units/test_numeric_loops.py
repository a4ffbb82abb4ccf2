"""largest and the weighted sums of rvq.units.numerics against numpy and the scans they replace, to the bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rvq.units.numerics import (largest, pairwise_sum, weighted_column_gathered, weighted_rows_gathered, weighted_sum,
                                weighted_sum_gathered)

SEEDED = settings(derandomize=True, database=None, deadline=None, max_examples=400)

# two NaNs with different bits, to tell which one a scan keeps
NAN_A = np.frombuffer(np.uint64(0x7FF8000000000001).tobytes(), dtype=np.float64)[0]
NAN_B = np.frombuffer(np.uint64(0xFFF8000000000002).tobytes(), dtype=np.float64)[0]
SPECIAL = [0.0, -0.0, 1.0, -1.0, 2.5, np.inf, -np.inf, NAN_A, NAN_B, 1e308, -1e308]


def scan(values, n):
    """The left-to-right scan largest was written as: a larger entry or any NaN replaces the best."""
    best = values[0]
    for i in range(1, n):
        if values[i] > best or values[i] != values[i]:
            best = values[i]
    return best


def bits(x):
    return np.float64(x).tobytes()


@SEEDED
@given(st.lists(st.sampled_from(SPECIAL) | st.floats(allow_nan=False, width=64), min_size=1, max_size=12))
def test_largest_is_the_scan_to_the_bit(entries):
    values = np.array(entries, dtype=np.float64)
    for n in range(1, values.shape[0] + 1):
        assert bits(largest(values, n)) == bits(scan(values, n))


def test_largest_keeps_the_first_of_equal_zeros_and_the_last_nan():
    assert bits(largest(np.array([-0.0, 0.0]), 2)) == bits(-0.0)
    assert bits(largest(np.array([0.0, -0.0, 0.0]), 3)) == bits(0.0)
    assert bits(largest(np.array([1.0, NAN_A, 3.0, NAN_B, 2.0]), 5)) == bits(NAN_B)
    assert bits(largest(np.array([NAN_B, 3.0, NAN_A]), 2)) == bits(NAN_B)
    assert largest(np.array([np.inf, -np.inf, 1.0]), 3) == np.inf  # inf + -inf is NaN: the scan decides
    assert largest(np.array([1e308, 1e308, -np.inf]), 3) == 1e308


FINITE_SPECIAL = [v for v in SPECIAL if v == v]


@SEEDED
@given(arrays(np.float64, (7, 5), elements=st.sampled_from(FINITE_SPECIAL) | st.floats(-1e6, 1e6)),
       st.lists(st.integers(-7, 6), min_size=1, max_size=9), st.data())
def test_weighted_rows_gathered_is_numpys_weighted_sum(table, rows, data):
    """Numpy's numbers (four rows, a plane's corners, take a straight-line path). A column whose products
    are all -0.0 sums to -0.0 here and to 0.0 in numpy, which starts an axis-0 sum from 0.0: equal numbers."""
    rows = np.array(rows, dtype=np.int64)
    n = rows.shape[0]
    weights = np.array(data.draw(st.lists(st.floats(0.0, 1.0) | st.just(-0.0), min_size=n, max_size=n)))
    out, products = np.zeros(table.shape[1]), np.zeros(n)
    with np.errstate(invalid="ignore", over="ignore"):  # inf * 0.0, 1e308 + 1e308
        expected = weighted_sum(weights, table[rows])
        weighted_rows_gathered(weights, table, rows, n, out, products)
        np.testing.assert_array_equal(out, expected)
        # a strided view of a 3-D table, as the SRV unit's means take it
        cube = np.repeat(table[:, None, :], 3, axis=1)
        weighted_rows_gathered(weights, cube[:, 1, :], rows, n, out, products)
    np.testing.assert_array_equal(out, expected)


def test_four_rows_are_summed_in_order_from_the_first_product():
    """((w0 r0 + w1 r1) + w2 r2) + w3 r3, as for any number of rows: a reordered sum, or one started
    from 0.0 (which turns a sum of -0.0 into 0.0), gives other bits."""
    table = np.array([[1e16, -0.0], [1.0, -0.0], [-1e16, -0.0], [1.0, -0.0]])
    out = np.zeros(2)
    weighted_rows_gathered(np.ones(4), table, np.arange(4), 4, out, np.zeros(4))
    assert out.tobytes() == np.array([1.0, -0.0]).tobytes()
    # and one column of them, as the kept row's refresh sums it (rvq.units.qlearning.q_row_after_learn_q)
    assert [bits(weighted_column_gathered(np.ones(4), table, np.arange(4), 4, k)) for k in (0, 1)] == \
        [bits(1.0), bits(-0.0)]


@SEEDED
@given(arrays(np.float64, (7, 5), elements=st.sampled_from(SPECIAL) | st.floats(-1e6, 1e6)),
       st.lists(st.integers(-7, 6), min_size=1, max_size=9), st.data())
def test_one_column_is_its_column_of_the_rows_to_the_bit(table, rows, data):
    rows = np.array(rows, dtype=np.int64)
    n = rows.shape[0]
    weights = np.array(data.draw(st.lists(st.floats(0.0, 1.0) | st.just(-0.0), min_size=n, max_size=n)))
    out = np.zeros(5)
    with np.errstate(invalid="ignore", over="ignore"):  # inf * 0.0, 1e308 + 1e308
        weighted_rows_gathered(weights, table, rows, n, out, np.zeros(n))
        columns = [weighted_column_gathered(weights, table, rows, n, k) for k in range(5)]
    assert np.array(columns).tobytes() == out.tobytes()


def test_four_products_are_summed_left_to_right_from_zero():
    """pairwise_sum's order for fewer than 8 terms: ((0.0 + p0) + p1) + p2) + p3. A reordered sum gives
    0.0 for the first, and a sum not started from 0.0 keeps the -0.0 of the second."""
    column = np.array([1e16, 1.0, -1e16, 1.0, -2.0])
    assert weighted_sum_gathered(np.ones(4), column, np.arange(4), 4, np.zeros(4)) == 1.0
    zero = weighted_sum_gathered(np.zeros(4), column, np.array([4, 4, 4, 4]), 4, np.zeros(4))
    assert bits(zero) == bits(0.0)


@SEEDED
@given(arrays(np.float64, 7, elements=st.sampled_from(SPECIAL) | st.floats(-1e6, 1e6)),
       st.lists(st.integers(-7, 6), min_size=1, max_size=9), st.data())
def test_weighted_sum_gathered_is_the_products_summed_pairwise(column, rows, data):
    """Any number of cells, four (a plane's corners, straight-line) among them: the products, summed
    as pairwise_sum sums them (numpy's order), to the bit, NaNs and signed zeros included."""
    rows = np.array(rows, dtype=np.int64)
    n = rows.shape[0]
    weights = np.array(data.draw(st.lists(st.floats(0.0, 1.0) | st.just(-0.0), min_size=n, max_size=n)))
    with np.errstate(invalid="ignore"):  # inf * 0.0
        products = weights * column[rows]
    assert bits(weighted_sum_gathered(weights, column, rows, n, np.zeros(n))) == bits(pairwise_sum(products, n))
