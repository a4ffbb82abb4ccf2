"""Cart-pole balancing with a continuous force, registered as ``rvq/CartPoleContinuous-v0``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control import utils

from rvq.config import check_positive
from rvq.envs.control import ControlEnv
from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas

_TRACK = (60, 60, 60)
_CART = (40, 40, 40)
_POLE = (200, 130, 70)


class CartPoleContinuousEnv(ControlEnv):
    """
    ## Description

    A pole is hinged to a cart that moves along a frictionless track; the pole starts
    nearly upright and the goal is to keep it up by pushing the cart. The physics is
    Barto, Sutton and Anderson's (1983) cart-pole, with the constants, the equations of
    motion (Florian's corrected form) and the explicit Euler step of Gymnasium's
    `CartPole-v1`; only the action differs: a real-valued force instead of a push of
    fixed size left or right.

    ## Observation Space

    `Box(4,)` float32:

    | index | observation           | min      | max     |
    |-------|-----------------------|----------|---------|
    | 0     | cart position (m)     | -4.8     | 4.8     |
    | 1     | cart velocity (m/s)   | -inf     | inf     |
    | 2     | pole angle (rad)      | -0.4189  | 0.4189  |
    | 3     | pole angular velocity | -inf     | inf     |

    The position and angle bounds are twice the termination limits, so the observation of
    the step that ends an episode is still inside the box. The two velocities have no
    bound in the physics and none in the box.

    ## Action Space

    `Box(-1, 1, (1,), float32)`: the force on the cart is `force_mag * action`, so the
    box spans -10 N to 10 N with the default `force_mag = 10` (CartPole-v1's push). A
    positive force pushes the cart right. Finite actions outside [-1, 1] are clipped to
    it; a NaN or infinite action, or one of another shape, raises `rvq.errors.ActionError`.

    ## Reward

    +1 for every step, including the step on which the episode terminates (as CartPole-v1).

    ## Starting State

    All four state variables uniform in [-0.05, 0.05], drawn from `self.np_random`
    (`reset(options={"low": ..., "high": ...})` changes the interval, as in CartPole-v1).

    ## Episode End

    Terminated when the pole angle leaves [-12, 12] degrees or the cart position leaves
    [-2.4, 2.4]. Truncated after 500 steps by the `TimeLimit` that
    `gymnasium.make("rvq/CartPoleContinuous-v0")` adds; the spec's `reward_threshold` is
    475, CartPole-v1's.

    ## Arguments

    - `force_mag=10.0`: the force in newtons of the action 1.0.
    - `render_mode=None`: `None`, `"rgb_array"` or `"human"`.
    """

    gravity = 9.8
    masscart = 1.0
    masspole = 0.1
    length = 0.5
    """Half the pole's length (m)."""
    tau = 0.02
    """Seconds per step."""
    theta_threshold_radians = 12 * 2 * math.pi / 360
    x_threshold = 2.4
    view = Rect(-3.0, -0.5, 3.0, 1.5)

    def __init__(self, force_mag: float = 10.0, render_mode: str | None = None) -> None:
        super().__init__(render_mode)
        check_positive("force_mag", force_mag)
        self.force_mag = float(force_mag)
        self.total_mass = self.masspole + self.masscart
        self.polemass_length = self.masspole * self.length
        high = np.array([self.x_threshold * 2, np.inf, self.theta_threshold_radians * 2, np.inf], dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.state = np.zeros(4)
        self._terminated = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        low, high = utils.maybe_parse_reset_bounds(options, -0.05, 0.05)
        self.state = self.np_random.uniform(low=low, high=high, size=(4,))
        self._terminated = False
        if self.render_mode == "human":
            self.render()
        return self.state.astype(np.float32), {}

    def step(self, action):
        force = self.force_mag * float(self.clipped_action(action)[0])
        self.state = cartpole_step(self, self.state, force)
        x, theta = self.state[0], self.state[2]
        fallen = bool(x < -self.x_threshold or x > self.x_threshold
                      or theta < -self.theta_threshold_radians or theta > self.theta_threshold_radians)
        # a step past the end is undefined; like CartPole-v1 it earns nothing
        reward = 0.0 if self._terminated else 1.0
        self._terminated = self._terminated or fallen
        if self.render_mode == "human":
            self.render()
        return self.state.astype(np.float32), reward, fallen, False, {}

    def _draw(self, canvas: Canvas) -> None:
        x, theta = float(self.state[0]), float(self.state[2])
        canvas.line((-self.x_threshold, 0.0), (self.x_threshold, 0.0), _TRACK, width=2)
        canvas.rect(Rect(x - 0.25, -0.08, x + 0.25, 0.08), _CART)
        tip = (x + 2 * self.length * math.sin(theta), 2 * self.length * math.cos(theta))
        canvas.line((x, 0.0), tip, _POLE, width=6)


def cartpole_step(p: CartPoleContinuousEnv, state: np.ndarray, force: float) -> np.ndarray:
    """One Euler step of the cart-pole ``state`` (x, x_dot, theta, theta_dot) under ``force`` newtons.

    ``p`` gives the constants. The arithmetic is on numpy float64 scalars in CartPole-v1's
    order, so the same force sequence gives the same bits (tests/envs/test_cartpole_continuous.py).
    """
    x, x_dot, theta, theta_dot = state
    costheta, sintheta = np.cos(theta), np.sin(theta)
    temp = (force + p.polemass_length * np.square(theta_dot) * sintheta) / p.total_mass
    thetaacc = (p.gravity * sintheta - costheta * temp) / (
        p.length * (4.0 / 3.0 - p.masspole * np.square(costheta) / p.total_mass))
    xacc = temp - p.polemass_length * thetaacc * costheta / p.total_mass
    return np.array((x + p.tau * x_dot, x_dot + p.tau * xacc, theta + p.tau * theta_dot,
                     theta_dot + p.tau * thetaacc), dtype=np.float64)
