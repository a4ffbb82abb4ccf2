"""The compiled engine: numba kernels that compute what the readable reference computes.

The reference (rvq.agents, rvq.envs, rvq.runs) is the specification;
these kernels mirror it operation for operation and draw from the same
``numpy.random.Generator`` objects in the same order, so a seed's run is the same to the
last bit on either engine. Numba is optional (``pip install 'rvq[fast]'``): importing
this package does not import it, :func:`kernels` does.
"""

from __future__ import annotations

import importlib.util
import re
from functools import cache
from types import ModuleType
from typing import Literal, get_args

from rvq.errors import ConfigError

__all__ = ["ENGINES", "Engine", "available", "kernels", "resolve_engine", "unavailable"]

Engine = Literal["auto", "reference", "fast"]
"""The engine a run asks for: the readable ``reference``, the compiled ``fast``, or ``auto`` (:func:`resolve_engine`)."""

ENGINES: tuple[str, ...] = get_args(Engine)


@cache
def unavailable() -> str | None:
    """Why the fast engine cannot run here, in one line, or None when it can (importing numba and the kernels
    the first time)."""
    if importlib.util.find_spec("numba") is None:
        return "the fast engine needs numba: pip install -e '.[fast]' from a checkout of rvq"
    try:
        import numba
    except ImportError as exc:
        return f"the fast engine needs numba, which does not import here ({exc})"
    if numba.config.DISABLE_JIT:
        # the kernels build numba structures and call numba's intrinsics, which need the JIT
        return "the fast engine needs numba's JIT, and NUMBA_DISABLE_JIT is set: use engine 'reference'"
    return _does_not_build(numba.__version__)


def _does_not_build(version: str) -> str | None:
    """Why the kernels' module does not import on this numba, or None. It imports some of the private parts
    of numba the kernels use (tests/test_layers.py lists them all): on a release that lacks one of those,
    ``auto`` takes the reference, which computes the same bits, and ``fast`` says why in one line. An
    error of rvq's own is raised as it is."""
    try:
        kernels()
    except (ImportError, AttributeError) as exc:
        if not _raised_by_numba(exc):
            raise
        # the first line, without the file an ImportError names after it
        reason = re.sub(r" \([^()]*\)$", "", (str(exc).strip().splitlines() or [type(exc).__name__])[0])[:160]
        return f"the fast engine does not build on numba {version} ({reason}): use engine 'reference'"
    return None


def _raised_by_numba(exc: ImportError | AttributeError) -> bool:
    """Whether a name was missing from numba or llvmlite (not from rvq)."""
    if isinstance(exc, ImportError):
        where = exc.name or ""
    else:
        where = getattr(exc.obj, "__name__", None) or type(exc.obj).__module__
    return where.split(".")[0] in ("numba", "llvmlite")


def available() -> bool:
    """Whether the fast engine can run: numba imports, with its JIT on, and so do the kernels (:func:`unavailable`)."""
    return unavailable() is None


def resolve_engine(engine: str) -> str:
    """``reference`` or ``fast``; ``auto`` picks fast when it can run, ``fast`` insists on it."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        return "fast" if available() else "reference"
    if engine == "fast" and not available():
        raise ConfigError(unavailable())
    return engine


def kernels() -> ModuleType:
    """The kernels' namespace (the module rvq.compiled.kernel_set); importing it imports numba.

    Compiled code is cached next to the sources, so only the first use on a machine
    compiles.
    """
    return importlib.import_module("rvq.compiled.kernel_set")
