"""Arithmetic whose last bits must not depend on the machine or on the engine.

The agents' small weighted sums (FCMAC memberships times table rows) and Boltzmann
weights go through these functions instead of ``@`` and ``np.exp``. BLAS picks its
summation order and its use of fused multiply-adds by CPU, and numpy's vectorised
``exp`` (AVX-512 where the CPU has it) can differ from the C library's in the last bit;
either would make a seed's run differ from machine to machine, and would leave the
compiled engine (``rvq.compiled``) nothing fixed to reproduce. Numpy's own reductions have one
order everywhere: pairwise summation along the contiguous axis, which for fewer than 8
terms is plain left-to-right addition.

The scalar functions in the first section are *emulated* rules: the rules of rvq.units,
rvq.features and rvq.envs call them, here they are the library call the readable path
makes, and rvq.compiled.numerics registers, for each, a compiled implementation that gives
the same bits (numba's own ``hypot`` and ``integers`` do not). Numpy's summation order is
not emulated but written out (:func:`pairwise_sum`), so both paths run the same code.
"""

from __future__ import annotations

import math

import numpy as np

from rvq.rule import rule

_libm_exp = np.frompyfunc(math.exp, 1, 1)


def weighted_sum(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """sum_i weights[i] * values[i] over the first axis of ``values`` (1-D, or 2-D rows)."""
    if values.ndim == 1:
        return (weights * values).sum()
    return (weights[:, None] * values).sum(axis=0)


def exp(values: np.ndarray) -> np.ndarray:
    """e ** values element by element, by the C library's exp (the one math.exp calls)."""
    return _libm_exp(values).astype(np.float64)


# --- emulated scalar rules (compiled twins: rvq.compiled.numerics) ----------------------------


def hypot(x: float, y: float) -> float:
    """CPython's ``math.hypot`` (compiled: rvq.compiled.numerics.hypot, CPython's algorithm)."""
    return math.hypot(x, y)


def draw_index(rng: np.random.Generator, n: int) -> int:
    """``rng.integers(n)`` (compiled: rvq.compiled.numerics.draw_index, the same draw)."""
    return int(rng.integers(n))


# --- loops over the few active features (one source for both paths) ---------------------


@rule
def copy_into(target: np.ndarray, source: np.ndarray, n: int) -> None:
    """``target[:n] = source[:n]`` (a compiled slice assignment may copy through a temporary array)."""
    for i in range(n):
        target[i] = source[i]


@rule
def largest(values: np.ndarray, n: int) -> float:
    """``values[:n].max()``, NaN winning as in numpy: the first largest entry, or the last NaN.

    The two halves are scanned side by side and the first half's maximum wins a tie, which
    is the first largest entry; a sum of the entries is NaN when any entry is (or +inf meets
    -inf), and only then are they scanned again, left to right, keeping every NaN met. In
    compiled code each entry is then one max instruction on one of two chains half as long,
    instead of two compares and two masked moves on one: these maxima (eqs. 20-21 and the
    behaviour policy's, ten rows a navigation step) were a sixth of the step's time.
    """
    half = n // 2
    first = values[0]
    if half == 0:
        return first
    second = values[half]
    check = float(first) + float(second)  # Python floats in the readable path: no overflow warning
    for i in range(1, half):
        v, w = values[i], values[half + i]
        check += float(v) + float(w)
        if v > first:
            first = v
        if w > second:
            second = w
    for i in range(2 * half, n):
        w = values[i]
        check += float(w)
        if w > second:
            second = w
    if check != check:
        first = values[0]
        for i in range(1, n):
            if values[i] > first or values[i] != values[i]:
                first = values[i]
        return first
    return second if second > first else first


@rule
def pairwise_sum(values: np.ndarray, n: int) -> float:
    """``values[:n].sum()``, written out in numpy's order so that compiled code gives the same bits.

    Numpy sums a contiguous float64 axis pairwise: left to right below 8 terms, in 8 running
    sums (combined as a tree, then the remainder) up to 128 terms, and above that as two
    halves, the first a multiple of 8 long, each summed the same way (its ``pairwise_sum``,
    ``PW_BLOCKSIZE`` = 128). Both engines run this function; tests/units compare it with numpy.
    """
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[i]
        return total
    if n <= _PAIRWISE_BLOCK:
        return pairwise_block(values, n)
    return pairwise_halves(values, n)


_PAIRWISE_BLOCK = 128


@rule
def pairwise_sum4(a: float, b: float, c: float, d: float) -> float:
    """:func:`pairwise_sum` of four terms held in locals (a plane's four corners): (((0.0 + a) + b) + c) + d."""
    return (((0.0 + a) + b) + c) + d


@rule
def pairwise_block(values: np.ndarray, n: int) -> float:
    """:func:`pairwise_sum` for 8 <= n <= 128: eight running sums, combined as a tree, then the remainder."""
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    i = 8
    while i < n - n % 8:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[i]
        i += 1
    return total


@rule(reach="called")
def pairwise_halves(values: np.ndarray, n: int) -> float:
    """:func:`pairwise_sum` for n > 128: the two halves (the first a multiple of 8), recursively."""
    if n <= _PAIRWISE_BLOCK:
        return pairwise_block(values, n)  # n >= 64 here
    half = n // 2
    half -= half % 8
    return pairwise_halves(values, half) + pairwise_halves(values[half:], n - half)


@rule
def weighted_sum_n(weights: np.ndarray, values: np.ndarray, n: int, products: np.ndarray) -> float:
    """``weighted_sum(weights[:n], values[:n])`` for 1-D values: one number, summed pairwise."""
    for i in range(n):
        products[i] = weights[i] * values[i]
    return pairwise_sum(products, n)


@rule
def weighted_sum_gathered(weights: np.ndarray, column: np.ndarray, rows: np.ndarray, n: int,
                          products: np.ndarray) -> float:
    """``weighted_sum(weights[:n], column[rows[:n]])``: one number, summed pairwise."""
    if n == 4:  # a plane's four corners, in locals (as weighted_rows_gathered), in pairwise_sum's order
        return pairwise_sum4(weights[0] * column[rows[0]], weights[1] * column[rows[1]],
                             weights[2] * column[rows[2]], weights[3] * column[rows[3]])
    for i in range(n):
        products[i] = weights[i] * column[rows[i]]
    return pairwise_sum(products, n)


@rule
def weighted_rows_gathered(weights: np.ndarray, table: np.ndarray, rows: np.ndarray, n: int, out: np.ndarray,
                           products: np.ndarray) -> None:
    """``weighted_sum(weights[:n], table[rows[:n]])`` for a 2-D table, into ``out``.

    Numpy sums a 2-D product over its first axis row after row (it is not the contiguous
    axis), except when the table is one column wide, which it sums pairwise. The sum starts
    from the first product, where numpy starts from 0.0: a column of -0.0 products is -0.0 here.
    """
    width = table.shape[1]
    if width == 1:
        out[0] = weighted_sum_gathered(weights, table[:, 0], rows, n, products)
        return
    if n == 4:
        # the plane's four corners (rvq.features.fcmac.encode_plane_into), in locals: each out[k]
        # summed in a register, in the same order as below, instead of stored and reloaded per cell
        r0, r1, r2, r3 = table[rows[0]], table[rows[1]], table[rows[2]], table[rows[3]]
        w0, w1, w2, w3 = weights[0], weights[1], weights[2], weights[3]
        for k in range(width):
            out[k] = ((w0 * r0[k] + w1 * r1[k]) + w2 * r2[k]) + w3 * r3[k]
        return
    # each row and weight taken once: in compiled code, out[k]'s stores might alias them, so
    # indexing table[rows[i], k] re-read both (and rows[i]'s sign) at every k
    row, w = table[rows[0]], weights[0]
    for k in range(width):
        out[k] = w * row[k]
    for i in range(1, n):
        row, w = table[rows[i]], weights[i]
        for k in range(width):
            out[k] = out[k] + w * row[k]


@rule
def weighted_column_gathered(weights: np.ndarray, table: np.ndarray, rows: np.ndarray, n: int, k: int) -> float:
    """Column ``k`` of :func:`weighted_rows_gathered` for a table wider than one column, to the same bits."""
    if n == 4:  # a plane's four corners, in the same order
        t0, t1 = weights[0] * table[rows[0], k], weights[1] * table[rows[1], k]
        t2, t3 = weights[2] * table[rows[2], k], weights[3] * table[rows[3], k]
        return ((t0 + t1) + t2) + t3
    total = weights[0] * table[rows[0], k]
    for i in range(1, n):
        total = total + weights[i] * table[rows[i], k]
    return total


@rule(reach="called")
def all_finite(values: np.ndarray) -> bool:
    """Whether every entry is a finite number (no NaN, no infinity)."""
    for i in range(values.shape[0]):
        if not math.isfinite(values[i]):
            return False
    return True


def generator_at(generators, i: int) -> np.random.Generator:
    """``generators[i]``, for a rule stepping many environments, each with its own Generator.

    Compiled code cannot take a sequence of Generators: there ``generators`` is the table
    rvq.compiled.numerics.generator_table makes of them, and rvq.compiled.numerics.generator_at
    the same Generator rebuilt from it.
    """
    return generators[i]
