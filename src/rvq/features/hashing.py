"""Hashing a tiling's integer cell coordinates into a fixed memory (collisions allowed).

Both encodings (the FCMAC, rvq.features.fcmac, and tile coding, rvq.features.tiles) hash
with this one function when their exact table would exceed its memory, as Sutton's
tiles3 does: a slot may serve several cells, whose values then share it.
"""

from __future__ import annotations

import numpy as np

HASH_MULTIPLIERS = np.array(
    [0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0x27D4EB2F165667C5,
     0x85EBCA77C2B2AE63, 0xFF51AFD7ED558CCD, 0xC4CEB9FE1A85EC53, 0x94D049BB133111EB],
    dtype=np.uint64,
)
"""Odd 64-bit constants that spread a hashed table's cell coordinates over its slots."""


def hashed_index(multipliers: np.ndarray, n_features: int, tiling: int, coords: np.ndarray) -> int:
    """The slot of a hashed table's cell at integer ``coords`` in ``tiling``.

    Emulated: Python's integers here, and in compiled code rvq.compiled.numerics.hashed_index,
    the same arithmetic on 64-bit unsigned integers (numpy's would warn on the overflow
    that the hash relies on).
    """
    mask = (1 << 64) - 1
    mixed = 0
    for d in range(coords.shape[0]):
        mixed ^= (int(coords[d]) * int(multipliers[d % multipliers.shape[0]])) & mask
    mixed ^= (tiling * 0x9E3779B1 + 1) & mask
    mixed ^= mixed >> 29
    return mixed % int(n_features)
