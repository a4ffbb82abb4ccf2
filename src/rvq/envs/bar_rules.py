"""The bar task's rules: the physics, rewards, observations and start draw, over a :class:`BarWorld`.

Written once, in the subset of Python numba compiles (numbers, tuples, NamedTuples of
numbers and arrays, loops): :class:`rvq.envs.bar_carry.BarCarryEnv` calls them, and the
compiled engine (rvq.compiled, through rvq.compiled.rules) compiles these same functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from rvq.envs.bar_layouts import team_may_start
from rvq.envs.geometry import plain_rects, segment_touches_any
from rvq.rule import rule
from rvq.units.numerics import hypot

MASTER = "robot_0"
SLAVE = "robot_1"
AGENTS = (MASTER, SLAVE)

# Violation flags returned by bar_transition; ints, which compiled code returns as cheaply as a number.
MASTER_OUT = 1  # the master's move would leave the field: it stays
MASTER_BUMP = 2  # the master's move would touch an obstacle: it stays
SLAVE_OUT = 4
SLAVE_BUMP = 8
BAR_OBSTACLE = 16  # the bar after the moves would touch an obstacle
BAR_TOO_SHORT = 32
BAR_TOO_LONG = 64
SLAVE_UNDONE = 128  # the bar was invalid, so the slave's move was undone
MASTER_UNDONE = 256  # still invalid without the slave's move, so the master's was undone too

BAR_FAULTS = ((BAR_OBSTACLE, "bar_obstacle"), (BAR_TOO_SHORT, "bar_too_short"), (BAR_TOO_LONG, "bar_too_long"))
# describe_violation(flags, agent) is not None exactly when one of these bits is set: an
# undone move always comes with the bar fault that undid it
MASTER_ANSWERS = MASTER_OUT | MASTER_BUMP | MASTER_UNDONE
SLAVE_ANSWERS = SLAVE_OUT | SLAVE_BUMP | SLAVE_UNDONE
START_TRIES = 100
# (undone, own_faults) of each robot, for undone_by_bar
MASTER_UNDONE_BITS = (MASTER_UNDONE, MASTER_OUT | MASTER_BUMP)
SLAVE_UNDONE_BITS = (SLAVE_UNDONE, SLAVE_OUT | SLAVE_BUMP)


# --- the transition -------------------------------------------------------------------


@rule(reach="called")
def bar_transition(
    mx: float,
    my: float,
    sx: float,
    sy: float,
    master_heading: float,
    slave_heading: float,
    master_step: float,
    slave_step: float,
    bar_min: float,
    bar_max: float,
    fx0: float,
    fy0: float,
    fx1: float,
    fy1: float,
    obstacles: Sequence[Sequence[float]],
) -> tuple[float, float, float, float, int]:
    """One simultaneous move of master ``(mx, my)`` and slave ``(sx, sy)``; headings in radians.

    ``obstacles`` holds rows ``(x0, y0, x1, y1)``: a float64 ``(n, 4)`` array or, faster
    in pure Python, its ``tolist()``. Returns the new positions and the violation flags.

    The rule: a robot whose own move (the segment it sweeps) touches an obstacle or ends
    outside the field stays where it was. If the bar between the resulting positions then
    touches an obstacle or has a length outside ``[bar_min, bar_max]``, the slave's move
    is undone, since the master leads; if the bar is still invalid, the master's move is
    undone too, which restores the previous (valid) configuration.
    """
    flags = 0
    nmx = mx + master_step * math.cos(master_heading)
    nmy = my + master_step * math.sin(master_heading)
    if not (fx0 <= nmx <= fx1 and fy0 <= nmy <= fy1):
        flags |= MASTER_OUT
        nmx, nmy = mx, my
    elif segment_touches_any(mx, my, nmx, nmy, obstacles):
        flags |= MASTER_BUMP
        nmx, nmy = mx, my
    nsx = sx + slave_step * math.cos(slave_heading)
    nsy = sy + slave_step * math.sin(slave_heading)
    if not (fx0 <= nsx <= fx1 and fy0 <= nsy <= fy1):
        flags |= SLAVE_OUT
        nsx, nsy = sx, sy
    elif segment_touches_any(sx, sy, nsx, nsy, obstacles):
        flags |= SLAVE_BUMP
        nsx, nsy = sx, sy
    fault = bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
    if fault:
        flags |= fault | SLAVE_UNDONE
        if nsx != sx or nsy != sy:
            nsx, nsy = sx, sy
            fault = bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
        if fault:
            flags |= fault | MASTER_UNDONE
            nmx, nmy = mx, my
    return nmx, nmy, nsx, nsy, flags


@rule(reach="called")
def bar_fault(mx: float, my: float, sx: float, sy: float, bar_min: float, bar_max: float, obstacles) -> int:
    length = hypot(mx - sx, my - sy)
    fault = 0
    if length < bar_min:
        fault |= BAR_TOO_SHORT
    elif length > bar_max:
        fault |= BAR_TOO_LONG
    if segment_touches_any(mx, my, sx, sy, obstacles):
        fault |= BAR_OBSTACLE
    return fault


class BarWorld(NamedTuple):
    """What the bar rules read: a :class:`BarCarryEnv`'s geometry and parameters.

    ``field`` and ``goal`` are ``(x0, y0, x1, y1)``, ``obstacles`` rows of the same: float64
    arrays from :meth:`BarCarryEnv.world` (the form compiled code takes), tuples of Python
    floats after :meth:`plain` (many times faster to iterate in plain Python).
    """

    field: Any
    obstacles: Any
    goal: Any
    finish_x: float
    master_start_x: float
    master_start_y: float
    slave_start_x: float
    slave_start_y: float
    master_step: float
    slave_step: float
    bar_min: float
    bar_max: float
    """Both already multiplied by bar_scale, as the environment holds them."""
    goal_reward: float
    step_reward: float
    violation_reward: float
    max_cycles: int
    start_noise: float
    heading_noise: float
    full_slave: bool
    x_scale: float
    y_scale: float
    follower_reward: int
    """A chain follower's reward rule: one of rvq.envs.bar_chain's FOLLOW_ codes (BarCarryConfig.follower_reward)."""

    def plain(self) -> BarWorld:
        """The same world with its rectangles as tuples of Python floats (for the rules in plain Python)."""
        return plain_rects(self)


@rule
def bar_step(world: BarWorld, rng: np.random.Generator, mx: float, my: float, sx: float, sy: float, steps: int,
             master_fraction: float, slave_fraction: float):
    """:meth:`BarCarryEnv.step` from the team at ``(mx, my, sx, sy)`` after ``steps`` earlier steps.

    The actions are fractions of pi (not clipped: a heading is periodic). Returns
    ``(mx, my, sx, sy, flags, master_reward, slave_reward, terminated, truncated)``.
    """
    master_heading = master_fraction * math.pi
    slave_heading = slave_fraction * math.pi
    if world.heading_noise > 0.0:
        # numpy's normal(0, s, size=2), draw by draw: loc + scale * standard_normal, the master's first
        master_heading += 0.0 + world.heading_noise * rng.standard_normal()
        slave_heading += 0.0 + world.heading_noise * rng.standard_normal()
    f = world.field
    mx, my, sx, sy, flags = bar_transition(mx, my, sx, sy, master_heading, slave_heading, world.master_step,
                                           world.slave_step, world.bar_min, world.bar_max, f[0], f[1], f[2], f[3],
                                           world.obstacles)
    g = world.goal
    terminated = mx > world.finish_x and sx > world.finish_x and g[0] <= mx <= g[2] and g[1] <= my <= g[3]
    truncated = not terminated and steps + 1 >= world.max_cycles
    master_reward = world.step_reward
    if flags & MASTER_ANSWERS:
        master_reward += world.violation_reward
    if terminated:
        master_reward += world.goal_reward
    slave_reward = 0.0
    if not flags & SLAVE_ANSWERS:
        mid = 0.5 * (world.bar_min + world.bar_max)
        slave_reward = max(0.0, 1.0 - abs(hypot(mx - sx, my - sy) - mid) / (world.bar_max - mid))
    return mx, my, sx, sy, flags, master_reward, slave_reward, terminated, truncated


@rule(reach="called")
def undone_by_bar(flags: int, undone: int, own_faults: int) -> bool:
    """Whether a robot's move was undone by a bar (or link) fault alone, not refused for its own move.

    ``undone`` and ``own_faults`` are the robot's bits: MASTER_UNDONE_BITS for the master (and every
    robot of a chain), SLAVE_UNDONE_BITS for a pair's slave.
    The environments report it as ``info["undone_by_bar"]``; a learner may skip a step that its team
    undid (``master_skips_team_undo``), on either engine.
    """
    return (flags & undone) != 0 and (flags & own_faults) == 0


@rule(reach="called")
def unit_box(v: float) -> float:
    # the observation box [-1, 1]; clipping before the float32 rounding gives what clipping
    # after it does, the rounding being monotonic and both bounds float32 numbers
    return min(max(v, -1.0), 1.0)


@rule
def observe_master(world: BarWorld, mx: float, my: float, obs) -> None:
    """The master's observation, into the float32 buffer ``obs`` (2 values)."""
    obs[0] = unit_box((mx - world.field[0]) * world.x_scale - 1.0)
    obs[1] = unit_box((my - world.field[1]) * world.y_scale - 1.0)


@rule
def observe_slave(world: BarWorld, mx: float, my: float, sx: float, sy: float, obs) -> None:
    """The slave's observation, into the float32 buffer ``obs`` (5 values, or 4 with the relative one)."""
    obs[0] = unit_box((sx - world.field[0]) * world.x_scale - 1.0)
    obs[1] = unit_box((sy - world.field[1]) * world.y_scale - 1.0)
    obs[2] = unit_box((mx - sx) / world.bar_max)
    obs[3] = unit_box((my - sy) / world.bar_max)
    if world.full_slave:
        length = hypot(mx - sx, my - sy)
        obs[4] = unit_box(2.0 * (length - world.bar_min) / (world.bar_max - world.bar_min) - 1.0)


# called: it runs once a trial, and inlined into the trial it made every step slower (a run by about 7 %)
@rule(reach="called")
def team_start(world: BarWorld, rng: np.random.Generator, mx: float, my: float, sx: float, sy: float):
    """The reset's start around the noiseless one ``(mx, my, sx, sy)``: ``(mx, my, sx, sy)``.

    With ``start_noise``, each coordinate moves by a uniform draw from ``rng`` (numpy's
    ``uniform(-noise, noise, size=4)``, draw by draw), redrawn until the team may start
    there, :data:`START_TRIES` times at most; then the noiseless start.
    """
    noise = world.start_noise
    if noise == 0.0:
        return mx, my, sx, sy
    for _ in range(START_TRIES):
        cmx = mx + rng.uniform(-noise, noise)
        cmy = my + rng.uniform(-noise, noise)
        csx = sx + rng.uniform(-noise, noise)
        csy = sy + rng.uniform(-noise, noise)
        if team_may_start(world.field, world.obstacles, cmx, cmy, csx, csy, world.bar_min, world.bar_max):
            return cmx, cmy, csx, csy
    return mx, my, sx, sy


def describe_violation(flags: int, agent: str) -> str | None:
    """The violation ``agent`` took part in, as names joined by ``+``; None when there was none.

    The master answers for its own move and for bar faults only when they undid its move;
    the slave for its own move and for every bar fault (its job is to keep the bar valid).
    """
    if agent == MASTER:
        out, bump, answers_for_bar = MASTER_OUT, MASTER_BUMP, flags & MASTER_UNDONE
    else:
        out, bump, answers_for_bar = SLAVE_OUT, SLAVE_BUMP, flags & SLAVE_UNDONE
    names = []
    if flags & out:
        names.append("out_of_field")
    if flags & bump:
        names.append("obstacle")
    if answers_for_bar:
        names.extend(name for bit, name in BAR_FAULTS if flags & bit)
    return "+".join(names) if names else None
