"""FCMAC features (rvq.features.fcmac.FCMAC.features and .home) as numba kernels.

The kernels read an :class:`FcmacTables` built from the reference FCMAC object, so both
see the same widths, offsets, strides and hash constants, and write into caller-owned
buffers: a step must not allocate.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.fast.jit import helper, leaf
from rvq.features.fcmac import _HASH_MULTIPLIERS, FCMAC


class FcmacTables(NamedTuple):
    low: np.ndarray
    high: np.ndarray
    width: np.ndarray
    cells: np.ndarray
    tiling_sizes: np.ndarray
    """(tilings, n_dims) centres per dimension in each tiling."""
    tiling_offsets: np.ndarray
    tiling_starts: np.ndarray
    strides: np.ndarray
    """(tilings, n_dims) C-order strides of each tiling's cells."""
    corners: np.ndarray
    """(2^n_dims, n_dims) the 0/1 corner offsets, in the reference's order."""
    corner_steps: np.ndarray
    """(tilings, 2^n_dims) each corner's index minus its base cell's, unhashed."""
    dead_corners: np.ndarray
    """(tilings, 2^n_dims) corners beyond a single-centre dimension: weight 0, clamped back."""
    hashed: bool
    n_features: int
    normalise: bool
    hash_multipliers: np.ndarray


class FcmacScratch(NamedTuple):
    """Per-dimension temporaries of one encoding."""

    cells_from_low: np.ndarray
    base: np.ndarray
    frac: np.ndarray
    rest: np.ndarray
    coords: np.ndarray


def fcmac_tables(fcmac: FCMAC) -> FcmacTables:
    sizes = np.array(fcmac.tiling_sizes, dtype=np.int64).reshape(fcmac.tilings, fcmac.n_dims)
    strides = np.array(fcmac._strides, dtype=np.int64).reshape(fcmac.tilings, fcmac.n_dims)
    corners = np.ascontiguousarray(fcmac._corners, dtype=np.int64)
    single = sizes == 1
    # a single-centre dimension clamps its corner-1 cell back to 0: no step along it
    corner_steps = np.array([[int(np.sum(c * strides[k] * ~single[k])) for c in corners] for k in range(fcmac.tilings)],
                            dtype=np.int64).reshape(fcmac.tilings, -1)
    dead = np.array([[bool(np.any(c[single[k]] == 1)) for c in corners] for k in range(fcmac.tilings)],
                    dtype=np.bool_).reshape(fcmac.tilings, -1)
    return FcmacTables(
        low=fcmac.low.copy(), high=fcmac.high.copy(), width=fcmac.width.copy(), cells=fcmac.cells.copy(),
        tiling_sizes=sizes, tiling_offsets=np.asarray(fcmac.tiling_offsets, dtype=np.float64),
        tiling_starts=np.asarray(fcmac.tiling_starts, dtype=np.int64), strides=strides, corners=corners,
        corner_steps=corner_steps, dead_corners=dead, hashed=bool(fcmac.hashed),
        n_features=int(fcmac.n_features), normalise=bool(fcmac.normalise), hash_multipliers=_HASH_MULTIPLIERS.copy(),
    )


def fcmac_scratch(fcmac: FCMAC) -> FcmacScratch:
    n = fcmac.n_dims
    return FcmacScratch(np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64))


@leaf
def hashed_index(multipliers, n_features, tiling, coords):
    """FCMAC._index of a hashed table, for one cell's integer coordinates."""
    mixed = np.uint64(0)
    for d in range(coords.shape[0]):
        mixed ^= np.uint64(coords[d]) * multipliers[d % multipliers.shape[0]]
    mixed ^= np.uint64(tiling * 0x9E3779B1 + 1)
    mixed ^= mixed >> np.uint64(29)
    return np.int64(mixed % np.uint64(n_features))


@helper
def encode(t, obs, scratch, indices, weights):
    """FCMAC.features(obs) into ``indices`` and ``weights``; returns FCMAC.home(obs).

    Both start from the clipped input's distance from ``low`` in cells, ``(x - low) /
    width``, which the reference computes alike in each; here it is computed once.
    """
    q, base, frac, rest, coords = scratch.cells_from_low, scratch.base, scratch.frac, scratch.rest, scratch.coords
    n = q.shape[0]
    home = 0
    for d in range(n):
        x = min(max(np.float64(obs[d]), t.low[d]), t.high[d])
        q[d] = (x - t.low[d]) / t.width[d]
        coords[d] = min(np.int64(q[d]), t.cells[d] - 1)
        home += coords[d] * t.strides[0, d]
    if t.hashed:
        home = hashed_index(t.hash_multipliers, t.n_features, 0, coords)
    tilings = t.tiling_sizes.shape[0]
    per = t.corners.shape[0]
    for k in range(tilings):
        # position in units of cells, relative to the first centre of this tiling
        shift = 0.5 - t.tiling_offsets[k]
        first = t.tiling_starts[k]
        for d in range(n):
            centres = t.tiling_sizes[k, d]
            u = min(max(q[d] - shift, 0.0), np.float64(centres - 1))
            base[d] = min(np.int64(math.floor(u)), max(centres - 2, 0))
            frac[d] = u - base[d]
            rest[d] = 1.0 - frac[d]
            first += base[d] * t.strides[k, d]
        for c in range(per):
            w = 1.0
            for d in range(n):
                w *= frac[d] if t.corners[c, d] == 1 else rest[d]
            i = k * per + c
            weights[i] = 0.0 if t.dead_corners[k, c] else w
            if not t.hashed:
                indices[i] = first + t.corner_steps[k, c]
                continue
            for d in range(n):
                coords[d] = base[d] + t.corners[c, d]
                if t.tiling_sizes[k, d] == 1:
                    coords[d] = 0
            indices[i] = hashed_index(t.hash_multipliers, t.n_features, k, coords)
    if t.normalise:
        for i in range(tilings * per):
            weights[i] /= tilings
    return home
