"""The rules the compiled engine shares with the readable path, registered with numba.

Every learning rule, encoding and transition is written once, as a plain Python function
in rvq.units, rvq.features or rvq.envs, in the subset of Python that numba compiles:
numbers, tuples and NamedTuples of numbers and numpy arrays, loops, no objects and no
allocation inside a step. The readable path calls those functions as they are. Here each
is registered with numba (``register_jitable``), so that a kernel calling the function
compiles that same function object: there is no second copy to keep in step, and the
package that holds a rule never imports numba.

``INLINED`` rules take the engine's tuples (parameters, tables, buffers) and are inlined
by numba itself, as rvq.fast.jit explains for ``helper``; ``CALLED`` rules take numbers
and arrays and are left to LLVM. Where numba's arithmetic would differ from CPython's or
numpy's, a rule calls one of rvq.units.numerics' emulated functions, whose compiled
implementations rvq.fast.numerics registers.

Importing this module registers them; rvq.fast.compiled imports it before any kernel.
"""

from __future__ import annotations

import sys
from pathlib import Path

from numba.extending import register_jitable

from rvq.envs import geometry
from rvq.fast import numerics  # noqa: F401  (registers the emulated functions' compiled twins)
from rvq.units import numerics as emulated

INLINED: tuple = ()
CALLED: tuple = (geometry.segment_touches_box,)

for _rule in INLINED:
    register_jitable(inline="always")(_rule)
for _rule in CALLED:
    register_jitable(_rule)


def source_files() -> list[Path]:
    """The files whose functions the kernels compile besides rvq.fast's own (for rvq.fast.cache)."""
    modules = {rule.__module__ for rule in INLINED + CALLED} | {emulated.__name__}
    return sorted(Path(sys.modules[name].__file__) for name in modules)
