"""rvq.fast.jit's two shortcuts through numba's front end: installed, and the IR the same as without them."""

from __future__ import annotations

import copy
import io
import re

import numpy as np
import pytest

numba = pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from numba.core import inline_closurecall, ir, ssa  # noqa: E402
from numba.core.compiler import run_frontend  # noqa: E402

from rvq.fast import jit  # noqa: E402


def _helper(values, n):
    total, largest = 0.0, -1.0
    for i in range(n):
        total += values[i]
        if values[i] > largest:
            largest = values[i]
    return total, largest


def _kernel(values, n):
    total = 0.0
    for _ in range(3):
        a, b = _inlined(values, n)
        total += a - b
        if total > 10.0:
            total = 0.0
    c, d = _inlined(values, n - 1)
    return total + c * d


_inlined = numba.njit(inline="always")(_helper)


def _dump(blocks) -> str:
    out = io.StringIO()
    for label in sorted(blocks):
        out.write(f"{label}:\n")
        blocks[label].dump(out)
    return out.getvalue()


def _without_labels(text: str) -> str:
    """Block labels come from a counter numba keeps per process: they differ between two compiles."""
    text = re.sub(r"\b(label|jump) \d+", r"\1 L", text)
    return re.sub(r"branch (\S+), \d+, \d+", r"branch \1, L, L", text)


def _without_shortcuts(monkeypatch):
    monkeypatch.setattr(inline_closurecall, "copy", copy)
    worker = inline_closurecall.InlineWorker
    monkeypatch.setattr(worker, "inline_ir", worker.inline_ir.__wrapped__)
    monkeypatch.setattr(ssa, "_run_ssa", ssa._run_ssa.__wrapped__)
    monkeypatch.setattr(ssa, "_run_block_rewrite", ssa._run_block_rewrite.__wrapped__)


def test_both_are_installed_on_the_pinned_numba():
    assert jit.LINEAR_INLINE_COPY and jit.LINEAR_SSA
    assert hasattr(inline_closurecall.copy, "memos")


def test_the_ssa_pass_renames_as_numbas_own(monkeypatch):
    def renamed(fn):
        func_ir = run_frontend(fn)
        return _dump(ssa._run_ssa(func_ir.blocks))

    with jit.shortcuts():
        ours = renamed(_kernel), renamed(_helper)
    _without_shortcuts(monkeypatch)
    assert (renamed(_kernel), renamed(_helper)) == ours
    assert ".1" in ours[1]  # there was something to rename


def test_a_kernel_with_inlined_helpers_types_and_runs_as_with_numbas_own(monkeypatch):
    values = np.array([0.5, 3.0, -1.0, 2.5, 4.0])

    def compiled():
        kernel = numba.njit(cache=False)(_kernel)
        result = kernel(values, 5)
        types = io.StringIO()
        kernel.inspect_types(file=types)
        return result, _without_labels(types.getvalue())

    with jit.shortcuts():
        ours = compiled()
    _without_shortcuts(monkeypatch)
    assert compiled() == ours
    assert ours[0] == _kernel(values, 5)  # and as Python runs it


def test_they_apply_to_rvqs_compiles_only(monkeypatch):
    # a user's numba function compiles as numba has it; rvq's (rvq.fast.jit.compiler) with the shortcuts
    seen = []
    deepcopy = copy.deepcopy

    def spy(x, memo=None):
        if isinstance(x, ir.Block):
            seen.append(memo is not None)  # the shared memo is handed in only with the shortcut
        return deepcopy(x, memo)

    monkeypatch.setattr(copy, "deepcopy", spy)
    values = np.array([0.5, 3.0, -1.0, 2.5, 4.0])
    assert numba.njit(cache=False)(_kernel)(values, 5) == _kernel(values, 5)
    assert seen and not any(seen)
    seen.clear()
    assert jit.compiler(cache=False)(_kernel)(values, 5) == _kernel(values, 5)
    assert seen and all(seen)
    assert jit._SCOPE == [0]
