"""The hashed FCMAC index in compiled code (the emulated twin of rvq.features.fcmac.hashed_index).

The readable rule hashes with Python's integers, masked to 64 bits, because numpy's
64-bit scalars warn on the overflow the hash relies on; here numba's unsigned 64-bit
integers wrap silently, to the same bits. The rest of the encoding,
rvq.features.fcmac.encode_into, is compiled as it is (rvq.fast.rules).
"""

from __future__ import annotations

import numpy as np

from rvq.fast.jit import leaf


@leaf
def hashed_index(multipliers, n_features, tiling, coords):
    mixed = np.uint64(0)
    for d in range(coords.shape[0]):
        mixed ^= np.uint64(coords[d]) * multipliers[d % multipliers.shape[0]]
    mixed ^= np.uint64(tiling * 0x9E3779B1 + 1)
    mixed ^= mixed >> np.uint64(29)
    return np.int64(mixed % np.uint64(n_features))
