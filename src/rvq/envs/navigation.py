"""The paper's single-robot task as a Gymnasium environment, registered as ``rvq/Navigation-v0``.

The transition is the pure function :func:`move` over plain floats, so that a compiled
engine can mirror it; :class:`NavigationEnv` wraps it with spaces, rewards and rendering.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rvq.config import check_finite, check_non_negative, check_positive
from rvq.envs.geometry import segment_touches_box
from rvq.envs.layouts import NavigationLayout, check_start, load_layout
from rvq.envs.render import Canvas, close_human, show_human
from rvq.errors import ActionError, ConfigError

# Enough for the longest sensible episode; the cap only stops an unwrapped env run for
# millions of steps from growing its rendering trail without bound.
TRAIL_LIMIT = 10_000
OBSERVATIONS = ("cartesian", "polar")

# Colours of the rendered frame.
_BACKGROUND = (255, 255, 255)
_BORDER = (40, 40, 40)
_OBSTACLE = (90, 90, 90)
_GOAL_FILL = (190, 235, 190)
_GOAL_EDGE = (40, 150, 40)
_OPTIMAL_PATH = (200, 200, 200)
_START = (70, 110, 220)
_TRAIL = (40, 90, 200)
_ROBOT = (220, 50, 40)


def move(
    x: float,
    y: float,
    heading: float,
    distance: float,
    obstacles: np.ndarray | Sequence[Sequence[float]],
    field: Sequence[float],
) -> tuple[float, float, bool]:
    """One move of the robot: ``distance`` along ``heading`` (radians, 0 = +x) from ``(x, y)``.

    ``obstacles`` rows and ``field`` are ``(x0, y0, x1, y1)``. A move whose segment touches
    an obstacle, or ends outside the (convex, closed) field, is a bump: the robot stays at
    ``(x, y)``. Returns ``(new_x, new_y, bumped)``.

    ``obstacles`` is conceptually a float64 array of shape ``(n, 4)``; the environment
    passes the same rows as tuples of Python floats, because iterating a numpy array yields
    numpy scalars whose arithmetic costs many times a float's.
    """
    nx = x + distance * math.cos(heading)
    ny = y + distance * math.sin(heading)
    if not (field[0] <= nx <= field[2] and field[1] <= ny <= field[3]):
        return x, y, True
    for x0, y0, x1, y1 in obstacles:
        if segment_touches_box(x, y, nx, ny, x0, y0, x1, y1):
            return x, y, True
    return nx, ny, False


class NavigationEnv(gym.Env):
    """
    ## Description

    A point robot on the paper's 900 x 500 field (Hwang, Lo and Chen, Section IV.A) must
    reach a goal region while avoiding rectangular obstacles. Each step it is given a
    real-valued heading and moves a fixed distance that way; the paper's RVQ agent
    produces exactly such a continuous direction command. A real robot does not execute
    its command exactly (Section IV.B), which optional Gaussian noise on the executed
    heading and distance models.

    The built-in layouts are `default` (one obstacle between start and goal, as in the
    paper's Figs. 4-5), `empty` and `cluttered`; see `rvq.envs.layouts` for the TOML format.

    ## Observation Space

    `Box(-1, 1, (2,), float32)`, chosen by the `observation` argument:

    | observation   | index 0                                   | index 1                        |
    |---------------|-------------------------------------------|--------------------------------|
    | `"cartesian"` | x scaled to the field: `x / 450 - 1`      | y scaled: `y / 250 - 1`        |
    | `"polar"`     | distance to the goal centre / diagonal * 2 - 1 | bearing to the goal centre / pi |

    (The scalings shown are for the 900 x 500 field.) Polar coordinates are the paper's
    Section V suggestion. Raw field coordinates are in `info["position"]`.

    ## Action Space

    `Box(-1, 1, (1,), float32)`: the heading as a fraction of pi, so 0 moves right (+x),
    0.5 up (+y), -0.5 down and +-1 left. Finite actions outside [-1, 1] are clipped to it;
    a NaN or infinite action, or one of another shape, raises `rvq.errors.ActionError`.

    ## Transition

    The robot moves `step_length` along the heading. With noise, the executed heading is
    `heading + N(0, heading_noise)` and the executed distance `step_length * max(0, 1 +
    N(0, distance_noise))`, drawn from `self.np_random`. A move whose segment touches an
    obstacle, or which would leave the field, is a *bump*: the robot stays where it was.

    ## Reward

    `goal_reward` when the robot ends a move inside the goal region, `bump_reward` on a
    bump, otherwise `step_reward`.

    ## Starting State

    The layout's start point, or `reset(options={"start": (x, y)})` (field coordinates; it
    must lie in the field, off every obstacle and outside the goal region).

    ## Episode End

    Terminated when the robot ends a move inside the goal region, or on a bump when
    `bump_terminates`. Truncated after 500 steps by the `TimeLimit` that
    `gymnasium.make("rvq/Navigation-v0")` adds.

    `info` holds `position` (raw field coordinates), `bumped`, `steps`,
    `distance_travelled` (bumps add nothing) and `is_success`.

    ## Arguments

    - `layout="default"`: a built-in layout name, a path to a layout TOML file, or a
      `NavigationLayout`.
    - `step_length=20.0`: field units moved per step (the paper leaves it open).
    - `heading_noise=0.0`: standard deviation of the noise on the executed heading, radians.
    - `distance_noise=0.0`: relative standard deviation of the noise on the executed distance.
    - `goal_reward=1.0`, `step_reward=-0.01`, `bump_reward=-0.1`: the rewards above.
    - `bump_terminates=False`: whether a bump ends the episode.
    - `observation="cartesian"`: `"cartesian"` or `"polar"`.
    - `render_mode=None`: `None`, `"rgb_array"` (a uint8 frame from `render()`) or
      `"human"` (a matplotlib window updated every step).

    The attributes `optimal_path_length` and `optimal_steps` (its ceiling in steps) give the
    layout's geometric shortest path to the goal region: a lower bound, since that path
    may graze obstacles and the robot may not.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        layout: str | Path | NavigationLayout = "default",
        step_length: float = 20.0,
        heading_noise: float = 0.0,
        distance_noise: float = 0.0,
        goal_reward: float = 1.0,
        step_reward: float = -0.01,
        bump_reward: float = -0.1,
        bump_terminates: bool = False,
        observation: str = "cartesian",
        render_mode: str | None = None,
    ) -> None:
        check_positive("step_length", step_length)
        check_non_negative("heading_noise", heading_noise)
        check_non_negative("distance_noise", distance_noise)
        check_finite("goal_reward", goal_reward)
        check_finite("step_reward", step_reward)
        check_finite("bump_reward", bump_reward)
        if not isinstance(bump_terminates, bool):
            raise ConfigError(f"bump_terminates must be true or false, got {bump_terminates!r}")
        if observation not in OBSERVATIONS:
            raise ConfigError(f"observation must be one of {', '.join(OBSERVATIONS)}, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")

        self.layout = load_layout(layout)
        # Plain Python floats everywhere on the step path (see `move`).
        self.step_length = float(step_length)
        self.heading_noise = float(heading_noise)
        self.distance_noise = float(distance_noise)
        self.goal_reward = float(goal_reward)
        self.step_reward = float(step_reward)
        self.bump_reward = float(bump_reward)
        self.bump_terminates = bump_terminates
        self.observation = observation
        self.render_mode = render_mode

        f, g = self.layout.field, self.layout.goal
        self.field_bounds = (f.x0, f.y0, f.x1, f.y1)
        self.goal_bounds = (g.x0, g.y0, g.x1, g.y1)
        self.obstacles_array = np.array(
            [(o.x0, o.y0, o.x1, o.y1) for o in self.layout.obstacles], dtype=np.float64
        ).reshape(-1, 4)
        self._obstacle_rows = tuple(tuple(row) for row in self.obstacles_array.tolist())
        self._x_scale, self._y_scale = 2.0 / (f.x1 - f.x0), 2.0 / (f.y1 - f.y0)
        self._goal_centre = g.centre
        self._diagonal_scale = 2.0 / math.hypot(f.x1 - f.x0, f.y1 - f.y0)

        self.optimal_path_length, self.optimal_path = self.layout.shortest_path()
        self.optimal_steps = math.ceil(self.optimal_path_length / self.step_length)

        self.observation_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

        self._place(self.layout.start)
        self._background: Canvas | None = None
        self._human_state: dict = {}

    # --- Gymnasium API -----------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = self.layout.start
        if options:
            unknown = sorted(set(options) - {"start"})
            if unknown:
                raise ConfigError(f"unknown reset option {unknown[0]!r}; the only option is 'start'")
            if "start" in options:
                start = _start_point(options["start"])
                check_start(self.layout, start, what="options['start']")
        self._place(start)
        if self.render_mode == "human":
            self.render()
        return self._observe(), self._info(bumped=False)

    def step(self, action):
        heading = _heading_fraction(action) * math.pi
        distance = self.step_length
        if self.heading_noise:
            heading += self.heading_noise * self.np_random.standard_normal()
        if self.distance_noise:
            distance *= max(0.0, 1.0 + self.distance_noise * self.np_random.standard_normal())
        x, y, bumped = move(self._x, self._y, heading, distance, self._obstacle_rows, self.field_bounds)
        self._steps += 1
        terminated = False
        if bumped:
            reward = self.bump_reward
            terminated = self.bump_terminates
        else:
            self._travelled += math.hypot(x - self._x, y - self._y)
            self._x, self._y = x, y
            self._trail.append((x, y))
            gx0, gy0, gx1, gy1 = self.goal_bounds
            if gx0 <= x <= gx1 and gy0 <= y <= gy1:
                reward = self.goal_reward
                terminated = True
            else:
                reward = self.step_reward
        if self.render_mode == "human":
            self.render()
        return self._observe(), reward, terminated, False, self._info(bumped)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render mode; pass render_mode='rgb_array' or 'human' "
                'to gymnasium.make("rvq/Navigation-v0", ...)'
            )
            return None
        frame = self._draw()
        if self.render_mode == "human":
            show_human(frame, self._human_state)
            return None
        return frame

    def close(self) -> None:
        close_human(self._human_state)

    def __getstate__(self) -> dict[str, Any]:
        # An open window cannot be pickled and the background is cheap to redraw.
        state = self.__dict__.copy()
        state["_human_state"] = {}
        state["_background"] = None
        return state

    # --- internals ---------------------------------------------------------------------

    @property
    def position(self) -> tuple[float, float]:
        return (self._x, self._y)

    def _place(self, start: tuple[float, float]) -> None:
        self._x, self._y = float(start[0]), float(start[1])
        self._steps = 0
        self._travelled = 0.0
        self._trail: deque[tuple[float, float]] = deque([(self._x, self._y)], maxlen=TRAIL_LIMIT)

    def _observe(self) -> np.ndarray:
        x0, y0 = self.field_bounds[0], self.field_bounds[1]
        if self.observation == "cartesian":
            values = [(self._x - x0) * self._x_scale - 1.0, (self._y - y0) * self._y_scale - 1.0]
        else:
            dx, dy = self._goal_centre[0] - self._x, self._goal_centre[1] - self._y
            values = [math.hypot(dx, dy) * self._diagonal_scale - 1.0, math.atan2(dy, dx) / math.pi]
        return np.array(values, dtype=np.float32)

    def _info(self, bumped: bool) -> dict[str, Any]:
        gx0, gy0, gx1, gy1 = self.goal_bounds
        return {
            "position": (self._x, self._y),
            "bumped": bumped,
            "steps": self._steps,
            "distance_travelled": self._travelled,
            "is_success": gx0 <= self._x <= gx1 and gy0 <= self._y <= gy1,
        }

    def _draw(self) -> np.ndarray:
        if self._background is None:
            self._background = self._draw_background()
        canvas = self._background.copy()
        canvas.polyline(list(self._trail), _TRAIL, width=2)
        canvas.disc((self._x, self._y), 0.4 * self.step_length, _ROBOT)
        return canvas.to_array()

    def _draw_background(self) -> Canvas:
        layout = self.layout
        canvas = Canvas(layout.field, background=_BACKGROUND)
        canvas.rect(layout.goal, _GOAL_FILL)
        canvas.rect(layout.goal, _GOAL_EDGE, fill=False, width=2)
        for obstacle in layout.obstacles:
            canvas.rect(obstacle, _OBSTACLE)
        canvas.polyline(self.optimal_path, _OPTIMAL_PATH, width=1)
        canvas.disc(layout.start, 0.3 * self.step_length, _START)
        canvas.rect(layout.field, _BORDER, fill=False, width=2)
        return canvas


def _heading_fraction(action: Any) -> float:
    """The action as a float in [-1, 1]; malformed actions raise, out-of-range ones are clipped."""
    if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
        value = float(action[0])
    else:
        try:
            array = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ActionError(f"action must be a number in an array of shape (1,), got {action!r}") from None
        if array.shape != (1,):
            raise ActionError(f"action must have shape (1,), got shape {array.shape}")
        value = float(array[0])
    if not math.isfinite(value):
        raise ActionError(f"action must be finite, got {value}")
    return min(max(value, -1.0), 1.0)


def _start_point(value: Any) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"options['start'] must be two numbers (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"options['start'] must be finite, got {value!r}")
    return (x, y)
