"""Tile coding (rvq.features.tiles) and the FCMAC's asymmetric offsets, worked by hand where it can be."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rvq.errors import ConfigError
from rvq.features import FCMAC
from rvq.features.hashing import HASH_MULTIPLIERS, hashed_index
from rvq.features.tiles import displacements, tiling_dims
from tests.features.test_fcmac import SEEDED, points


def tiles(low, high, cells, tilings, **kw):
    return FCMAC(low, high, cells, tilings, kind="tiles", **kw)


def test_a_point_in_three_asymmetric_tilings_worked_by_hand():
    # box [0, 4]^2, 4 x 4 tiles of width 1, K = 3 tilings: a tile is cut into 3 steps of 1/3.
    # displacements m(k, d) = k (2d + 1) mod 3: tiling 0 (0, 0), tiling 1 (1, 3 mod 3 = 0),
    # tiling 2 (2, 6 mod 3 = 0) -- with K = 3 dimension 1 is never displaced (3 divides 2d + 1 = 3:
    # why the book asks for K a power of 2).
    f = tiles([0.0, 0.0], [4.0, 4.0], [4, 4], 3)
    np.testing.assert_array_equal(displacements(3, 2, "asymmetric"), [[0, 0], [1, 0], [2, 0]])
    # sizes: tiling 0 is 4 x 4 = 16 tiles (indices 0..15); tilings 1 and 2 are displaced along
    # dimension 0 only, 5 x 4 = 20 tiles each (16..35, 36..55)
    assert f.n_features == 16 + 20 + 20 and f.n_active == 3
    # x = (1.5, 2.2): steps s = floor(3 x) = (floor(4.5), floor(6.6)) = (4, 6)
    # tiling 0: tile ((4 + 0) // 3, (6 + 0) // 3) = (1, 2) -> 1 * 4 + 2 = 6
    # tiling 1: tile ((4 + 1) // 3, (6 + 0) // 3) = (1, 2) -> 16 + 1 * 4 + 2 = 22
    # tiling 2: tile ((4 + 2) // 3, (6 + 0) // 3) = (2, 2) -> 36 + 2 * 4 + 2 = 46
    home, idx, w = f.encode([1.5, 2.2])
    assert home == 6 == f.home([1.5, 2.2])
    np.testing.assert_array_equal(idx, [6, 22, 46])
    np.testing.assert_array_equal(w, [1 / 3] * 3)  # normalised: Q(x, a) is the mean of the three tiles
    # x0 = 1.2: s0 = floor(3.6) = 3; tiling 2's tile along 0 is (3 + 2) // 3 = 1, not 2 (its edge is at 4/3)
    np.testing.assert_array_equal(f.features([1.2, 2.2])[0], [6, 22, 36 + 1 * 4 + 2])


def test_unnormalised_tiles_weigh_one_and_the_box_edges_clamp():
    f = tiles([0.0, 0.0], [4.0, 4.0], [4, 4], 3, normalise=False)
    idx, w = f.features([4.0, -7.0])  # the upper bound lies in the last tile; below low is low
    np.testing.assert_array_equal(w, [1.0, 1.0, 1.0])
    # s = (min(12, 11), 0) = (11, 0): tiling 0 (3, 0) -> 12, tiling 1 (4, 0) -> 16 + 16, tiling 2 (4, 0) -> 36 + 16
    np.testing.assert_array_equal(idx, [12, 32, 52])


def test_diagonal_tiles_shift_every_dimension_alike():
    np.testing.assert_array_equal(displacements(4, 3, "diagonal"), [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]])
    np.testing.assert_array_equal(displacements(8, 3, "asymmetric")[1:3], [[1, 3, 5], [2, 6, 2]])


def test_hashed_tiles_stay_in_memory_are_deterministic_and_collide_as_the_hash_says():
    memory = 7
    f = tiles([0.0] * 3, [1.0] * 3, [10, 10, 10], 4, max_table_size=memory)
    assert f.hashed and f.n_features == memory and f.n_active == 4
    rng = np.random.default_rng(0)
    shifts = f.tables().tile_shifts
    slots, cells = {}, set()
    for x in rng.uniform(-0.2, 1.2, size=(300, 3)):
        home, idx, w = f.encode(x)
        assert np.all((idx >= 0) & (idx < memory)) and home == idx[0]
        np.testing.assert_array_equal(f.encode(x.copy())[1], idx)  # the same point, the same slots
        steps = np.minimum((np.clip(x, 0.0, 1.0) * 10 * 4).astype(np.int64), 39)
        for k in range(4):
            coords = (steps + shifts[k]) // 4
            assert idx[k] == hashed_index(HASH_MULTIPLIERS, memory, k, coords)  # tiles3's hash of (tiling, tile)
            slots.setdefault(int(idx[k]), set()).add((k, *coords.tolist()))
            cells.add((k, *coords.tolist()))
    # many tiles, every slot used: tiles share slots, within a tiling too (two tiles of one tiling, one row)
    assert len(cells) > 10 * memory and len(slots) == memory
    assert any(len([c for c in s if c[0] == 0]) > 1 for s in slots.values())


def test_single_and_pair_groups_add_tilings_over_fewer_dimensions():
    f = tiles([0.0] * 3, [1.0] * 3, [4, 4, 4], 4, groups="pairs")
    assert f.tilings == f.n_active == 4 * (1 + 3 + 3)
    cuts = tiling_dims(4, 3, "pairs")
    np.testing.assert_array_equal(cuts[::4], [[1, 1, 1], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 0, 1],
                                              [0, 1, 1]])
    idx, w = f.features([0.3, 0.5, 0.9])
    np.testing.assert_array_equal(w, [1 / 28] * 28)
    # tiling 4 cuts dimension 0 alone: 4 tiles, after the joint 4^3 + 3 * 5^3 = 439; x0 = 0.3: s0 = floor(4.8) = 4,
    # its tile (4 + 0) // 4 = 1
    assert f.tiling_starts[4] == 64 + 3 * 125 and idx[4] == 439 + 1
    # moving x1 or x2 leaves the dimension-0 tilings' tiles where they were
    other = f.features([0.3, 0.1, 0.2])[0]
    np.testing.assert_array_equal(other[4:8], idx[4:8])
    assert np.any(other[:4] != idx[:4])
    assert tiles([0.0], [1.0], [4], 4, groups="single").tilings == 4  # one dimension: nothing to add


@SEEDED
@given(st.integers(1, 4), st.integers(1, 9), st.data())
def test_tiles_read_one_tile_per_tiling_inside_the_table(n, tilings, data):
    cells = [data.draw(st.integers(1, 6)) for _ in range(n)]
    f = tiles(-np.ones(n), np.arange(1, n + 1, dtype=float), cells, tilings)
    x = points(f, data)
    home, idx, w = f.encode(x)
    assert idx.shape == w.shape == (tilings,) and home == idx[0] < f.n_home_cells
    assert np.all((idx >= f.tiling_starts) & (idx < np.append(f.tiling_starts[1:], f.n_features)))
    assert w.sum() == pytest.approx(1.0)


def test_the_fcmac_with_asymmetric_offsets_worked_by_hand():
    # box [0, 2]^2, 2 x 2 cells of width 1, K = 4: offsets k (2d + 1) mod 4 / 4 of a cell:
    # tiling 1 (1/4, 3/4), tiling 2 (2/4, 2/4), tiling 3 (3/4, 1/4). At x = (0.5, 0.5), q = (0.5, 0.5)
    # and tiling k's position is u = q - (0.5 - offset) = offset: the two centres around it weigh
    # 1 - u and u per dimension, a corner the product (corners 00, 01, 10, 11)
    f = FCMAC([0.0, 0.0], [2.0, 2.0], [2, 2], 4, normalise=False, offsets="asymmetric")
    idx, w = f.features([0.5, 0.5])
    np.testing.assert_array_equal(w, [1.0, 0.0, 0.0, 0.0,  # tiling 0: on its centre (0, 0)
                                      0.75 * 0.25, 0.75 * 0.75, 0.25 * 0.25, 0.25 * 0.75,  # u = (1/4, 3/4)
                                      0.25, 0.25, 0.25, 0.25,  # u = (1/2, 1/2)
                                      0.25 * 0.75, 0.25 * 0.25, 0.75 * 0.75, 0.75 * 0.25])  # u = (3/4, 1/4)
    # tiling 0 has 2 x 2 centres (0..3); the others 3 x 3 (strides 3, 1) from 4, 13, 22: corners +0, +1, +3, +4
    np.testing.assert_array_equal(idx, [0, 1, 2, 3, 4, 5, 7, 8, 13, 14, 16, 17, 22, 23, 25, 26])
    diagonal = FCMAC([0.0, 0.0], [2.0, 2.0], [2, 2], 4, normalise=False)
    np.testing.assert_array_equal(diagonal.features([0.5, 0.5])[1][4:8], [0.5625, 0.1875, 0.1875, 0.0625])


def test_an_fcmac_dimension_left_unshifted_by_its_offsets_keeps_its_cells():
    # K = 3 in 2-D: 2d + 1 = 3 for d = 1, so no tiling shifts dimension 1, whose centres stay the home grid's
    f = FCMAC([0.0, 0.0], [3.0, 3.0], [3, 3], 3, offsets="asymmetric")
    np.testing.assert_array_equal(np.array(f.tiling_sizes), [[3, 3], [4, 3], [4, 3]])
    assert f.n_features == 9 + 12 + 12


def test_unknown_kinds_offsets_and_groups_are_refused():
    with pytest.raises(ConfigError, match="features must be one of fcmac, tiles"):
        FCMAC([0.0], [1.0], [2], kind="coarse")
    with pytest.raises(ConfigError, match="offsets must be one of diagonal, asymmetric"):
        FCMAC([0.0], [1.0], [2], offsets="random")
    with pytest.raises(ConfigError, match="need features = tiles"):
        FCMAC([0.0], [1.0], [2], groups="single")
    with pytest.raises(ConfigError, match="memory must be at least 1 slot"):
        FCMAC([0.0], [1.0], [2], max_table_size=0)
