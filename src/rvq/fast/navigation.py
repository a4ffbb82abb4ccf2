"""The navigation environment's step (rvq.envs.navigation) as numba kernels.

Line for line the reference's ``move`` and ``NavigationEnv.step`` (segment-box contact is the
reference's own rvq.envs.geometry.segment_touches_box, compiled through rvq.fast.rules),
over a :class:`World` read from a reference environment and a position held by the caller.
Noise is drawn from the environment's own Generator, in the reference's order.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rvq.envs.geometry import segment_touches_box
from rvq.envs.navigation import NavigationEnv
from rvq.fast.jit import helper, leaf
from rvq.fast.numerics import hypot


class World(NamedTuple):
    field: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    start_x: float
    start_y: float
    step_length: float
    heading_noise: float
    distance_noise: float
    goal_reward: float
    step_reward: float
    bump_reward: float
    bump_terminates: bool
    polar: bool
    x_scale: float
    y_scale: float
    goal_centre_x: float
    goal_centre_y: float
    diagonal_scale: float


def world_of(env: NavigationEnv) -> World:
    # the environment's own precomputed scales, so that observations round alike
    return World(
        field=np.array(env.field_bounds, dtype=np.float64), goal=np.array(env.goal_bounds, dtype=np.float64),
        obstacles=np.ascontiguousarray(env.obstacles_array, dtype=np.float64).reshape(-1, 4),
        start_x=float(env.layout.start[0]), start_y=float(env.layout.start[1]),
        step_length=env.step_length, heading_noise=env.heading_noise, distance_noise=env.distance_noise,
        goal_reward=env.goal_reward, step_reward=env.step_reward, bump_reward=env.bump_reward,
        bump_terminates=bool(env.bump_terminates), polar=env.observation == "polar",
        x_scale=env._x_scale, y_scale=env._y_scale,
        goal_centre_x=float(env._goal_centre[0]), goal_centre_y=float(env._goal_centre[1]),
        diagonal_scale=env._diagonal_scale,
    )


@leaf
def move(x, y, heading, distance, obstacles, field):
    nx = x + distance * math.cos(heading)
    ny = y + distance * math.sin(heading)
    if not (field[0] <= nx <= field[2] and field[1] <= ny <= field[3]):
        return x, y, True
    for i in range(obstacles.shape[0]):
        o = obstacles[i]
        if segment_touches_box(x, y, nx, ny, o[0], o[1], o[2], o[3]):
            return x, y, True
    return nx, ny, False


@helper
def in_goal(world, x, y):
    g = world.goal
    return g[0] <= x <= g[2] and g[1] <= y <= g[3]


@helper
def observe(world, x, y, obs):
    """NavigationEnv._observe into the float32 buffer ``obs``."""
    x0, y0 = world.field[0], world.field[1]
    if not world.polar:
        obs[0] = np.float32((x - x0) * world.x_scale - 1.0)
        obs[1] = np.float32((y - y0) * world.y_scale - 1.0)
    else:
        dx, dy = world.goal_centre_x - x, world.goal_centre_y - y
        obs[0] = np.float32(hypot(dx, dy) * world.diagonal_scale - 1.0)
        obs[1] = np.float32(math.atan2(dy, dx) / math.pi)


@helper
def step(world, rng, x, y, action):
    """NavigationEnv.step from ``(x, y)``: ``(x, y, reward, terminated, bumped, distance moved)``."""
    fraction = np.float64(action[0])
    heading = min(max(fraction, -1.0), 1.0) * math.pi
    distance = world.step_length
    if world.heading_noise != 0.0:
        heading += world.heading_noise * rng.standard_normal()
    if world.distance_noise != 0.0:
        distance *= max(0.0, 1.0 + world.distance_noise * rng.standard_normal())
    nx, ny, bumped = move(x, y, heading, distance, world.obstacles, world.field)
    if bumped:
        return x, y, world.bump_reward, world.bump_terminates, True, 0.0
    moved = hypot(nx - x, ny - y)
    if in_goal(world, nx, ny):
        return nx, ny, world.goal_reward, True, False, moved
    return nx, ny, world.step_reward, False, False, moved
