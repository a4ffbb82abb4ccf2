"""The paper's single-robot task as a Gymnasium environment, registered as ``rvq/Navigation-v0``.

The physics is written once, as rules over plain numbers and a :class:`World`:
:func:`move`, :func:`step_robot`, :func:`observe`, :func:`in_goal`, and :func:`step_robots`
for a batch of robots (the native vector environment, rvq.vector.navigation).
:class:`NavigationEnv` calls them with the spaces, bookkeeping and rendering around them;
the compiled engine (rvq.compiled, through rvq.compiled.rules) compiles the same functions. They
use only what numba compiles: numbers, tuples, NamedTuples of numbers and arrays, loops.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rvq.config import check_finite, check_noise, check_positive
from rvq.envs.geometry import plain_rects, segment_touches_any
from rvq.envs.layouts import NavigationLayout, check_start, check_step_scale, load_layout
from rvq.envs.render import Canvas, close_human, show_human
from rvq.errors import ActionError, ConfigError
from rvq.rule import rule
from rvq.units.numerics import generator_at, hypot

# Enough for the longest sensible episode; the cap only stops an unwrapped env run for
# millions of steps from growing its rendering trail without bound.
MAX_HEADING_NOISE = 2 * math.pi
"""The largest std of the heading noise, radians: beyond a full turn the executed heading is all but
uniform, and far beyond it the noisy heading overflows."""
MAX_DISTANCE_NOISE = 10.0
"""The largest relative std of the executed distance: ten steps' worth of noise per step is already noise alone."""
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


class World(NamedTuple):
    """What the navigation rules read: a :class:`NavigationEnv`'s geometry and parameters.

    ``field`` and ``goal`` are ``(x0, y0, x1, y1)``, ``obstacles`` rows of the same. From
    :meth:`NavigationEnv.world` they are float64 arrays, the form compiled code takes;
    :meth:`plain` turns them into tuples of Python floats, which plain Python iterates
    many times faster (iterating an array yields numpy scalars). The scales are the
    environment's own expressions, so that observations round alike everywhere.
    """

    field: Any
    goal: Any
    obstacles: Any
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

    def plain(self) -> World:
        """The same world with its rectangles as tuples of Python floats (for the rules in plain Python)."""
        return plain_rects(self)


@rule(reach="called")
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
    """
    nx = x + distance * math.cos(heading)
    ny = y + distance * math.sin(heading)
    if not (field[0] <= nx <= field[2] and field[1] <= ny <= field[3]):
        return x, y, True
    if segment_touches_any(x, y, nx, ny, obstacles):
        return x, y, True
    return nx, ny, False


@rule
def in_goal(world: World, x: float, y: float) -> bool:
    g = world.goal
    # & rather than a chain of and: the same bool, without the branches that numba's
    # inlining of this rule warns about (NumbaIRAssumptionWarning)
    return (g[0] <= x) & (x <= g[2]) & (g[1] <= y) & (y <= g[3])


@rule
def step_robot(world: World, rng: np.random.Generator, x: float, y: float, fraction: float, measure: bool = True):
    """:meth:`NavigationEnv.step`'s physics from ``(x, y)`` for the action ``fraction`` (of pi; clipped to [-1, 1]).

    Returns ``(x, y, reward, terminated, bumped, distance moved)``; the noise, when the
    world has any, is drawn from ``rng``: the heading's first, then the distance's. Without
    ``measure`` the distance is 0.0: a loop that measures the moves later, as
    rvq.compiled.episodes.learn_episode does, in batches.
    """
    # min(max(fraction, -1.0), 1.0), NaN and -0.0 alike, in branches: a fifth of the builtins' cost in Python
    if fraction > 1.0:
        fraction = 1.0
    elif fraction < -1.0:
        fraction = -1.0
    heading = fraction * math.pi
    distance = world.step_length
    if world.heading_noise != 0.0:
        heading += world.heading_noise * rng.standard_normal()
    if world.distance_noise != 0.0:
        distance *= max(0.0, 1.0 + world.distance_noise * rng.standard_normal())
    nx, ny, bumped = move(x, y, heading, distance, world.obstacles, world.field)
    if bumped:
        return x, y, world.bump_reward, world.bump_terminates, True, 0.0
    moved = hypot(nx - x, ny - y) if measure else 0.0
    if in_goal(world, nx, ny):
        return nx, ny, world.goal_reward, True, False, moved
    return nx, ny, world.step_reward, False, False, moved


@rule
def observe(world: World, x: float, y: float, obs) -> None:
    """The observation of a robot at ``(x, y)``, into the float32 buffer ``obs`` of shape (2,)."""
    if not world.polar:
        obs[0] = (x - world.field[0]) * world.x_scale - 1.0
        obs[1] = (y - world.field[1]) * world.y_scale - 1.0
    else:
        dx, dy = world.goal_centre_x - x, world.goal_centre_y - y
        obs[0] = hypot(dx, dy) * world.diagonal_scale - 1.0
        obs[1] = math.atan2(dy, dx) / math.pi


@rule
def step_robots(world, generators, fractions, x, y, steps, travelled, reset_next, max_steps,
                obs, rewards, terminated, truncated, bumped, success) -> None:
    """One step of ``n`` robots, each in its own episode, autoreset as Gymnasium 1.x's vector envs do.

    Robot ``i`` (``x[i]``, ``y[i]``, ``steps[i]`` steps and ``travelled[i]`` so far) takes
    :func:`step_robot` on ``fractions[i]``, drawing from ``generator_at(generators, i)``,
    and is truncated at ``max_steps`` steps (``gymnasium.wrappers.TimeLimit``); a robot
    whose episode ended on its previous step (``reset_next[i]``) instead returns to the
    start with reward 0 (the next-step autoreset mode). Writes each robot's observation,
    reward, terminated, truncated, bumped and whether it resets next, and, unless ``success``
    is empty, :func:`in_goal` into it and the distance moved into ``travelled``: only infos
    report them (the distance, CPython's hypot emulated, cost a fifth of a robot's compiled step).
    """
    reports = success.shape[0] > 0
    for i in range(x.shape[0]):
        if reset_next[i]:
            x[i], y[i], steps[i], travelled[i] = world.start_x, world.start_y, 0, 0.0
            rewards[i], terminated[i], truncated[i], bumped[i] = 0.0, False, False, False
        else:
            nx, ny, reward, ended, bump, moved = step_robot(world, generator_at(generators, i), x[i], y[i],
                                                            fractions[i], reports)
            x[i], y[i], steps[i] = nx, ny, steps[i] + 1
            travelled[i] += moved
            rewards[i], terminated[i], bumped[i] = reward, ended, bump
            truncated[i] = steps[i] >= max_steps
        observe(world, x[i], y[i], obs[i])
        if reports:
            success[i] = in_goal(world, x[i], y[i])
        reset_next[i] = terminated[i] or truncated[i]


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
        check_noise("heading_noise", heading_noise, MAX_HEADING_NOISE)
        check_noise("distance_noise", distance_noise, MAX_DISTANCE_NOISE)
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
        check_step_scale(f"layout {self.layout.name!r}", "step_length", float(step_length), self.layout.field)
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
        self._world = self.world().plain()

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
        self._place(self.start_of(options))
        if self.render_mode == "human":
            self.render()
        return self._observe(), self._info(bumped=False)

    def start_of(self, options: dict[str, Any] | None) -> tuple[float, float]:
        """The start ``reset(options=options)`` places the robot at, the options checked."""
        if not options:
            return self.layout.start
        unknown = sorted(set(options) - {"start"})
        if unknown:
            raise ConfigError(f"unknown reset option {unknown[0]!r}; the only option is 'start'")
        if "start" not in options:
            return self.layout.start
        start = _start_point(options["start"])
        check_start(self.layout, start, what="options['start']")
        return start

    def step(self, action):
        reward, terminated, bumped = self._move(action)
        if self.render_mode == "human":
            self.render()
        return self._observe(), reward, terminated, False, self._info(bumped)

    def _move(self, action) -> tuple[float, bool, bool]:
        """The robot's move by :func:`step_robot`, kept in the env's state; ``(reward, terminated, bumped)``."""
        x, y, reward, terminated, bumped, moved = step_robot(
            self._world, self.np_random, self._x, self._y, _action_value(action))
        self._steps += 1
        if not bumped:
            self._travelled += moved
            self._x, self._y = x, y
            self._trail.append((x, y))
        return reward, terminated, bumped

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

    def world(self) -> World:
        """This environment's geometry and parameters as the rules read them, rectangles as float64 arrays.

        What the compiled engine (rvq.compiled) and the native vector environment
        (rvq.vector) step; a fresh copy each call.
        """
        f, g = self.layout.field, self.layout.goal
        return World(
            field=np.array(self.field_bounds, dtype=np.float64), goal=np.array(self.goal_bounds, dtype=np.float64),
            obstacles=self.obstacles_array.copy(), start_x=float(self.layout.start[0]),
            start_y=float(self.layout.start[1]), step_length=self.step_length, heading_noise=self.heading_noise,
            distance_noise=self.distance_noise, goal_reward=self.goal_reward, step_reward=self.step_reward,
            bump_reward=self.bump_reward, bump_terminates=self.bump_terminates, polar=self.observation == "polar",
            x_scale=2.0 / (f.x1 - f.x0), y_scale=2.0 / (f.y1 - f.y0),
            goal_centre_x=float(g.centre[0]), goal_centre_y=float(g.centre[1]),
            diagonal_scale=2.0 / math.hypot(f.x1 - f.x0, f.y1 - f.y0),
        )

    def _place(self, start: tuple[float, float]) -> None:
        self._x, self._y = float(start[0]), float(start[1])
        self._steps = 0
        self._travelled = 0.0
        self._trail: deque[tuple[float, float]] = deque([(self._x, self._y)], maxlen=TRAIL_LIMIT)

    def _observe(self) -> np.ndarray:
        obs = np.empty(2, dtype=np.float32)
        observe(self._world, self._x, self._y, obs)
        return obs

    def _info(self, bumped: bool) -> dict[str, Any]:
        return {
            "position": (self._x, self._y),
            "bumped": bumped,
            "steps": self._steps,
            "distance_travelled": self._travelled,
            "is_success": in_goal(self._world, self._x, self._y),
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


def _action_value(action: Any) -> float:
    """The action as a float; malformed actions raise (:func:`step_robot` clips it to [-1, 1])."""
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
    return value


def _start_point(value: Any) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"options['start'] must be two numbers (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"options['start'] must be finite, got {value!r}")
    return (x, y)
