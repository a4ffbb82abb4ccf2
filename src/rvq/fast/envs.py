"""Compiled entry points to the environments' rules (rvq.envs, registered by rvq.fast.rules).

The rules themselves are the environments' own functions; these kernels only let Python
call them compiled: the native vector environments (rvq.vector) step every robot of a
batch in one call, and tests and benchmarks compare single steps with the environments.
"""

from __future__ import annotations

from rvq.envs.bar_rules import bar_step, bar_transition, observe_master, observe_slave, team_start
from rvq.envs.bar_joint import step_teams
from rvq.envs.navigation import move, observe, step_robot, step_robots
from rvq.fast.jit import kernel, leaf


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


@leaf
def navigation_step(world, rng, x, y, action):
    """rvq.envs.navigation.step_robot on a float32 action buffer, as the episode kernels call it."""
    return step_robot(world, rng, x, y, action[0])


@leaf
def navigation_move(x, y, heading, distance, obstacles, field):
    return move(x, y, heading, distance, obstacles, field)


@leaf
def navigation_observe(world, x, y, obs):
    observe(world, x, y, obs)


@leaf
def bar_team_step(world, rng, mx, my, sx, sy, steps, master_action, slave_action):
    """rvq.envs.bar_rules.bar_step on float32 action buffers, as the trial kernels call it."""
    return bar_step(world, rng, mx, my, sx, sy, steps, master_action[0], slave_action[0])


@leaf
def bar_observe(world, mx, my, sx, sy, master_obs, slave_obs):
    observe_master(world, mx, my, master_obs)
    observe_slave(world, mx, my, sx, sy, slave_obs)


@leaf
def transition(mx, my, sx, sy, master_heading, slave_heading, master_step, slave_step, bar_min, bar_max,
               fx0, fy0, fx1, fy1, obstacles):
    return bar_transition(mx, my, sx, sy, master_heading, slave_heading, master_step, slave_step, bar_min, bar_max,
                          fx0, fy0, fx1, fy1, obstacles)


@leaf
def bar_start(world, rng):
    """rvq.envs.bar_rules.team_start around the world's starts, as the trial kernels call it."""
    return team_start(world, rng, world.master_start_x, world.master_start_y, world.slave_start_x,
                      world.slave_start_y)
