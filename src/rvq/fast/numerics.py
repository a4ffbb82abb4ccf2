"""The emulated twins of rvq.units.numerics: where numpy or CPython fix an order or an algorithm.

``rvq.units.numerics.pairwise_sum`` is a numpy reduction: pairwise summation along the
contiguous axis (numpy's ``pairwise_sum``: plain left-to-right below 8 terms, 8 running
partial sums up to 128 terms, halves above that). ``math.hypot`` is CPython's own
algorithm, not the C library's ``hypot`` (which differs in the last bit about once in 200
calls); :func:`hypot` follows it for every result that is not subnormal. ``draw_index``
is numpy's bounded integer draw. rvq.fast.rules compiles every rule that calls the
readable function with these in its place (rvq.fast.rules.EMULATED).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic
from numba.np.random.random_methods import buffered_bounded_lemire_uint32

from rvq.fast.jit import helper, leaf

_PAIRWISE_BLOCK = 128  # numpy's PW_BLOCKSIZE
_DBL_MIN = 2.2250738585072014e-308


@helper
def pairwise_sum(values, n):
    """``values[:n].sum()`` in numpy's order."""
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[i]
        return total
    if n <= _PAIRWISE_BLOCK:
        return _pairwise_block(values, n)
    return _pairwise_large(values, n)


@helper
def _pairwise_block(values, n):
    # 8 <= n <= 128: eight running sums, combined as a tree, then the remainder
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


@leaf
def _pairwise_large(values, n):
    # n > 128: halves (a multiple of 8 first), recursively; not inlined, being recursive
    if n <= _PAIRWISE_BLOCK:
        return _pairwise_block(values, n)  # n >= 64 here
    half = n // 2
    half -= half % 8
    return _pairwise_large(values, half) + _pairwise_large(values[half:], n - half)


@intrinsic
def _fma(typingctx, x, y, z):
    """x * y + z with one rounding (C's fma, which CPython's dl_mul calls)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [double], ir.FunctionType(double, [double] * 3))
        return builder.call(fn, args)

    return signature, codegen


@leaf
def _norm2(x0, x1, top):
    # CPython's vector_norm for two non-negative finite coordinates, the larger one top > 0
    max_e = math.frexp(top)[1]
    unscale = 1.0
    if max_e < -1023:
        # CPython recurses on the coordinates lifted to normal numbers, then scales back
        x0, x1, top, unscale = x0 / _DBL_MIN, x1 / _DBL_MIN, top / _DBL_MIN, _DBL_MIN
        max_e = math.frexp(top)[1]
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x0, x1):
        v *= scale
        hi = v * v  # dl_mul(v, v): hi + lo == v * v exactly
        lo = _fma(v, v, -hi)
        total = csum + hi  # dl_fast_sum(csum, hi)
        frac2 += hi - (total - csum)
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi = -h * h
    lo = _fma(-h, h, -hi)
    total = csum + hi
    frac2 += hi - (total - csum)
    csum = total
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return unscale * (h / scale)


@leaf
def hypot(x, y):
    """CPython's ``math.hypot(x, y)``, bit for bit unless the result is below 2 ** -1022."""
    x0, x1 = abs(x), abs(y)
    if math.isinf(x0) or math.isinf(x1):
        return math.inf
    if math.isnan(x0) or math.isnan(x1):
        return math.nan
    top = max(x0, x1)
    if top == 0.0:
        return 0.0
    return _norm2(x0, x1, top)


@leaf
def draw_index(rng, n):
    """``rng.integers(n)`` for 1 <= n < 2 ** 32, the same draw as numpy's (Lemire's method).

    Numba's own ``integers`` returns its number through a new array, which needs the
    reference counting the kernels run without.
    """
    if n == 1:
        return 0  # numpy draws nothing for a single value
    return np.int64(buffered_bounded_lemire_uint32(rng.bit_generator, n - 1))
