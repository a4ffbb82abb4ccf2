"""Tile coding (Sutton & Barto 2nd ed., section 9.5.4; Sutton's tiles3): binary tiles, one per tiling.

The box is cut into ``cells`` tiles per dimension, and with K tilings, tiling k is the same
grid displaced along dimension d by ``m(k, d) / K`` of a tile: ``m = k (2d + 1) mod K`` for
the asymmetric displacements (1, 3, 5, ...) the book recommends, or ``m = k`` along the
hyperdiagonal. A point excites one tile per tiling, so a step reads K entries whatever the
number of dimensions (an FCMAC reads 2^n per tiling). As in tiles3, the point is first
quantised to 1/K of a tile, ``s = floor(K (x - low) / width)``, and its tile in tiling k is
``(s + m(k, d)) // K``: integer arithmetic, so the tile boundaries of every tiling are the
same numbers on both engines.

Tilings over fewer dimensions (``groups``): beside the tilings over every dimension, K tilings
over each single dimension (``single``), or over each pair too (``pairs``), with the same
displacements over the dimensions they cut; a dimension a tiling does not cut is one tile.

The encoding shares the FCMAC's tables (rvq.features.fcmac.FcmacTables, ``kind`` 1) and its
layout: tiling 0 first, ``prod(cells)`` tiles in C order, so home(x) is tiling 0's tile; a
displaced dimension needs one tile more. Memberships are 1 per active tile, or 1 / (number
of tilings) normalised: Q(x, a) = sum_i b_i Q_i(a) is then the mean of the active tiles' values.
"""

from __future__ import annotations

import itertools

import numpy as np

from rvq.errors import ConfigError
from rvq.features.hashing import hashed_index
from rvq.rule import rule

OFFSETS = ("diagonal", "asymmetric")
GROUPS = ("joint", "single", "pairs")


def displacements(tilings: int, n_dims: int, offsets: str) -> np.ndarray:
    """(tilings, n_dims) each tiling's displacement per dimension, in 1 / tilings of a cell, in [0, tilings)."""
    if offsets not in OFFSETS:
        raise ConfigError(f"offsets must be one of {', '.join(OFFSETS)}, got {offsets!r}")
    k = np.arange(tilings, dtype=np.int64)[:, None]
    odd = 2 * np.arange(n_dims, dtype=np.int64)[None, :] + 1
    return (k * odd) % tilings if offsets == "asymmetric" else np.repeat(k, n_dims, axis=1)


def tiling_dims(tilings: int, n_dims: int, groups: str) -> np.ndarray:
    """(all tilings, n_dims) which dimensions each tiling cuts: ``tilings`` joint ones first, then each group's."""
    if groups not in GROUPS:
        raise ConfigError(f"tile groups must be one of {', '.join(GROUPS)}, got {groups!r}")
    subsets = [tuple(range(n_dims))]
    if groups != "joint" and n_dims > 1:
        subsets += [(d,) for d in range(n_dims)]
    if groups == "pairs" and n_dims > 2:
        subsets += list(itertools.combinations(range(n_dims), 2))
    cut = np.zeros((len(subsets) * tilings, n_dims), dtype=np.bool_)
    for g, dims in enumerate(subsets):
        cut[g * tilings:(g + 1) * tilings, list(dims)] = True
    return cut


@rule(reach="called")
def encode_tiles_into(t, obs, scratch, indices, weights):
    """The tiles of ``obs``, one per tiling, into ``indices``; ``weights`` 1 or 1 / tilings; returns home(obs).

    ``t`` is an rvq.features.fcmac.FcmacTables of kind 1 (rvq.features.fcmac.encode_into
    calls this). Inputs outside the box are clamped to it; the upper bound lies in the last tile.
    """
    steps, coords = scratch.base, scratch.coords
    n = steps.shape[0]
    per = t.tile_steps  # K: a cell is cut into K steps, the displacements' unit
    for d in range(n):
        x = min(max(np.float64(obs[d]), t.low[d]), t.high[d])
        steps[d] = min(np.int64((x - t.low[d]) / t.width[d] * per), t.cells[d] * per - 1)
    total = t.tiling_sizes.shape[0]
    w = 1.0 / total if t.normalise else 1.0
    for k in range(total):
        index = t.tiling_starts[k]
        for d in range(n):
            coords[d] = (steps[d] + t.tile_shifts[k, d]) // per if t.tiling_cuts[k, d] else 0
            index += coords[d] * t.strides[k, d]
        indices[k] = hashed_index(t.hash_multipliers, t.n_features, k, coords) if t.hashed else index
        weights[k] = w
    return indices[0]
