"""The bar environment's step (rvq.envs.bar_carry) as numba kernels.

:func:`transition` is ``bar_transition`` line for line; :func:`bar_step` is what
``BarCarryEnv.step`` adds around it (heading noise, the violations each robot answers
for, rewards, termination), and :func:`observe_master` / :func:`observe_slave` are its
``_observations``, and :func:`team_start` its ``reset``'s choice of the starts. The
team's state is four floats held by the caller. Noise comes from
the environment's own Generator, in the reference's order.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.envs import bar_carry as ref
from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.geometry import segment_touches_box
from rvq.fast.jit import helper, leaf
from rvq.fast.numerics import hypot

MASTER_OUT, MASTER_BUMP, SLAVE_OUT, SLAVE_BUMP = ref.MASTER_OUT, ref.MASTER_BUMP, ref.SLAVE_OUT, ref.SLAVE_BUMP
BAR_OBSTACLE, BAR_TOO_SHORT, BAR_TOO_LONG = ref.BAR_OBSTACLE, ref.BAR_TOO_SHORT, ref.BAR_TOO_LONG
SLAVE_UNDONE, MASTER_UNDONE = ref.SLAVE_UNDONE, ref.MASTER_UNDONE
START_TRIES = ref._START_TRIES
# describe_violation(flags, agent) is not None exactly when one of these bits is set: an
# undone move always comes with the bar fault that undid it
MASTER_ANSWERS = MASTER_OUT | MASTER_BUMP | MASTER_UNDONE
SLAVE_ANSWERS = SLAVE_OUT | SLAVE_BUMP | SLAVE_UNDONE


class BarWorld(NamedTuple):
    field: np.ndarray
    obstacles: np.ndarray
    goal: np.ndarray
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


def bar_world(env: BarCarryEnv) -> BarWorld:
    cfg, layout = env.config, env.layout
    fx0, fy0, fx1, fy1 = env._field
    g = layout.goal
    return BarWorld(
        field=np.array(env._field, dtype=np.float64), obstacles=np.ascontiguousarray(env.obstacle_array).reshape(-1, 4),
        goal=np.array([g.x0, g.y0, g.x1, g.y1], dtype=np.float64), finish_x=float(layout.finish_x),
        master_start_x=float(env.master_start[0]), master_start_y=float(env.master_start[1]),
        slave_start_x=float(env.slave_start[0]), slave_start_y=float(env.slave_start[1]),
        master_step=float(cfg.master_step), slave_step=float(cfg.slave_step),
        bar_min=float(env.bar_min), bar_max=float(env.bar_max), goal_reward=float(cfg.goal_reward),
        step_reward=float(cfg.step_reward), violation_reward=float(cfg.violation_reward),
        max_cycles=int(env.max_cycles), start_noise=float(cfg.start_noise), heading_noise=float(cfg.heading_noise),
        full_slave=cfg.slave_observation == "full",
        # the same Python expressions as _observations, so the scales round alike
        x_scale=2.0 / (fx1 - fx0), y_scale=2.0 / (fy1 - fy0),
    )


@leaf
def _touches_any(px, py, qx, qy, obstacles):
    for i in range(obstacles.shape[0]):
        o = obstacles[i]
        if segment_touches_box(px, py, qx, qy, o[0], o[1], o[2], o[3]):
            return True
    return False


@leaf
def _bar_fault(mx, my, sx, sy, bar_min, bar_max, obstacles):
    length = hypot(mx - sx, my - sy)
    fault = 0
    if length < bar_min:
        fault |= BAR_TOO_SHORT
    elif length > bar_max:
        fault |= BAR_TOO_LONG
    if _touches_any(mx, my, sx, sy, obstacles):
        fault |= BAR_OBSTACLE
    return fault


@leaf
def transition(mx, my, sx, sy, master_heading, slave_heading, master_step, slave_step, bar_min, bar_max,
               fx0, fy0, fx1, fy1, obstacles):
    """bar_transition: ``(mx, my, sx, sy, flags)`` after one simultaneous move."""
    flags = 0
    nmx = mx + master_step * math.cos(master_heading)
    nmy = my + master_step * math.sin(master_heading)
    if not (fx0 <= nmx <= fx1 and fy0 <= nmy <= fy1):
        flags |= MASTER_OUT
        nmx, nmy = mx, my
    elif _touches_any(mx, my, nmx, nmy, obstacles):
        flags |= MASTER_BUMP
        nmx, nmy = mx, my
    nsx = sx + slave_step * math.cos(slave_heading)
    nsy = sy + slave_step * math.sin(slave_heading)
    if not (fx0 <= nsx <= fx1 and fy0 <= nsy <= fy1):
        flags |= SLAVE_OUT
        nsx, nsy = sx, sy
    elif _touches_any(sx, sy, nsx, nsy, obstacles):
        flags |= SLAVE_BUMP
        nsx, nsy = sx, sy
    fault = _bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
    if fault:
        flags |= fault | SLAVE_UNDONE
        if nsx != sx or nsy != sy:
            nsx, nsy = sx, sy
            fault = _bar_fault(nmx, nmy, nsx, nsy, bar_min, bar_max, obstacles)
        if fault:
            flags |= fault | MASTER_UNDONE
            nmx, nmy = mx, my
    return nmx, nmy, nsx, nsy, flags


@leaf
def _robot_may_stand(field, obstacles, x, y):
    # check_robot_position without the error: inside the field, in no obstacle
    if not (field[0] <= x <= field[2] and field[1] <= y <= field[3]):
        return False
    for i in range(obstacles.shape[0]):
        o = obstacles[i]
        if o[0] <= x <= o[2] and o[1] <= y <= o[3]:
            return False
    return True


@leaf
def _team_may_start(field, obstacles, mx, my, sx, sy, bar_min, bar_max):
    """check_team_start without the error (math.dist is CPython's hypot of the differences)."""
    if not (_robot_may_stand(field, obstacles, mx, my) and _robot_may_stand(field, obstacles, sx, sy)):
        return False
    if not bar_min <= hypot(mx - sx, my - sy) <= bar_max:
        return False
    return not _touches_any(mx, my, sx, sy, obstacles)


@leaf
def team_start(world, rng):
    """BarCarryEnv._start without options: ``(mx, my, sx, sy)``, drawing the start noise from ``rng``.

    Not inlined: it runs once a trial, and inlined into the trial it made every step slower
    (a whole run by about 7%, as measured).
    """
    mx, my, sx, sy = world.master_start_x, world.master_start_y, world.slave_start_x, world.slave_start_y
    noise = world.start_noise
    if noise == 0.0:
        return mx, my, sx, sy
    for _ in range(START_TRIES):
        # uniform(-noise, noise, size=4), in the order dmx, dmy, dsx, dsy
        dmx = rng.uniform(-noise, noise)
        dmy = rng.uniform(-noise, noise)
        dsx = rng.uniform(-noise, noise)
        dsy = rng.uniform(-noise, noise)
        cmx, cmy, csx, csy = mx + dmx, my + dmy, sx + dsx, sy + dsy
        if _team_may_start(world.field, world.obstacles, cmx, cmy, csx, csy, world.bar_min, world.bar_max):
            return cmx, cmy, csx, csy
    return mx, my, sx, sy


@leaf
def _unit_box(v):
    # np.clip of the float32 observation to [-1, 1]
    return min(max(np.float32(v), np.float32(-1.0)), np.float32(1.0))


@helper
def observe_master(world, mx, my, obs):
    obs[0] = _unit_box((mx - world.field[0]) * world.x_scale - 1.0)
    obs[1] = _unit_box((my - world.field[1]) * world.y_scale - 1.0)


@helper
def observe_slave(world, mx, my, sx, sy, obs):
    obs[0] = _unit_box((sx - world.field[0]) * world.x_scale - 1.0)
    obs[1] = _unit_box((sy - world.field[1]) * world.y_scale - 1.0)
    obs[2] = _unit_box((mx - sx) / world.bar_max)
    obs[3] = _unit_box((my - sy) / world.bar_max)
    if world.full_slave:
        length = hypot(mx - sx, my - sy)
        obs[4] = _unit_box(2.0 * (length - world.bar_min) / (world.bar_max - world.bar_min) - 1.0)


@helper
def bar_step(world, rng, mx, my, sx, sy, steps, master_action, slave_action):
    """BarCarryEnv.step from the team at ``(mx, my, sx, sy)`` after ``steps`` earlier steps.

    Returns ``(mx, my, sx, sy, flags, master_reward, slave_reward, terminated, truncated)``.
    """
    master_heading = np.float64(master_action[0]) * math.pi
    slave_heading = np.float64(slave_action[0]) * math.pi
    if world.heading_noise > 0.0:
        # normal(0, s, size=2): loc + scale * standard_normal, master's first
        noise_m = 0.0 + world.heading_noise * rng.standard_normal()
        noise_s = 0.0 + world.heading_noise * rng.standard_normal()
        master_heading += noise_m
        slave_heading += noise_s
    f = world.field
    mx, my, sx, sy, flags = transition(mx, my, sx, sy, master_heading, slave_heading, world.master_step,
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
