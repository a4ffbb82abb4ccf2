"""What the engine-equivalence tests assert: the compiled side is numba's code, and it gives the same bits.

``==`` on floats holds for -0.0 against 0.0 and ``equal_nan`` for any two NaNs, and with
``NUMBA_DISABLE_JIT=1`` ``rvq.compiled.rules.compiled(f)`` is f's own code run by Python, so a
comparison with f would compare f with itself. The assertions here see all three.
"""

from __future__ import annotations

import numpy as np


def assert_jit_on() -> None:
    """Fail when numba's JIT is off: the compiled side of a comparison would be the readable code."""
    import numba

    assert not numba.config.DISABLE_JIT, "NUMBA_DISABLE_JIT is set: the compiled side would run as Python"


def assert_jitted(*functions):
    """Fail unless the JIT is on and each function is a numba dispatcher; returns the functions (one: itself)."""
    from numba.extending import is_jitted

    assert_jit_on()
    for function in functions:
        assert is_jitted(function), f"{function!r} is not compiled by numba"
    return functions[0] if len(functions) == 1 else functions


def compiled_rule(rule):
    """``rvq.compiled.rules.compiled(rule)``, asserted to be numba's compiled code."""
    from rvq.compiled import kernels

    assert_jit_on()  # before the import, which fails on its own without the JIT
    kernels()  # compiles the rules' code
    from rvq.compiled.rules import compiled

    return assert_jitted(compiled(rule))


def float_bits(value) -> int:
    """A float's 64 bits as an integer (a float32 widens exactly, its sign and NaN payload kept)."""
    return int(np.float64(value).view(np.int64))


def _bits(array: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(array).view(f"i{array.dtype.itemsize}") if array.dtype.kind == "f" else array


def assert_same_bits(got, want, what: str = "") -> None:
    """``got`` is ``want`` to the last bit.

    Arrays: the same dtype and shape, and each float's bits (so -0.0 is not 0.0, and a NaN
    equals only a NaN of the same payload); floats likewise; tuples, lists and dicts item by
    item; anything else by ``==``.
    """
    if isinstance(want, np.ndarray) or isinstance(got, np.ndarray):
        assert isinstance(got, np.ndarray) and isinstance(want, np.ndarray), (what, type(got), type(want))
        assert got.dtype == want.dtype, (what, got.dtype, want.dtype)
        assert got.shape == want.shape, (what, got.shape, want.shape)
        np.testing.assert_array_equal(_bits(got), _bits(want), err_msg=f"{what} (bits of {got.dtype})")
    elif isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), (what, got, want)
        for key, value in want.items():
            assert_same_bits(got[key], value, f"{what}[{key!r}]")
    elif isinstance(want, (tuple, list)):
        assert isinstance(got, (tuple, list)) and len(got) == len(want), (what, got, want)
        for i, (a, b) in enumerate(zip(got, want)):
            assert_same_bits(a, b, f"{what}[{i}]")
    elif isinstance(want, (float, np.floating)) or isinstance(got, (float, np.floating)):
        assert isinstance(got, (float, np.floating)) and isinstance(want, (float, np.floating)), (what, got, want)
        assert float_bits(got) == float_bits(want), (what, got, want)
    else:
        assert got == want, (what, got, want)

