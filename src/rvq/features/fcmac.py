"""The fuzzy cerebellar model articulation controller (FCMAC), Section III.A.

The input box is cut into a grid of cells per dimension. Each cell owns a triangular
membership that is 1 at the cell centre and falls linearly to 0 at the neighbouring
centres; in n dimensions the membership is the product of the per-dimension triangles,
so a point excites the 2^n cells whose centres surround it (a multilinear interpolation).
With K tilings, tiling k is the same grid shifted by k/K of a cell along the hyperdiagonal,
and the point excites 2^n cells in each. Memberships are normalised to sum to 1 by default.

Indices: tiling 0 comes first and has exactly ``prod(cells)`` cells, indexed in C order,
so ``home(x)`` (the tiling-0 cell containing x: the paper's aggregated state X) is also a
feature index. Shifted tilings need one more cell per dimension to cover the box. When the
table would exceed ``max_table_size`` the indices are hashed into that many slots, so
storage does not grow with the product of cells.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from rvq.errors import ConfigError

_HASH_MULTIPLIERS = np.array(
    [0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0x27D4EB2F165667C5,
     0x85EBCA77C2B2AE63, 0xFF51AFD7ED558CCD, 0xC4CEB9FE1A85EC53, 0x94D049BB133111EB],
    dtype=np.uint64,
)


class FCMAC:
    """Sparse fuzzy features over the box ``[low, high]`` with ``cells`` per dimension.

    Args:
        low, high: the bounds of the input box, one entry per dimension (finite).
        cells: the number of cells per dimension (the paper's 9 x 5 over the field).
        tilings: the number of tilings K, offset by 1/K cell along the hyperdiagonal.
        normalise: divide memberships by K so that they sum to 1.
        max_table_size: above this many cells in total, indices are hashed into this many.
    """

    def __init__(
        self,
        low: Sequence[float],
        high: Sequence[float],
        cells: Sequence[int],
        tilings: int = 1,
        normalise: bool = True,
        max_table_size: int = 1 << 20,
    ) -> None:
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        self.cells = np.asarray(cells, dtype=np.int64)
        n = self.low.shape[0] if self.low.ndim == 1 else 0
        if not (self.low.ndim == 1 and self.high.shape == (n,) and self.cells.shape == (n,) and n > 0):
            shapes = ", ".join(str(list(np.shape(a))) for a in (low, high, cells))
            raise ConfigError(f"FCMAC needs low, high and cells as sequences of one non-zero length, got shapes {shapes}")
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise ConfigError("FCMAC bounds must be finite (give bounds for an unbounded observation space)")
        if np.any(self.high <= self.low):
            raise ConfigError(f"FCMAC needs low < high in every dimension, got low={list(low)} high={list(high)}")
        if np.any(self.cells < 1) or tilings < 1:
            raise ConfigError("FCMAC needs at least one cell per dimension and one tiling")
        self.n_dims = n
        self.tilings = int(tilings)
        self.normalise = bool(normalise)
        self.width = (self.high - self.low) / self.cells
        # tiling k: centres at low + (j + 0.5 - k/K) * width, j = 0 .. cells (k > 0) or cells - 1 (k = 0)
        self.tiling_sizes = [self.cells.copy()] + [self.cells + 1 for _ in range(1, self.tilings)]
        self.tiling_offsets = np.array([k / self.tilings for k in range(self.tilings)])
        counts = [int(np.prod(s)) for s in self.tiling_sizes]
        self.n_home_cells = counts[0]
        self.tiling_starts = np.cumsum([0] + counts[:-1]).astype(np.int64)
        exact = int(sum(counts))
        self.hashed = exact > max_table_size
        self.n_features = int(max_table_size) if self.hashed else exact
        self._strides = [np.array([int(np.prod(s[d + 1:])) for d in range(n)], dtype=np.int64) for s in self.tiling_sizes]
        self._corners = np.array(list(itertools.product((0, 1), repeat=n)), dtype=np.int64)  # (2^n, n)
        self.n_active = self.tilings * self._corners.shape[0]
        # plain-float copies for encode(): per-step numpy calls on a handful of numbers cost
        # far more than the arithmetic (numpy's product of up to 4 factors runs left to right,
        # as the loops there do, so both give the same bits)
        self._floats = not self.hashed and n <= 4
        self._low_f, self._high_f, self._width_f = self.low.tolist(), self.high.tolist(), self.width.tolist()
        self._cells_i = self.cells.tolist()
        self._corner_rows = [tuple(c) for c in self._corners.tolist()]
        self._tiling_plan = [
            (int(self.tiling_starts[k]), 0.5 - float(self.tiling_offsets[k]), self.tiling_sizes[k].tolist(),
             self._strides[k].tolist())
            for k in range(self.tilings)
        ]

    def __repr__(self) -> str:
        return (f"FCMAC(cells={self.cells.tolist()}, tilings={self.tilings}, n_features={self.n_features}"
                f"{', hashed' if self.hashed else ''})")

    def _index(self, tiling: int, coords: np.ndarray) -> np.ndarray:
        """Feature indices of integer cell coordinates (shape (..., n)) in one tiling."""
        if not self.hashed:
            return self.tiling_starts[tiling] + coords @ self._strides[tiling]
        key = coords.astype(np.uint64) * _HASH_MULTIPLIERS[np.arange(self.n_dims) % len(_HASH_MULTIPLIERS)]
        mixed = np.bitwise_xor.reduce(key, axis=-1) ^ np.uint64(tiling * 0x9E3779B1 + 1)
        mixed ^= mixed >> np.uint64(29)
        return (mixed % np.uint64(self.n_features)).astype(np.int64)

    def features(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """The active cells of ``x`` and their memberships: ``(indices, weights)``.

        Always ``tilings * 2^n`` entries (a weight may be 0 when x sits on a centre);
        weights are non-negative and sum to 1 (or to K without normalisation). Inputs
        outside the box are clamped to it.
        """
        x = np.clip(np.asarray(x, dtype=np.float64), self.low, self.high)
        indices = np.empty(self.n_active, dtype=np.int64)
        weights = np.empty(self.n_active, dtype=np.float64)
        per = self._corners.shape[0]
        for k in range(self.tilings):
            n_centres = self.tiling_sizes[k]
            # position in units of cells, relative to the first centre of this tiling
            u = (x - self.low) / self.width - (0.5 - self.tiling_offsets[k])
            u = np.clip(u, 0.0, n_centres - 1)
            base = np.minimum(np.floor(u).astype(np.int64), np.maximum(n_centres - 2, 0))
            frac = u - base
            coords = base + self._corners  # (2^n, n)
            dim_w = np.where(self._corners == 1, frac, 1.0 - frac)
            w = np.prod(dim_w, axis=1)
            # a dimension with a single centre has no second neighbour: its corner-1 cells get no weight
            single = n_centres == 1
            if np.any(single):
                w = np.where(np.any(self._corners[:, single] == 1, axis=1), 0.0, w)
                coords = np.minimum(coords, n_centres - 1)
            indices[k * per:(k + 1) * per] = self._index(k, coords)
            weights[k * per:(k + 1) * per] = w
        if self.normalise:
            weights /= self.tilings
        return indices, weights

    def encode(self, x: Sequence[float]) -> tuple[int, np.ndarray, np.ndarray]:
        """``(home(x), *features(x))`` in one pass: what an agent needs of each observation."""
        if not self._floats:
            return self.home(x), *self.features(x)
        clipped = [min(max(float(v), lo), hi) for v, lo, hi in zip(x, self._low_f, self._high_f, strict=True)]
        if not all(map(math.isfinite, clipped)):
            raise ConfigError(f"FCMAC input must be finite, got {list(x)!r}")
        cells = [(v - lo) / wd for v, lo, wd in zip(clipped, self._low_f, self._width_f)]
        home = 0
        for q, n_cells, stride in zip(cells, self._cells_i, self._tiling_plan[0][3]):
            home += min(int(q), n_cells - 1) * stride
        indices, weights = [], []
        for start, shift, sizes, strides in self._tiling_plan:
            bases, fracs = [], []
            for q, n_centres in zip(cells, sizes):
                u = min(max(q - shift, 0.0), float(n_centres - 1))
                b = min(math.floor(u), max(n_centres - 2, 0))
                bases.append(b)
                fracs.append(u - b)
            for corner in self._corner_rows:
                w = None
                index = start
                dead = False
                for c, b, f, n_centres, stride in zip(corner, bases, fracs, sizes, strides):
                    factor = f if c == 1 else 1.0 - f
                    w = factor if w is None else w * factor
                    if n_centres == 1:
                        dead |= c == 1  # no second neighbour along this dimension
                    else:
                        index += (b + c) * stride
                indices.append(index)
                weights.append(0.0 if dead else w)
        if self.normalise:
            weights = [w / self.tilings for w in weights]
        return home, np.array(indices, dtype=np.int64), np.array(weights, dtype=np.float64)

    def home(self, x: Sequence[float]) -> int:
        """The aggregated state X: the index of the tiling-0 cell that contains ``x``."""
        x = np.clip(np.asarray(x, dtype=np.float64), self.low, self.high)
        coords = np.minimum(((x - self.low) / self.width).astype(np.int64), self.cells - 1)
        return int(self._index(0, coords))

    def value(self, table: np.ndarray, x: Sequence[float]) -> np.ndarray | float:
        """The linear approximator p = sum_i w_i b_i(x) over ``table`` (rows are features)."""
        indices, weights = self.features(x)
        return weights @ table[indices]

    def cell_centre(self, index: int) -> np.ndarray:
        """The centre of a tiling-0 cell, for plots (not defined for hashed tables)."""
        if self.hashed or not 0 <= index < self.n_home_cells:
            raise ValueError(f"no tiling-0 cell with index {index}")
        coords = np.array(np.unravel_index(index, tuple(self.cells)))
        return self.low + (coords + 0.5) * self.width


def grid_cells(spec: int | Sequence[int], n_dims: int) -> tuple[int, ...]:
    """A grid given as one number for every dimension, or one number per dimension."""
    cells = (spec,) * n_dims if isinstance(spec, int) else tuple(spec)
    if len(cells) != n_dims:
        raise ConfigError(f"grid has {len(cells)} entries but the observation has {n_dims} dimensions")
    if any((not isinstance(c, int)) or c < 1 for c in cells):
        raise ConfigError(f"grid entries must be positive integers, got {list(cells)}")
    return cells


