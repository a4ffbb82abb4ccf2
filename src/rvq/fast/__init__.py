"""The compiled engine: numba kernels that compute what the readable reference computes.

The reference (rvq.agents, rvq.envs.navigation, rvq.experiments) is the specification;
these kernels mirror it operation for operation and draw from the same
``numpy.random.Generator`` objects in the same order, so a seed's run is the same to the
last bit on either engine. Numba is optional (``pip install 'rvq[fast]'``): importing
this package does not import it, :func:`kernels` does.
"""

from __future__ import annotations

import importlib.util
from functools import cache
from types import ModuleType

__all__ = ["available", "kernels"]


@cache
def available() -> bool:
    """Whether numba can be imported (importing it, the first time, when it is installed)."""
    if importlib.util.find_spec("numba") is None:
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def kernels() -> ModuleType:
    """The kernels' namespace (the module rvq.fast.compiled); importing it imports numba.

    Compiled code is cached next to the sources, so only the first use on a machine
    compiles.
    """
    return importlib.import_module("rvq.fast.compiled")
