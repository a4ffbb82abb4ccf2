"""The compiled engine: numba kernels that compute what the readable reference computes.

The reference (rvq.agents, rvq.envs, rvq.engine) is the specification;
these kernels mirror it operation for operation and draw from the same
``numpy.random.Generator`` objects in the same order, so a seed's run is the same to the
last bit on either engine. Numba is optional (``pip install 'rvq[fast]'``): importing
this package does not import it, :func:`kernels` does.
"""

from __future__ import annotations

import importlib.util
from functools import cache
from types import ModuleType

from rvq.errors import ConfigError

__all__ = ["ENGINES", "available", "kernels", "resolve_engine"]

ENGINES = ("auto", "reference", "fast")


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


def resolve_engine(engine: str) -> str:
    """``reference`` or ``fast``; ``auto`` picks fast when numba is importable, ``fast`` insists on it."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        return "fast" if available() else "reference"
    if engine == "fast" and not available():
        raise ConfigError("the fast engine needs numba: pip install -e '.[fast]' from a checkout of rvq")
    return engine


def kernels() -> ModuleType:
    """The kernels' namespace (the module rvq.fast.compiled); importing it imports numba.

    Compiled code is cached next to the sources, so only the first use on a machine
    compiles.
    """
    return importlib.import_module("rvq.fast.compiled")
