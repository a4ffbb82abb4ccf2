"""Weighted sums and exponentials whose last bits do not depend on the machine.

The agents' small weighted sums (FCMAC memberships times table rows) and Boltzmann
weights go through these two functions instead of ``@`` and ``np.exp``. BLAS picks its
summation order and its use of fused multiply-adds by CPU, and numpy's vectorised
``exp`` (AVX-512 where the CPU has it) can differ from the C library's in the last bit;
either would make a seed's run differ from machine to machine, and would leave the
compiled engine (``rvq.fast``) nothing fixed to reproduce. Numpy's own reductions have one
order everywhere: pairwise summation along the contiguous axis, which for fewer than 8
terms is plain left-to-right addition.
"""

from __future__ import annotations

import math

import numpy as np

_libm_exp = np.frompyfunc(math.exp, 1, 1)


def weighted_sum(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """sum_i weights[i] * values[i] over the first axis of ``values`` (1-D, or 2-D rows)."""
    if values.ndim == 1:
        return (weights * values).sum()
    return (weights[:, None] * values).sum(axis=0)


def exp(values: np.ndarray) -> np.ndarray:
    """e ** values element by element, by the C library's exp (the one math.exp calls)."""
    return _libm_exp(values).astype(np.float64)
