"""Compiled entry points to the environments' rules (rvq.envs, registered by rvq.fast.rules).

The rules themselves are the environments' own functions; these kernels only let Python
call them compiled: the native vector environments (rvq.vector) step every robot of a
batch in one call. (Tests reach a single rule compiled through rvq.fast.rules.compiled.)
"""

from __future__ import annotations

from rvq.envs.bar_joint import step_teams
from rvq.envs.navigation import step_robots
from rvq.fast.jit import kernel


@kernel
def navigation_steps(world, generators, fractions, x, y, steps, travelled, reset_next, max_steps, obs, rewards,
                     terminated, truncated, bumped, success):
    """rvq.envs.navigation.step_robots, ``generators`` a rvq.fast.numerics.generator_table."""
    step_robots(world, generators, fractions, x, y, steps, travelled, reset_next, max_steps, obs, rewards,
                terminated, truncated, bumped, success)


@kernel
def bar_joint_steps(world, generators, slave_reward_weight, fractions, positions, steps, reset_next, obs, rewards,
                    terminated, truncated, flags, lengths):
    """rvq.envs.bar_joint.step_teams, ``generators`` a rvq.fast.numerics.generator_table."""
    step_teams(world, generators, slave_reward_weight, fractions, positions, steps, reset_next, obs, rewards,
               terminated, truncated, flags, lengths)
