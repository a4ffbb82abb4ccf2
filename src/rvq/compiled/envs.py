"""Compiled entry points to the environments' rules (rvq.envs, registered by rvq.compiled.rules).

The rules themselves are the environments' own functions; these kernels only let Python
call them compiled: the native vector environments (rvq.vector) step every robot of a
batch in one call. (Tests reach a single rule compiled through rvq.compiled.rules.compiled.)
:func:`entry` gives a kernel's machine code for given arguments' types, to be called without
numba's dispatch: working out the types of a world's eighteen fields and a dozen arrays
took longer than stepping the robots.
"""

from __future__ import annotations

import math

from numba import typeof

from rvq.compiled.jit import kernel
from rvq.envs.bar_joint import step_teams
from rvq.envs.navigation import step_robots


def entry(dispatcher, args):
    """``dispatcher`` compiled (or loaded) for the types of ``args``; it checks no types when called."""
    return dispatcher.compile(tuple(typeof(a) for a in args))


@kernel
def navigation_steps(world, generators, actions, fractions, x, y, steps, travelled, reset_next, max_steps, obs,
                     rewards, terminated, truncated, bumped, success):
    """rvq.envs.navigation.step_robots on ``actions[:, 0]`` (float32 or float64), ``generators`` a
    rvq.compiled.numerics.generator_table; -1, or the first sub-environment not about to reset whose
    action is not finite (then none steps)."""
    for i in range(x.shape[0]):
        fractions[i] = actions[i, 0]
        if not reset_next[i] and not math.isfinite(fractions[i]):
            return i
    step_robots(world, generators, fractions, x, y, steps, travelled, reset_next, max_steps, obs, rewards,
                terminated, truncated, bumped, success)
    return -1


@kernel
def bar_joint_steps(world, generators, slave_reward_weight, fractions, positions, steps, reset_next, obs, rewards,
                    terminated, truncated, flags, lengths):
    """rvq.envs.bar_joint.step_teams, ``generators`` a rvq.compiled.numerics.generator_table."""
    step_teams(world, generators, slave_reward_weight, fractions, positions, steps, reset_next, obs, rewards,
               terminated, truncated, flags, lengths)
