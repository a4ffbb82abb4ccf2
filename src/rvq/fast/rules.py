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

from rvq.envs import bar_joint, bar_layouts, bar_rules, geometry, navigation
from rvq.fast import numerics  # noqa: F401  (registers the emulated functions' compiled twins)
from rvq.units import numerics as emulated

INLINED: tuple = (
    navigation.in_goal, navigation.observe, navigation.step_robot, navigation.step_robots,
    bar_rules.bar_step, bar_rules.observe_master, bar_rules.observe_slave, bar_joint.step_teams,
)
# team_start takes the bar's world but runs once a trial: inlined into the trial, it made
# every step slower (a whole run by about 7%, as measured)
CALLED: tuple = (
    geometry.segment_touches_box, geometry.segment_touches_any, navigation.move,
    bar_rules.bar_transition, bar_rules._bar_fault, bar_rules._unit_box, bar_rules.team_start,
    bar_layouts.robot_may_stand, bar_layouts.team_may_start,
)

for _rule in INLINED:
    register_jitable(inline="always")(_rule)
for _rule in CALLED:
    # rvq.fast.jit's leaf options: without reference counting, each obstacle row a loop
    # takes would cost an atomic increment and decrement
    register_jitable(error_model="numpy", _nrt=False)(_rule)


def source_files() -> list[Path]:
    """The files whose functions the kernels compile besides rvq.fast's own (for rvq.fast.cache)."""
    modules = {rule.__module__ for rule in INLINED + CALLED} | {emulated.__name__}
    return sorted(Path(sys.modules[name].__file__) for name in modules)
