"""A two-link arm reaching for a target in the plane, registered as ``rvq/PlanarReacher-v0``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from rvq.config import check_non_negative
from rvq.envs.control import ControlEnv, wrap_angle
from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas

_TARGET = (40, 150, 40)
_LINK = (0, 120, 160)
_JOINT = (200, 160, 0)


class PlanarReacherEnv(ControlEnv):
    """
    ## Description

    A two-link arm, its base fixed at the origin and each link 0.5 long, must bring its
    fingertip to a target drawn anew each episode anywhere it can reach. Each joint has a
    motor. The joints are driven independently: each is a damped rotor whose angular
    acceleration is the commanded one minus friction (no inertial coupling between the
    links, no gravity), which keeps the physics simple while the geometry, the mapping
    from joint angles to the fingertip, is the nonlinear part of the task.

    ## Observation Space

    `Box(8,)` float32: `[cos(q1), sin(q1), cos(q2), sin(q2), w1, w2, dx, dy]`. q1 is the
    first link's angle from the +x axis, q2 the second's relative to the first; w1 and
    w2 their angular velocities (rad/s), which the dynamics keep in [-4, 4]; (dx, dy)
    the target minus the fingertip, in [-2, 2] (both lie within 1 of the origin). Every
    bound is finite.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: the two joints' commanded angular accelerations, as
    fractions of 10 rad/s^2. Finite actions outside the box are clipped to it; a NaN or
    infinite action, or one of another shape, raises `rvq.errors.ActionError`.

    ## Transition

    With `dt = 0.05` s, per joint: `w <- w + dt (10 a - 2 w)`, clipped to [-4, 4]; then
    `q <- q + dt w`, wrapped to [-pi, pi]. The fingertip is at
    `0.5 (cos q1, sin q1) + 0.5 (cos(q1 + q2), sin(q1 + q2))`.

    ## Reward

    Dense: minus the fingertip's distance to the target, minus `control_cost` times the
    squared norm of the (clipped) action, every step.

    ## Starting State

    Both joint angles uniform in [-0.1, 0.1] (the arm stretched along +x), at rest. The
    target at a distance uniform in [0.2, 0.9] from the origin, in a direction uniform
    in [-pi, pi]. All drawn from `self.np_random`.

    ## Episode End

    Never terminated; truncated after 100 steps by the `TimeLimit` that
    `gymnasium.make("rvq/PlanarReacher-v0")` adds. `info["is_success"]` is whether the
    fingertip is within `tolerance` of the target; `info["distance"]` is that distance.

    ## Arguments

    - `control_cost=0.1`: the weight of the squared action in the reward.
    - `tolerance=0.05`: the distance that counts as reaching the target.
    - `render_mode=None`: `None`, `"rgb_array"` or `"human"`.
    """

    dt = 0.05
    link_length = 0.5
    max_acceleration = 10.0
    damping = 2.0
    max_speed = 4.0
    view = Rect(-1.1, -1.1, 1.1, 1.1)

    def __init__(self, control_cost: float = 0.1, tolerance: float = 0.05, render_mode: str | None = None) -> None:
        super().__init__(render_mode)
        check_non_negative("control_cost", control_cost)
        check_non_negative("tolerance", tolerance)
        self.control_cost, self.tolerance = float(control_cost), float(tolerance)
        high = np.array([1.0, 1.0, 1.0, 1.0, self.max_speed, self.max_speed, 2.0, 2.0], dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.joints = np.zeros(4)
        """q1, q2, w1, w2."""
        self.target = (0.5, 0.0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        q1, q2 = self.np_random.uniform(-0.1, 0.1, size=2)
        self.joints = np.array([q1, q2, 0.0, 0.0])
        radius, bearing = self.np_random.uniform(0.2, 0.9), self.np_random.uniform(-math.pi, math.pi)
        self.target = (radius * math.cos(bearing), radius * math.sin(bearing))
        if self.render_mode == "human":
            self.render()
        return self._observe(), self._info()

    def step(self, action):
        a = self.clipped_action(action)
        q1, q2, w1, w2 = (float(v) for v in self.joints)
        w1, w2 = self._spin(w1, float(a[0])), self._spin(w2, float(a[1]))
        self.joints = np.array([wrap_angle(q1 + self.dt * w1), wrap_angle(q2 + self.dt * w2), w1, w2])
        reward = -self.distance() - self.control_cost * float(a[0] ** 2 + a[1] ** 2)
        if self.render_mode == "human":
            self.render()
        return self._observe(), reward, False, False, self._info()

    def _spin(self, w: float, a: float) -> float:
        w += self.dt * (self.max_acceleration * a - self.damping * w)
        return min(max(w, -self.max_speed), self.max_speed)

    def elbow_and_tip(self) -> tuple[tuple[float, float], tuple[float, float]]:
        q1, q2 = float(self.joints[0]), float(self.joints[1])
        elbow = (self.link_length * math.cos(q1), self.link_length * math.sin(q1))
        return elbow, (elbow[0] + self.link_length * math.cos(q1 + q2), elbow[1] + self.link_length * math.sin(q1 + q2))

    def distance(self) -> float:
        tip = self.elbow_and_tip()[1]
        return math.hypot(self.target[0] - tip[0], self.target[1] - tip[1])

    def _observe(self) -> np.ndarray:
        q1, q2, w1, w2 = self.joints
        tip = self.elbow_and_tip()[1]
        return np.array([math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2), w1, w2,
                         self.target[0] - tip[0], self.target[1] - tip[1]], dtype=np.float32)

    def _info(self) -> dict[str, Any]:
        distance = self.distance()
        return {"is_success": distance <= self.tolerance, "distance": distance}

    def _draw(self, canvas: Canvas) -> None:
        elbow, tip = self.elbow_and_tip()
        canvas.disc(self.target, max(self.tolerance, 0.03), _TARGET)
        canvas.polyline([(0.0, 0.0), elbow, tip], _LINK, width=8)
        canvas.disc((0.0, 0.0), 0.04, _JOINT)
        canvas.disc(elbow, 0.04, _JOINT)
