"""The FCMAC of Section III.A: memberships, tilings, hashing, the linear approximator."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rvq.errors import ConfigError
from rvq.features import FCMAC
from rvq.features.fcmac import encode_any_into, encode_plane_into

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)


@st.composite
def fcmacs(draw, max_tilings=6):
    n = draw(st.integers(1, 4))
    low = np.array([draw(st.floats(-10, 10)) for _ in range(n)])
    width = np.array([draw(st.floats(0.1, 10)) for _ in range(n)])
    cells = [draw(st.integers(1, 12)) for _ in range(n)]
    tilings = draw(st.integers(1, max_tilings))
    normalise = draw(st.booleans())
    return FCMAC(low, low + width, cells, tilings, normalise=normalise)


def points(f, data, outside=True):
    """A point in (or, with ``outside``, up to one box-width around) the FCMAC's box."""
    span = f.high - f.low
    pad = span if outside else 0.0 * span
    return np.array([data.draw(st.floats(float(lo - p), float(hi + p)))
                     for lo, hi, p in zip(f.low, f.high, pad)])


@SEEDED
@given(fcmacs(), st.data())
def test_weights_are_a_partition(f, data):
    x = points(f, data)
    idx, w = f.features(x)
    assert idx.shape == w.shape == (f.tilings * 2**f.n_dims,)
    assert np.all(w >= 0)
    assert w.sum() == pytest.approx(1.0 if f.normalise else float(f.tilings), rel=1e-9)
    assert np.all((idx >= 0) & (idx < f.n_features))
    # every tiling contributes one unit of membership (1/K when normalised)
    per = 2**f.n_dims
    for k in range(f.tilings):
        assert w[k * per:(k + 1) * per].sum() == pytest.approx(1 / f.tilings if f.normalise else 1.0, rel=1e-9)


@SEEDED
@given(fcmacs(max_tilings=1), st.data())
def test_peak_at_a_cell_centre_and_falls_away_from_it(f, data):
    index = data.draw(st.integers(0, f.n_home_cells - 1))
    coords = np.array(np.unravel_index(index, tuple(f.cells)))
    centre = f.cell_centre(index)
    np.testing.assert_allclose(centre, f.low + (coords + 0.5) * f.width)
    assert f.home(centre) == index

    def membership(x):
        idx, w = f.features(x)
        return w[idx == index].sum()

    assert membership(centre) == pytest.approx(1.0)
    # move toward the interior by t * |d_j| cells in each dimension that has a neighbour
    movable = f.cells >= 2
    assume(movable.any())
    d = np.array([data.draw(st.floats(0.0, 1.0)) for _ in range(f.n_dims)]) * movable
    assume(d.max() > 0.05)
    sign = np.where(coords < f.cells - 1, 1.0, -1.0)
    previous = 1.0
    for t in (0.1, 0.3, 0.6, 0.9):
        x = centre + t * d * sign * f.width
        got = membership(x)
        # a product of triangles: prod_j (1 - t |d_j|)
        assert got == pytest.approx(np.prod(1.0 - t * d), abs=1e-9)
        assert got < previous
        previous = got


@SEEDED
@given(fcmacs(), st.data())
def test_home_cell_contains_the_point(f, data):
    assume(not f.hashed)
    x = points(f, data)
    home = f.home(x)
    assert 0 <= home < f.n_home_cells
    clamped = np.clip(x, f.low, f.high)
    distance = np.abs(clamped - f.cell_centre(home))
    assert np.all(distance <= 0.5 * f.width * (1 + 1e-9) + 1e-12)


@settings(SEEDED, max_examples=200)
@given(fcmacs(), st.data())
def test_continuity(f, data):
    table = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1))).uniform(0.0, 1.0, f.n_features)
    x = points(f, data)
    step = np.array([data.draw(st.floats(-1e-6, 1e-6)) for _ in range(f.n_dims)]) * f.width
    p0, p1 = f.value(table, x), f.value(table, x + step)
    # each tiling is a multilinear interpolation of values in [0, 1]: its slope along
    # dimension j is at most 1 / width_j, so a tiny move changes p only a little
    bound = np.sum(np.abs(step) / f.width) * (1.0 if f.normalise else f.tilings)
    assert abs(p1 - p0) <= bound * (1 + 1e-6) + 1e-12


def test_hashed_storage_for_a_huge_grid():
    f = FCMAC([0.0] * 4, [1.0] * 4, [100] * 4, tilings=8)
    assert f.hashed
    assert f.n_features == 1 << 20  # the default max_table_size, not 100^4 * 8
    rng = np.random.default_rng(0)
    table = rng.uniform(size=f.n_features)
    for _ in range(20):
        x = rng.uniform(-0.2, 1.2, 4)
        idx, w = f.features(x)
        assert idx.shape == (8 * 16,)
        assert np.all((idx >= 0) & (idx < f.n_features))
        assert w.sum() == pytest.approx(1.0)
        assert np.all(w >= 0)
        assert len(np.unique(idx)) >= 120  # the hash spreads the 128 active cells
        assert 0.0 <= f.value(table, x) <= 1.0
    # the same point always gets the same cells
    x = np.array([0.3, 0.6, 0.1, 0.9])
    np.testing.assert_array_equal(f.features(x)[0], f.features(x)[0])


def test_hashing_respects_a_custom_table_size():
    f = FCMAC([0.0, 0.0], [1.0, 1.0], [50, 50], tilings=4, max_table_size=1000)
    assert f.hashed and f.n_features == 1000
    idx, w = f.features([0.25, 0.75])
    assert np.all((idx >= 0) & (idx < 1000))
    assert w.sum() == pytest.approx(1.0)
    small = FCMAC([0.0, 0.0], [1.0, 1.0], [5, 5], tilings=2, max_table_size=1000)
    assert not small.hashed and small.n_features == 25 + 36


def test_linear_approximator_one_dimension_two_cells():
    # box [0, 2], 2 cells: centres at 0.5 and 1.5, table values 1 and 3
    f = FCMAC([0.0], [2.0], [2])
    assert f.n_features == 2
    table = np.array([1.0, 3.0])
    # p = sum_i w_i b_i(x): linear between the centres, flat outside them
    assert f.value(table, [1.0]) == pytest.approx(2.0)  # 0.5 * 1 + 0.5 * 3
    assert f.value(table, [0.75]) == pytest.approx(1.5)  # 0.75 * 1 + 0.25 * 3
    assert f.value(table, [1.4]) == pytest.approx(2.8)  # 0.1 * 1 + 0.9 * 3
    assert f.value(table, [0.5]) == pytest.approx(1.0)
    assert f.value(table, [0.2]) == pytest.approx(1.0)
    assert f.value(table, [1.9]) == pytest.approx(3.0)
    assert f.value(table, [-5.0]) == pytest.approx(1.0)  # outside the box: clamped
    # a table with columns gives one value per column
    np.testing.assert_allclose(f.value(np.array([[1.0, 0.0], [3.0, 4.0]]), [0.75]), [1.5, 1.0])
    idx, w = f.features([0.75])
    assert dict(zip(idx.tolist(), w.tolist())) == pytest.approx({0: 0.75, 1: 0.25})


def test_tilings_are_offset_along_the_hyperdiagonal():
    # 1-D, 2 cells of width 1 over [0, 2], 2 tilings: tiling 1 centres at 0, 1, 2
    f = FCMAC([0.0], [2.0], [2], tilings=2)
    assert f.n_features == 2 + 3
    idx, w = f.features([1.0])
    got = {}
    for i, wi in zip(idx.tolist(), w.tolist()):
        got[i] = got.get(i, 0.0) + wi
    # tiling 0: halfway between centres 0.5 and 1.5; tiling 1: exactly on its centre 1 (index 2 + 1)
    # (the second corner of tiling 1, index 4, is present with weight 0)
    assert got == pytest.approx({0: 0.25, 1: 0.25, 3: 0.5, 4: 0.0})


@pytest.mark.parametrize(
    "low, high, cells",
    [
        ([0.0, 1.0], [1.0, 1.0], [3, 3]),  # low == high
        ([0.0, 2.0], [1.0, 1.0], [3, 3]),  # low > high
        ([0.0, -math.inf], [1.0, 1.0], [3, 3]),  # infinite bound
        ([0.0, 0.0], [1.0, math.inf], [3, 3]),
        ([0.0, math.nan], [1.0, 1.0], [3, 3]),
        ([0.0, 0.0], [1.0], [3, 3]),  # mismatched lengths
        ([0.0, 0.0], [1.0, 1.0], [3]),
        ([], [], []),
        ([0.0], [1.0], [0]),  # no cells
        (0.0, 1.0, 3),  # scalars instead of sequences
    ],
)
def test_bad_input_is_a_config_error(low, high, cells):
    with pytest.raises(ConfigError):
        FCMAC(low, high, cells)


def test_zero_tilings_is_a_config_error():
    with pytest.raises(ConfigError):
        FCMAC([0.0], [1.0], [3], tilings=0)


@SEEDED
@given(fcmacs(), st.data())
def test_encode_is_home_and_features_to_the_bit(f, data):
    """encode()'s plain-float loops give exactly the numpy path's numbers (agents use encode)."""
    x = points(f, data)
    home, indices, weights = f.encode(x)
    want_indices, want_weights = f.features(x)
    assert home == f.home(x)
    assert indices.dtype == np.int64 and weights.dtype == np.float64
    np.testing.assert_array_equal(indices, want_indices)
    assert weights.tobytes() == want_weights.tobytes()


def test_encode_rejects_a_non_finite_input():
    f = FCMAC([0.0, 0.0], [1.0, 1.0], [3, 3])
    with pytest.raises(ConfigError, match="finite"):
        f.encode([0.5, math.nan])


@st.composite
def plane_fcmacs(draw):
    """Two-dimensional FCMACs, single-cell dimensions (dead corners) and several tilings included."""
    low = np.array([draw(st.floats(-10, 10)) for _ in range(2)])
    width = np.array([draw(st.floats(0.1, 10)) for _ in range(2)])
    cells = [draw(st.integers(1, 12)) for _ in range(2)]
    return FCMAC(low, low + width, cells, draw(st.integers(1, 6)), normalise=draw(st.booleans()))


def plane_point(f, data):
    """A point around the box, or one on a tiling's centre or a cell's edge (where frac is 0 or 1)."""
    if data.draw(st.booleans()):
        return points(f, data)
    k = data.draw(st.integers(0, f.tilings - 1))
    at = [data.draw(st.integers(-1, int(c) + 1)) + data.draw(st.sampled_from([0.0, 0.5 - k / f.tilings]))
          for c in f.cells]
    return f.low + np.array(at) * f.width


def plane_encodings(f, x, plane, general):
    t, scratch = f.tables(), f.scratch()
    got = np.zeros(f.n_active, dtype=np.int64), np.zeros(f.n_active)
    want = np.zeros(f.n_active, dtype=np.int64), np.zeros(f.n_active)
    return plane(t, x, *got), got, general(t, x, scratch, *want), want


def assert_plane_is_general(f, x, plane=None, general=None):
    """The plane path's home cell, indices and weights (to the bit) are the general path's, float64 and float32 input."""
    for obs in (x, x.astype(np.float32)):
        home, got, want_home, want = plane_encodings(f, obs, plane or encode_plane_into, general or encode_any_into)
        assert home == want_home
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1].tobytes() == want[1].tobytes()


@SEEDED
@given(plane_fcmacs(), st.data())
def test_the_plane_encoding_is_the_general_one_to_the_bit(f, data):
    """encode_into's two-dimensional path (encode_plane_into) against its general loops."""
    assert_plane_is_general(f, plane_point(f, data))
