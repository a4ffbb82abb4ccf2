"""The fuzzy cerebellar model articulation controller (FCMAC), Section III.A.

The input box is cut into a grid of cells per dimension. Each cell owns a triangular
membership that is 1 at the cell centre and falls linearly to 0 at the neighbouring
centres; in n dimensions the membership is the product of the per-dimension triangles,
so a point excites the 2^n cells whose centres surround it (a multilinear interpolation).
With K tilings, tiling k is the same grid shifted by k/K of a cell along the hyperdiagonal
(or asymmetrically, by k (2d + 1) mod K of K along dimension d: ``offsets``), and the point
excites 2^n cells in each. Memberships are normalised to sum to 1 by default. The same
class holds tile coding (``kind = "tiles"``, rvq.features.tiles), one binary tile per tiling,
over the same tables and layout, so everything downstream reads one kind of encoding.

Indices: tiling 0 comes first and has exactly ``prod(cells)`` cells, indexed in C order,
so ``home(x)`` (the tiling-0 cell containing x: the paper's aggregated state X) is also a
feature index. A shifted dimension needs one more cell to cover the box. When the
table would exceed ``max_table_size`` the indices are hashed into that many slots, so
storage does not grow with the product of cells.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rvq.errors import ConfigError
from rvq.features.hashing import HASH_MULTIPLIERS, hashed_index
from rvq.features.tiles import displacements, encode_tiles_into, tiling_dims
from rvq.rule import rule

FCMAC_KIND, TILES_KIND = 0, 1
"""FcmacTables.kind: triangular memberships over 2^n corners per tiling, or one binary tile per tiling."""
KINDS = ("fcmac", "tiles")

class FcmacTables(NamedTuple):
    """An FCMAC's constants as plain arrays and numbers (FCMAC.tables), what encode_into reads."""

    low: np.ndarray
    high: np.ndarray
    width: np.ndarray
    cells: np.ndarray
    tiling_sizes: np.ndarray
    """(tilings, n_dims) centres per dimension in each tiling."""
    tiling_offsets: np.ndarray
    """(tilings, n_dims) each tiling's shift per dimension, in cells."""
    tiling_starts: np.ndarray
    strides: np.ndarray
    """(tilings, n_dims) C-order strides of each tiling's cells."""
    corners: np.ndarray
    """(2^n_dims, n_dims) the 0/1 corner offsets."""
    corner_steps: np.ndarray
    """(tilings, 2^n_dims) each corner's index minus its base cell's, unhashed."""
    dead_corners: np.ndarray
    """(tilings, 2^n_dims) corners beyond a single-centre dimension: weight 0, clamped back."""
    hashed: bool
    n_features: int
    normalise: bool
    hash_multipliers: np.ndarray
    kind: int
    """FCMAC_KIND or TILES_KIND (rvq.features.tiles): which encoding :func:`encode_into` runs."""
    tile_steps: int
    """Tiles: a cell is cut into this many steps, the unit of ``tile_shifts`` (the tilings of a group)."""
    tile_shifts: np.ndarray
    """(tilings, n_dims) each tiling's displacement per dimension in steps (``tiling_offsets`` times tile_steps)."""
    tiling_cuts: np.ndarray
    """(tilings, n_dims) whether a tiling cuts each dimension (tiles over fewer dimensions leave the rest whole)."""


class FcmacScratch(NamedTuple):
    """Per-dimension temporaries of one encoding."""

    cells_from_low: np.ndarray
    base: np.ndarray
    frac: np.ndarray
    rest: np.ndarray
    coords: np.ndarray


MAX_ACTIVE_CELLS = 4096
"""The most cells one observation excites (tilings x 2^n for the FCMAC over n dimensions, the tilings for
tiles): each step reads and writes them all, so an FCMAC over many dimensions is refused, not built
(tiles, one cell per tiling, take any number of dimensions)."""


class FCMAC:
    """Sparse fuzzy features over the box ``[low, high]`` with ``cells`` per dimension.

    Args:
        low, high: the bounds of the input box, one entry per dimension (finite).
        cells: the number of cells per dimension (the paper's 9 x 5 over the field).
        tilings: the number of tilings K, offset by 1/K cell along the hyperdiagonal.
        normalise: divide memberships by K so that they sum to 1.
        max_table_size: above this many cells in total, indices are hashed into this many.
        kind: ``fcmac`` (triangular memberships, 2^n active cells per tiling) or ``tiles``
            (binary tile coding, one active tile per tiling: rvq.features.tiles).
        offsets: tiling k's shift along dimension d, in 1/K of a cell: ``diagonal`` k (the
            hyperdiagonal), ``asymmetric`` k (2d + 1) mod K (tile coding's displacements);
            ``auto``: diagonal for the FCMAC, asymmetric for tiles.
        groups: tiles only: ``joint`` (every tiling cuts every dimension), ``single`` (K more
            tilings over each dimension alone), ``pairs`` (and K over each pair of dimensions).

    With tiles, ``tilings`` is then the number of all the tilings (K times the groups).
    """

    def __init__(
        self,
        low: Sequence[float],
        high: Sequence[float],
        cells: Sequence[int],
        tilings: int = 1,
        normalise: bool = True,
        max_table_size: int = 1 << 20,
        kind: str = "fcmac",
        offsets: str = "auto",
        groups: str = "joint",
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
            raise ConfigError(f"FCMAC needs low < high in every dimension, got low={self.low.tolist()} "
                              f"high={self.high.tolist()}")
        if np.any(self.cells < 1) or tilings < 1:
            raise ConfigError("FCMAC needs at least one cell per dimension and one tiling")
        if kind not in KINDS:
            raise ConfigError(f"features must be one of {', '.join(KINDS)}, got {kind!r}")
        if kind == "fcmac" and groups != "joint":
            raise ConfigError(f"tile groups {groups!r} need features = tiles: an FCMAC tiling over fewer "
                              "dimensions would still excite 2^n cells")
        if max_table_size < 1:
            raise ConfigError(f"the table's memory must be at least 1 slot, got {max_table_size}")
        self.n_dims = n
        if offsets == "auto":
            offsets = "asymmetric" if kind == "tiles" else "diagonal"
        self.kind, self.offsets, self.groups = kind, offsets, groups
        self.tile_steps = int(tilings)
        corners_per_tiling = 2 ** n if kind == "fcmac" else 1
        if int(tilings) * corners_per_tiling > MAX_ACTIVE_CELLS:
            raise ConfigError(f"{tilings} tilings x {corners_per_tiling} cells each would excite "
                              f"{int(tilings) * corners_per_tiling} cells per step, more than {MAX_ACTIVE_CELLS} "
                              f"(MAX_ACTIVE_CELLS): set fewer tilings{', or features = tiles' if kind == 'fcmac' else ''}")
        subsets = 1 + (n if groups != "joint" and n > 1 else 0) + (n * (n - 1) // 2 if groups == "pairs" and n > 2 else 0)
        if int(tilings) * subsets > MAX_ACTIVE_CELLS:
            raise ConfigError(f"tile groups {groups!r} over {n} dimensions make {int(tilings) * subsets} tilings, more "
                              f"than {MAX_ACTIVE_CELLS} (MAX_ACTIVE_CELLS): set tile_groups = 'joint' or fewer tilings")
        cuts = tiling_dims(self.tile_steps, n, groups)
        self.tilings = cuts.shape[0]
        self._cuts = cuts
        self._shifts = np.tile(displacements(self.tile_steps, n, offsets), (self.tilings // self.tile_steps, 1))
        self.normalise = bool(normalise)
        self.width = (self.high - self.low) / self.cells
        # FCMAC tiling k: centres at low + (j + 0.5 - offset) * width, j = 0 .. cells (shifted) or cells - 1;
        # tiles: a displaced dimension needs one tile more, a dimension left whole is one tile
        self.tiling_sizes = [np.where(cut, self.cells + (shift > 0), 1) for cut, shift in zip(cuts, self._shifts)]
        self.tiling_offsets = self._shifts / self.tile_steps
        counts = [math.prod(int(v) for v in s) for s in self.tiling_sizes]  # Python ints: no int64 overflow
        self.n_home_cells = counts[0]
        self.tiling_starts = np.cumsum([0] + counts[:-1]).astype(np.int64)
        exact = int(sum(counts))
        self.hashed = exact > max_table_size
        self.n_features = int(max_table_size) if self.hashed else exact
        self._strides = [np.array([int(np.prod(s[d + 1:])) for d in range(n)], dtype=np.int64) for s in self.tiling_sizes]
        # (2^n, n) an FCMAC tiling's corners; a tile is a tiling of one corner, at 0
        corners = itertools.product((0, 1), repeat=n) if kind == "fcmac" else [(0,) * n]
        self._corners = np.array(list(corners), dtype=np.int64)
        self.n_active = self.tilings * self._corners.shape[0]
        self._tables: FcmacTables | None = None
        self._scratch: FcmacScratch | None = None

    def __repr__(self) -> str:
        return (f"FCMAC(cells={self.cells.tolist()}, tilings={self.tilings}, n_features={self.n_features}"
                f"{', hashed' if self.hashed else ''}{', tiles' if self.kind == 'tiles' else ''})")

    def tables(self) -> FcmacTables:
        """The encoding's constants as plain arrays, what :func:`encode_into` reads (a fresh copy)."""
        sizes = np.array(self.tiling_sizes, dtype=np.int64).reshape(self.tilings, self.n_dims)
        strides = np.array(self._strides, dtype=np.int64).reshape(self.tilings, self.n_dims)
        corners = np.ascontiguousarray(self._corners, dtype=np.int64)
        single = sizes == 1
        # a single-centre dimension clamps its corner-1 cell back to 0: no step along it
        corner_steps = np.array([[int(np.sum(c * strides[k] * ~single[k])) for c in corners]
                                 for k in range(self.tilings)], dtype=np.int64).reshape(self.tilings, -1)
        dead = np.array([[bool(np.any(c[single[k]] == 1)) for c in corners] for k in range(self.tilings)],
                        dtype=np.bool_).reshape(self.tilings, -1)
        return FcmacTables(
            low=self.low.copy(), high=self.high.copy(), width=self.width.copy(), cells=self.cells.copy(),
            tiling_sizes=sizes, tiling_offsets=np.array(self.tiling_offsets, dtype=np.float64).reshape(self.tilings, -1),
            tiling_starts=np.asarray(self.tiling_starts, dtype=np.int64), strides=strides, corners=corners,
            corner_steps=corner_steps, dead_corners=dead, hashed=bool(self.hashed), n_features=int(self.n_features),
            normalise=bool(self.normalise), hash_multipliers=HASH_MULTIPLIERS.copy(), kind=KINDS.index(self.kind),
            tile_steps=self.tile_steps, tile_shifts=np.array(self._shifts, dtype=np.int64).reshape(self.tilings, -1),
            tiling_cuts=np.array(self._cuts, dtype=np.bool_).reshape(self.tilings, -1),
        )

    def scratch(self) -> FcmacScratch:
        """Buffers for one encoding's per-dimension temporaries."""
        n = self.n_dims
        return FcmacScratch(np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n),
                            np.zeros(n, dtype=np.int64))

    def features(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """The active cells of ``x`` and their memberships: ``(indices, weights)``.

        Always ``tilings * 2^n`` entries (a weight may be 0 when x sits on a centre);
        weights are non-negative and sum to 1 (or to K without normalisation). Inputs
        outside the box are clamped to it.
        """
        return self.encode(x)[1:]

    def encode(self, x: Sequence[float]) -> tuple[int, np.ndarray, np.ndarray]:
        """``(home(x), *features(x))`` in one pass: what an agent needs of each observation."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.n_dims,) or not np.all(np.isfinite(x)):
            raise ConfigError(f"FCMAC input must be {self.n_dims} finite numbers, got {x.tolist()!r}")
        if self._tables is None:
            self._tables, self._scratch = self.tables(), self.scratch()
        indices = np.empty(self.n_active, dtype=np.int64)
        weights = np.empty(self.n_active, dtype=np.float64)
        home = encode_into(self._tables, x, self._scratch, indices, weights)
        return int(home), indices, weights

    def home(self, x: Sequence[float]) -> int:
        """The aggregated state X: the index of the tiling-0 cell that contains ``x``."""
        return self.encode(x)[0]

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


# --- the encoding, one rule for the readable path and the compiled engine (rvq.compiled.rules) ---


@rule
def encode_into(t: FcmacTables, obs: np.ndarray, scratch: FcmacScratch, indices: np.ndarray,
                weights: np.ndarray) -> int:
    """FCMAC memberships of ``obs`` into ``indices`` and ``weights``; returns home(obs).

    Per tiling k and dimension d, the position in cells from the first centre is
    ``u = (x - low) / width - (0.5 - k / K)``, clamped to the centres; the two centres
    around it get memberships ``1 - frac`` and ``frac`` (triangles), and a cell's
    membership is the product over dimensions. Inputs outside the box are clamped to it.
    Tiles (``t.kind``) are rvq.features.tiles.encode_tiles_into's.
    """
    if t.kind == TILES_KIND:
        return encode_tiles_into(t, obs, scratch, indices, weights)
    if scratch.cells_from_low.shape[0] == 2 and not t.hashed:
        return encode_plane_into(t, obs, indices, weights)
    return encode_any_into(t, obs, scratch, indices, weights)


@rule
def encode_any_into(t: FcmacTables, obs: np.ndarray, scratch: FcmacScratch, indices: np.ndarray,
                    weights: np.ndarray) -> int:
    """:func:`encode_into` for any number of dimensions, hashed or not (the general loops)."""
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
        first = t.tiling_starts[k]
        for d in range(n):
            centres = t.tiling_sizes[k, d]
            u = min(max(q[d] - (0.5 - t.tiling_offsets[k, d]), 0.0), np.float64(centres - 1))
            base[d] = min(np.int64(np.floor(u)), max(centres - 2, 0))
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
    if t.normalise and tilings > 1:  # x / 1 is x: one tiling needs none of these divisions
        for i in range(tilings * per):
            weights[i] /= tilings
    return home


@rule
def encode_plane_into(t: FcmacTables, obs: np.ndarray, indices: np.ndarray, weights: np.ndarray) -> int:
    """:func:`encode_into` of a two-dimensional input into an unhashed table, to the same bits.

    The same arithmetic with the two dimensions written out and kept in locals: in compiled
    code the general loops ran over the scratch arrays and the corner tables, and the
    encoding of each observation was about a tenth of a navigation step. Corner c is
    ``(c // 2, c % 2)`` (FCMAC's corners, itertools.product order); a corner's membership
    ``(1.0 * a) * b`` is ``a * b`` exactly.
    """
    x0 = min(max(np.float64(obs[0]), t.low[0]), t.high[0])
    x1 = min(max(np.float64(obs[1]), t.low[1]), t.high[1])
    q0 = (x0 - t.low[0]) / t.width[0]
    q1 = (x1 - t.low[1]) / t.width[1]
    home = min(np.int64(q0), t.cells[0] - 1) * t.strides[0, 0] + min(np.int64(q1), t.cells[1] - 1) * t.strides[0, 1]
    tilings = t.tiling_sizes.shape[0]
    for k in range(tilings):
        centres0, centres1 = t.tiling_sizes[k, 0], t.tiling_sizes[k, 1]
        u0 = min(max(q0 - (0.5 - t.tiling_offsets[k, 0]), 0.0), np.float64(centres0 - 1))
        u1 = min(max(q1 - (0.5 - t.tiling_offsets[k, 1]), 0.0), np.float64(centres1 - 1))
        base0 = min(np.int64(np.floor(u0)), max(centres0 - 2, 0))
        base1 = min(np.int64(np.floor(u1)), max(centres1 - 2, 0))
        frac0, frac1 = u0 - base0, u1 - base1
        rest0, rest1 = 1.0 - frac0, 1.0 - frac1
        first = t.tiling_starts[k] + base0 * t.strides[k, 0] + base1 * t.strides[k, 1]
        i = 4 * k
        weights[i] = 0.0 if t.dead_corners[k, 0] else rest0 * rest1
        weights[i + 1] = 0.0 if t.dead_corners[k, 1] else rest0 * frac1
        weights[i + 2] = 0.0 if t.dead_corners[k, 2] else frac0 * rest1
        weights[i + 3] = 0.0 if t.dead_corners[k, 3] else frac0 * frac1
        for c in range(4):
            indices[i + c] = first + t.corner_steps[k, c]
    if t.normalise and tilings > 1:
        for i in range(tilings * 4):
            weights[i] /= tilings
    return home


def grid_cells(spec: int | Sequence[int], n_dims: int) -> tuple[int, ...]:
    """A grid given as one number for every dimension (or a list of that one), or one number per dimension."""
    cells = (spec,) * n_dims if isinstance(spec, int) else tuple(spec)
    if len(cells) == 1:
        cells = cells * n_dims
    if len(cells) != n_dims:
        raise ConfigError(f"grid has {len(cells)} entries but the observation has {n_dims} dimensions: set grid "
                          f"to one number for every dimension (grid = {cells[0]}) or to {n_dims} numbers")
    if any((not isinstance(c, int)) or c < 1 for c in cells):
        raise ConfigError(f"grid entries must be positive integers, got {list(cells)}")
    return cells


