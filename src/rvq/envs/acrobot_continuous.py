"""The acrobot swing-up with a continuous torque, registered as ``rvq/AcrobotContinuous-v0``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control import utils

from rvq.config import check_positive
from rvq.envs.control import ControlEnv, wrap_angle
from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas

_TARGET = (150, 150, 150)
_LINK = (0, 120, 160)
_JOINT = (200, 160, 0)


class AcrobotContinuousEnv(ControlEnv):
    """
    ## Description

    Two links hang in a chain from a fixed pivot; only the joint between them is actuated.
    The goal is to swing the free end above a line one link length over the pivot. The
    dynamics are Sutton and Barto's acrobot (the book's equations, as Gymnasium's
    `Acrobot-v1` integrates them: links of 1 m and 1 kg, centres of mass at 0.5 m, moments
    of inertia 1, g = 9.8, one fourth-order Runge-Kutta step of 0.2 s per action); only the
    action differs: a real-valued torque instead of one of -1, 0 and +1.

    ## Observation Space

    `Box(6,)` float32: `[cos(theta1), sin(theta1), cos(theta2), sin(theta2), theta1_dot,
    theta2_dot]`. theta1 is the first link's angle from straight down, theta2 the second
    link's angle relative to the first (both wrapped to [-pi, pi]). The cosines and sines
    lie in [-1, 1]; the angular velocities are bounded by the dynamics (they are clipped
    after each step) to [-4 pi, 4 pi] and [-9 pi, 9 pi], the box's bounds.

    ## Action Space

    `Box(-1, 1, (1,), float32)`: the torque on the actuated joint is `max_torque * action`
    (N m; 1 by default, the size of Acrobot-v1's torques). Finite actions outside [-1, 1]
    are clipped to it; a NaN or infinite action, or one of another shape, raises
    `rvq.errors.ActionError`.

    ## Reward

    -1 for every step that does not reach the goal, 0 for the step that does (as
    Acrobot-v1). The reward carries no hint of how close the end is to the line.

    ## Starting State

    theta1, theta2 and both angular velocities uniform in [-0.1, 0.1] (drawn from
    `self.np_random` and rounded to float32, as Acrobot-v1 does), i.e. hanging down nearly
    at rest; `reset(options={"low": ..., "high": ...})` changes the interval.

    ## Episode End

    Terminated when the free end's height above the pivot, `-cos(theta1) - cos(theta1 +
    theta2)`, exceeds 1 m. Truncated after 500 steps by the `TimeLimit` that
    `gymnasium.make("rvq/AcrobotContinuous-v0")` adds; the spec's `reward_threshold` is
    -100, Acrobot-v1's.

    ## Arguments

    - `max_torque=1.0`: the torque of the action 1.0, N m.
    - `render_mode=None`: `None`, `"rgb_array"` or `"human"`.
    """

    dt = 0.2
    link_length_1 = 1.0
    link_mass_1 = 1.0
    link_mass_2 = 1.0
    link_com_1 = 0.5
    link_com_2 = 0.5
    link_moi = 1.0
    gravity = 9.8
    max_vel_1 = 4 * math.pi
    max_vel_2 = 9 * math.pi
    view = Rect(-2.2, -2.2, 2.2, 2.2)
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}

    def __init__(self, max_torque: float = 1.0, render_mode: str | None = None) -> None:
        super().__init__(render_mode)
        check_positive("max_torque", max_torque)
        self.max_torque = float(max_torque)
        high = np.array([1.0, 1.0, 1.0, 1.0, self.max_vel_1, self.max_vel_2], dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.state = np.zeros(4)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        low, high = utils.maybe_parse_reset_bounds(options, -0.1, 0.1)
        self.state = self.np_random.uniform(low=low, high=high, size=(4,)).astype(np.float32).astype(np.float64)
        if self.render_mode == "human":
            self.render()
        return self._observe(), {}

    def step(self, action):
        torque = self.max_torque * float(self.clipped_action(action)[0])
        s = rk4_step(self, self.state, torque)
        s[0], s[1] = wrap_angle(s[0]), wrap_angle(s[1])
        s[2] = min(max(s[2], -self.max_vel_1), self.max_vel_1)
        s[3] = min(max(s[3], -self.max_vel_2), self.max_vel_2)
        self.state = s
        terminated = self.tip_height() > 1.0
        if self.render_mode == "human":
            self.render()
        return self._observe(), 0.0 if terminated else -1.0, terminated, False, {}

    def tip_height(self) -> float:
        """The free end's height above the pivot (m): 2 at the top, -2 hanging straight down."""
        theta1, theta2 = self.state[0], self.state[1]
        return float(-np.cos(theta1) - np.cos(theta2 + theta1))

    def _observe(self) -> np.ndarray:
        t1, t2, w1, w2 = self.state
        return np.array([np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), w1, w2], dtype=np.float32)

    def _draw(self, canvas: Canvas) -> None:
        t1, t2 = float(self.state[0]), float(self.state[1])
        elbow = (math.sin(t1), -math.cos(t1))
        tip = (elbow[0] + math.sin(t1 + t2), elbow[1] - math.cos(t1 + t2))
        canvas.line((-2.2, 1.0), (2.2, 1.0), _TARGET, width=1)
        canvas.polyline([(0.0, 0.0), elbow, tip], _LINK, width=8)
        canvas.disc((0.0, 0.0), 0.06, _JOINT)
        canvas.disc(elbow, 0.06, _JOINT)


def derivatives(p: AcrobotContinuousEnv, s: np.ndarray, torque: float) -> np.ndarray:
    """``d/dt`` of the acrobot state ``s`` (theta1, theta2, theta1_dot, theta2_dot) under ``torque``.

    The book's equations (Sutton and Barto, Section 11.3 of the first edition), with the
    terms in the order Acrobot-v1 evaluates them so that the two agree to the bit.
    """
    m1, m2, l1, lc1, lc2, i1, i2, g = (p.link_mass_1, p.link_mass_2, p.link_length_1, p.link_com_1,
                                       p.link_com_2, p.link_moi, p.link_moi, p.gravity)
    theta1, theta2, dtheta1, dtheta2 = s
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(theta2)) + i1 + i2
    d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(theta2)) + i2
    phi2 = m2 * lc2 * g * np.cos(theta1 + theta2 - math.pi / 2.0)
    phi1 = (-m2 * l1 * lc2 * dtheta2**2 * np.sin(theta2) - 2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * np.sin(theta2)
            + (m1 * lc1 + m2 * l1) * g * np.cos(theta1 - math.pi / 2) + phi2)
    ddtheta2 = ((torque + d2 / d1 * phi1 - m2 * l1 * lc2 * dtheta1**2 * np.sin(theta2) - phi2)
                / (m2 * lc2**2 + i2 - d2**2 / d1))
    ddtheta1 = -(d2 * ddtheta2 + phi1) / d1
    return np.array([dtheta1, dtheta2, ddtheta1, ddtheta2])


def rk4_step(p: AcrobotContinuousEnv, s: np.ndarray, torque: float) -> np.ndarray:
    """The state ``p.dt`` seconds after ``s`` under a constant ``torque``: one classical Runge-Kutta step."""
    h = p.dt
    k1 = derivatives(p, s, torque)
    k2 = derivatives(p, s + h / 2.0 * k1, torque)
    k3 = derivatives(p, s + h / 2.0 * k2, torque)
    k4 = derivatives(p, s + h * k3, torque)
    return s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
