"""Marks, where each rule is written, that the compiled engine compiles it, and how.

A rule is a plain Python function in rvq.units, rvq.features or rvq.envs, in the subset of
Python that numba compiles. ``@rule`` records it in :data:`RULES` and returns it unchanged:
the readable path calls it as written, and nothing here imports numba. rvq.compiled.rules
compiles every recorded rule, each once, apart; ``reach`` says how compiled callers reach it:

- ``"inlined"`` (the default): LLVM inlines it wherever it is called, and no call remains;
- ``"step"``: one of the agent's steps, which numba inlines into rvq.compiled.agent's entries;
- ``"called"``: left a call, for the big rules that only one agent kind, option or rare
  step runs (inlined, every kernel would carry their code, whatever the agent).
"""

from __future__ import annotations

from collections.abc import Callable

REACHES = ("inlined", "step", "called")
RULES: dict[Callable, str] = {}
"""Every rule, and how compiled code reaches it (one of :data:`REACHES`)."""


def rule(function: Callable | None = None, /, *, reach: str = "inlined"):
    """Record ``function`` as a rule (``@rule``, or ``@rule(reach="called")``) and return it unchanged."""
    if reach not in REACHES:
        raise ValueError(f"reach must be one of {REACHES}, got {reach!r}")

    def record(f: Callable) -> Callable:
        RULES[f] = reach
        return f

    return record if function is None else record(function)
