"""The engine a run asks for: the readable reference or the compiled one (rvq.fast)."""

from __future__ import annotations

from typing import Literal

from rvq import fast
from rvq.errors import ConfigError

Engine = Literal["auto", "reference", "fast"]
ENGINES = ("auto", "reference", "fast")


def resolve_engine(engine: str) -> str:
    """``reference`` or ``fast``; ``auto`` picks fast when numba is importable."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        return "fast" if fast.available() else "reference"
    if engine == "fast" and not fast.available():
        raise ConfigError("the fast engine needs numba: pip install 'rvq[fast]'")
    return engine
