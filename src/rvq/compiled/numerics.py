"""The emulated twins of rvq.units.numerics and rvq.features.hashing: where numpy or CPython fix an algorithm.

``math.hypot`` is CPython's own algorithm, not the C library's ``hypot`` (which differs
in the last bit about once in 200 calls); :func:`hypot` follows it for every result that
is not subnormal. ``draw_index`` is numpy's bounded integer draw. :func:`hashed_index` is
the FCMAC's and the tiles' hash: the readable rule hashes with Python's integers masked to 64 bits, because
numpy's 64-bit scalars warn on the overflow the hash relies on; numba's unsigned 64-bit
integers wrap silently, to the same bits. rvq.compiled.rules compiles every rule that calls the
readable function with these in its place (rvq.compiled.rules.EMULATED).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Sequence

import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.random.random_methods import buffered_bounded_lemire_uint32

from rvq.compiled.jit import helper, leaf

_DBL_MIN = 2.2250738585072014e-308


@intrinsic
def _fma(typingctx, x, y, z):
    """x * y + z with one rounding (C's fma, which CPython's dl_mul calls)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [double], ir.FunctionType(double, [double] * 3))
        return builder.call(fn, args)

    return signature, codegen


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE 754 bits of a float64, as an int64."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_float(typingctx, bits):
    """The float64 of IEEE 754 bits."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@leaf
def _norm2(x0, x1, top):
    # CPython's vector_norm for two non-negative finite coordinates, the larger one top > 0,
    # by frexp and ldexp: for the exponents hypot's own route does not take
    max_e = math.frexp(top)[1]
    unscale = 1.0
    if max_e < -1023:
        # CPython recurses on the coordinates lifted to normal numbers, then scales back
        x0, x1, top, unscale = x0 / _DBL_MIN, x1 / _DBL_MIN, top / _DBL_MIN, _DBL_MIN
        max_e = math.frexp(top)[1]
    scale = math.ldexp(1.0, -max_e)
    return unscale * (_norm2_scaled(x0 * scale, x1 * scale) / scale)


@leaf
def _norm2_scaled(x0, x1):
    # vector_norm's sum of squares, its square root and the correction, on coordinates scaled below 1
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x0, x1):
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
    return h + x / (2.0 * h)


@leaf
def hypot(x, y):
    """CPython's ``math.hypot(x, y)``, bit for bit unless the result is below 2 ** -1022."""
    x0, x1 = abs(x), abs(y)
    if math.isinf(x0) or math.isinf(x1):
        return math.inf
    if math.isnan(x0) or math.isnan(x1):
        return math.nan
    top = max(x0, x1)
    biased = (_float_bits(top) >> 52) & 0x7FF
    if 0 < biased <= 2044:
        # a normal top whose 2 ** -max_e is normal too (every step's case): frexp's exponent and
        # ldexp(1.0, -max_e) from the bits, and h / scale as h * 2 ** max_e, all exact. Without
        # the two library calls, the division on the result's path and the call to _norm2,
        # which made the step spill its registers, this was a tenth of a navigation step.
        max_e = biased - 1022
        scale = _bits_float((1023 - max_e) << 52)
        return _norm2_scaled(x0 * scale, x1 * scale) * _bits_float((1023 + max_e) << 52)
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


@leaf
def hashed_index(multipliers, n_features, tiling, coords):
    """rvq.features.hashing.hashed_index on numba's wrapping unsigned 64-bit integers, to the same slot."""
    mixed = np.uint64(0)
    for d in range(coords.shape[0]):
        mixed ^= np.uint64(coords[d]) * multipliers[d % multipliers.shape[0]]
    mixed ^= np.uint64(tiling * 0x9E3779B1 + 1)
    mixed ^= mixed >> np.uint64(29)
    return np.int64(mixed % np.uint64(n_features))


def generator_table(generators: Sequence[np.random.Generator]) -> np.ndarray:
    """What :func:`generator_at` rebuilds each Generator from: its bit generator's state and functions.

    Numba takes a Generator by reading a dozen attributes of it, a few microseconds, which
    for a vector environment's hundreds of Generators would cost more than its step. These
    are addresses into the Generators, which must outlive the table (the caller keeps them).
    """
    table = np.zeros((len(generators), 4), dtype=np.uint64)
    for i, generator in enumerate(generators):
        c = generator.bit_generator.ctypes
        table[i] = (c.state_address, *(ctypes.cast(f, ctypes.c_void_p).value for f in
                                       (c.next_uint64, c.next_uint32, c.next_double)))
    return table


@intrinsic
def _generator(typingctx, state, next_uint64, next_uint32, next_double):
    """The Generator numba's unboxing would build from these addresses, with no Python object behind it."""
    signature = types.npy_rng(types.uint64, types.uint64, types.uint64, types.uint64)

    def codegen(context, builder, sig, args):
        bit_generator = cgutils.create_struct_proxy(types.NumPyRandomBitGeneratorType("bit_generator"))(
            context, builder)
        bit_generator.parent = cgutils.get_null_value(bit_generator.parent.type)
        bit_generator.state_address = args[0]
        bit_generator.state = args[0]
        bit_generator.fnptr_next_uint64 = args[1]
        bit_generator.fnptr_next_uint32 = args[2]
        bit_generator.fnptr_next_double = args[3]
        bit_generator.bit_generator = cgutils.get_null_value(bit_generator.bit_generator.type)
        generator = cgutils.create_struct_proxy(sig.return_type)(context, builder)
        generator.bit_generator = bit_generator._getvalue()
        generator.meminfo = cgutils.get_null_value(generator.meminfo.type)
        generator.parent = cgutils.get_null_value(generator.parent.type)
        return generator._getvalue()

    return signature, codegen


@helper
def generator_at(table, i):
    """``generators[i]`` from :func:`generator_table`'s ``table`` of them (rvq.units.numerics.generator_at).

    Inlined: a function returning a Generator needs the reference counting that the
    kernels run without (its meminfo), one building it in place does not.
    """
    return _generator(table[i, 0], table[i, 1], table[i, 2], table[i, 3])
