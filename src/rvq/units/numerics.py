"""Arithmetic whose last bits must not depend on the machine or on the engine.

The agents' small weighted sums (FCMAC memberships times table rows) and Boltzmann
weights go through these functions instead of ``@`` and ``np.exp``. BLAS picks its
summation order and its use of fused multiply-adds by CPU, and numpy's vectorised
``exp`` (AVX-512 where the CPU has it) can differ from the C library's in the last bit;
either would make a seed's run differ from machine to machine, and would leave the
compiled engine (``rvq.fast``) nothing fixed to reproduce. Numpy's own reductions have one
order everywhere: pairwise summation along the contiguous axis, which for fewer than 8
terms is plain left-to-right addition.

The scalar functions below the line are *emulated* rules: the rules of rvq.units,
rvq.features and rvq.envs call them, here they are the library call the readable path
makes, and rvq.fast.numerics registers, for each, a compiled implementation that gives
the same bits (numba's own ``hypot``, ``sum`` and ``integers`` do not).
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


# --- emulated scalar rules (compiled twins: rvq.fast.numerics) ----------------------------


def hypot(x: float, y: float) -> float:
    """CPython's ``math.hypot`` (compiled: rvq.fast.numerics.hypot, CPython's algorithm)."""
    return math.hypot(x, y)


def pairwise_sum(values: np.ndarray, n: int) -> float:
    """``values[:n].sum()`` in numpy's pairwise order (compiled: rvq.fast.numerics.pairwise_sum)."""
    return float(values[:n].sum())


def draw_index(rng: np.random.Generator, n: int) -> int:
    """``rng.integers(n)`` (compiled: rvq.fast.numerics.draw_index, the same draw)."""
    return int(rng.integers(n))


def generator_at(generators, i: int) -> np.random.Generator:
    """``generators[i]``, for a rule stepping many environments, each with its own Generator.

    Compiled code cannot take a sequence of Generators: there ``generators`` is the table
    rvq.fast.numerics.generator_table makes of them, and rvq.fast.numerics.generator_at
    the same Generator rebuilt from it.
    """
    return generators[i]
