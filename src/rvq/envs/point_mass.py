"""A point mass pushed to a goal in the plane, registered as ``rvq/PointMass-v0``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from rvq.config import check_finite, check_non_negative, check_positive
from rvq.envs.control import ControlEnv
from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas
from rvq.errors import ConfigError

FIELD = Rect(-1.0, -1.0, 1.0, 1.0)

_BORDER = (40, 40, 40)
_OBSTACLE = (90, 90, 90)
_GOAL = (190, 235, 190)
_MASS = (220, 50, 40)


class PointMassEnv(ControlEnv):
    """
    ## Description

    A unit point mass slides on the square [-1, 1] x [-1, 1] with viscous friction and
    must be pushed into a small goal disc. The action is a force in the plane, so both
    action dimensions matter, and the mass's velocity is part of the state: stopping at
    the goal is not needed, but braking before a wall is.

    ## Observation Space

    `Box(-1, 1, (4,), float32)`: `[x, y, vx, vy]`, the position in the square and the
    velocity (m/s), whose components are limited to [-1, 1] by the dynamics.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: the force `(fx, fy)` in newtons. Finite actions outside
    the box are clipped to it; a NaN or infinite action, or one of another shape, raises
    `rvq.errors.ActionError`.

    ## Transition

    With `dt = 0.05` s, one semi-implicit Euler step: `v <- v + dt (f - damping v)`, each
    component clipped to [-1, 1]; then `p <- p + dt v`. A component of the position that
    would leave the square is stopped at the wall and that component of the velocity set
    to 0 (an inelastic wall).

    ## Reward

    `goal_reward` (1) on the step that ends inside the goal disc, 0 on every other step:
    a sparse reward.

    ## Starting State

    At rest, the position uniform in the square of half-side `start_spread` around
    `start`, drawn from `self.np_random`.

    ## Episode End

    Terminated when the position is within `goal_radius` of `goal` (`info["is_success"]`
    is then true). Truncated after 200 steps by the `TimeLimit` that
    `gymnasium.make("rvq/PointMass-v0")` adds. The spec's `reward_threshold` is 1, the
    return of an episode that reaches the goal.

    `info` holds `is_success` and `distance` (from the position to the goal's centre).

    ## Arguments

    - `goal=(0.6, 0.6)`, `goal_radius=0.15`: the goal disc.
    - `start=(-0.7, -0.7)`, `start_spread=0.1`: the starting square.
    - `damping=0.5`: the viscous friction coefficient (1/s).
    - `goal_reward=1.0`: the reward for reaching the goal.
    - `render_mode=None`: `None`, `"rgb_array"` or `"human"`.
    """

    dt = 0.05
    max_speed = 1.0
    view = FIELD
    obstacles: tuple[Rect, ...] = ()
    """Closed rectangles the mass cannot enter (none here; the obstacle variant adds one)."""

    def __init__(self, goal: Sequence[float] = (0.6, 0.6), goal_radius: float = 0.15,
                 start: Sequence[float] = (-0.7, -0.7), start_spread: float = 0.1, damping: float = 0.5,
                 goal_reward: float = 1.0, render_mode: str | None = None) -> None:
        super().__init__(render_mode)
        self.goal = _point("goal", goal)
        self.start = _point("start", start)
        check_positive("goal_radius", goal_radius)
        check_non_negative("start_spread", start_spread)
        check_non_negative("damping", damping)
        check_finite("goal_reward", goal_reward)
        self.goal_radius, self.start_spread = float(goal_radius), float(start_spread)
        self.damping, self.goal_reward = float(damping), float(goal_reward)
        corners = [(self.start[0] + sx * self.start_spread, self.start[1] + sy * self.start_spread)
                   for sx in (-1, 1) for sy in (-1, 1)]
        if not all(FIELD.contains(c) and not self._blocked(*c) for c in corners):
            raise ConfigError(f"the starting square around {self.start} must lie in the field, off every obstacle")
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.state = np.array([*self.start, 0.0, 0.0])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        offset = self.np_random.uniform(-self.start_spread, self.start_spread, size=2)
        self.state = np.array([self.start[0] + offset[0], self.start[1] + offset[1], 0.0, 0.0])
        if self.render_mode == "human":
            self.render()
        return self.state.astype(np.float32), self._info()

    def step(self, action):
        force = self.clipped_action(action)
        self.state = self.next_state(self.state, force)
        reached = self.distance() <= self.goal_radius
        if self.render_mode == "human":
            self.render()
        return self.state.astype(np.float32), self.goal_reward if reached else 0.0, reached, False, self._info()

    def next_state(self, state: np.ndarray, force: np.ndarray) -> np.ndarray:
        """The state ``dt`` after ``state`` (x, y, vx, vy) under ``force`` (fx, fy), walls and obstacles applied."""
        x, y, vx, vy = (float(v) for v in state)
        vx = min(max(vx + self.dt * (float(force[0]) - self.damping * vx), -self.max_speed), self.max_speed)
        vy = min(max(vy + self.dt * (float(force[1]) - self.damping * vy), -self.max_speed), self.max_speed)
        nx, ny = x + self.dt * vx, y + self.dt * vy
        if not FIELD.x0 <= nx <= FIELD.x1:
            nx, vx = min(max(nx, FIELD.x0), FIELD.x1), 0.0
        if not FIELD.y0 <= ny <= FIELD.y1:
            ny, vy = min(max(ny, FIELD.y0), FIELD.y1), 0.0
        if self._blocked(nx, ny):
            # a step is at most max_speed * dt long, less than an obstacle is thick: stopping before it is exact enough
            return np.array([x, y, 0.0, 0.0])
        return np.array([nx, ny, vx, vy])

    def distance(self) -> float:
        return math.hypot(self.state[0] - self.goal[0], self.state[1] - self.goal[1])

    def _blocked(self, x: float, y: float) -> bool:
        return any(o.contains((x, y)) for o in self.obstacles)

    def _info(self) -> dict[str, Any]:
        distance = self.distance()
        return {"is_success": distance <= self.goal_radius, "distance": distance}

    def _draw(self, canvas: Canvas) -> None:
        canvas.disc(self.goal, self.goal_radius, _GOAL)
        for obstacle in self.obstacles:
            canvas.rect(obstacle, _OBSTACLE)
        canvas.rect(FIELD, _BORDER, fill=False, width=2)
        canvas.disc((float(self.state[0]), float(self.state[1])), 0.04, _MASS)


def _point(name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be two numbers (x, y), got {value!r}") from None
    if not FIELD.contains((x, y)):
        raise ConfigError(f"{name} must lie in the field [-1, 1] x [-1, 1], got {value!r}")
    return (x, y)
