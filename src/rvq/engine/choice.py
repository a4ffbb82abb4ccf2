"""The engine a run asks for: the readable reference or the compiled one (rvq.fast)."""

from __future__ import annotations

from typing import Literal

from rvq.fast import ENGINES, resolve_engine

Engine = Literal["auto", "reference", "fast"]

__all__ = ["ENGINES", "Engine", "resolve_engine"]
