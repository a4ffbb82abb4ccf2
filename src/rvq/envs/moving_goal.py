"""The single robot chasing a moving goal (the paper's Section V: "tracing the dynamic targets").

Registered as ``rvq/NavigationMovingGoal-v0``. The robot, the field and the moves are
:class:`rvq.envs.navigation.NavigationEnv`'s; the goal region keeps its size but its centre
travels along a configured path. The rules are :func:`goal_at` (the centre at a distance
along the path) and :func:`next_goal` (one step of the goal's motion), plain Python over
numbers like the navigation rules; the compiled loops (rvq.compiled) do not run them, so a
run with a moving goal steps the environment in Python with the agent's compiled steps
(rvq.runs.engines).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from rvq.config import check_non_negative, check_unit_interval
from rvq.envs.geometry import Rect
from rvq.envs.layouts import NavigationLayout, check_step_scale
from rvq.envs.navigation import NavigationEnv, observe
from rvq.envs.render import Canvas
from rvq.errors import ConfigError

MOTIONS = ("none", "path", "jump")
STARTS = ("first", "random")
MOVING_OBSERVATIONS = ("polar", "cartesian_polar")

_GOAL_FILL = (190, 235, 190)
_GOAL_EDGE = (40, 150, 40)
_PATH = (150, 200, 150)


def path_lengths(path: Sequence[Sequence[float]]) -> tuple[float, ...]:
    """The cumulative length of ``path`` at each of its points (0 at the first)."""
    out, total = [0.0], 0.0
    for (x0, y0), (x1, y1) in zip(path[:-1], path[1:]):
        total += math.hypot(x1 - x0, y1 - y0)
        out.append(total)
    return tuple(out)


def goal_at(path, lengths, s: float) -> tuple[float, float]:
    """The point ``s`` along the polyline ``path`` (``lengths`` from :func:`path_lengths`), ``s`` in [0, total]."""
    for i in range(1, len(path)):
        if s <= lengths[i] or i == len(path) - 1:
            span = lengths[i] - lengths[i - 1]
            t = 0.0 if span == 0.0 else min(max((s - lengths[i - 1]) / span, 0.0), 1.0)
            (x0, y0), (x1, y1) = path[i - 1], path[i]
            return x0 + t * (x1 - x0), y0 + t * (y1 - y0)
    return float(path[0][0]), float(path[0][1])


def next_goal(motion: str, s: float, direction: float, total: float, speed: float, jump_probability: float,
              rng: np.random.Generator) -> tuple[float, float]:
    """One step of the goal along its path: the new ``(s, direction)``.

    ``path``: ``speed`` along the path in ``direction`` (+1 or -1), turning back at either
    end (a path travelled to and fro). ``jump``: with probability ``jump_probability`` (one
    uniform from ``rng``) a jump to a uniformly drawn point of the path (a second uniform);
    otherwise the goal stays. ``none``: it stays, drawing nothing.
    """
    if motion == "path":
        s += direction * speed
        if s > total:
            s, direction = max(2.0 * total - s, 0.0), -1.0
        elif s < 0.0:
            s, direction = min(-s, total), 1.0
    elif motion == "jump":
        if rng.random() < jump_probability:
            s = rng.uniform(0.0, total)
    return s, direction


class MovingGoalEnv(NavigationEnv):
    """
    ## Description

    :class:`rvq.envs.navigation.NavigationEnv` with a goal that moves: the goal region keeps the
    layout's size, its centre lies on ``goal_path`` (a polyline of goal centres, field units).
    ``goal_motion="path"``: the goal travels the path to and fro, ``goal_speed`` field units
    per step (the robot's `step_length` is 20). ``goal_motion="jump"``: at each step it jumps,
    with probability ``goal_jump_probability``, to a point drawn uniformly along the path, and
    otherwise stays. ``goal_motion="none"``: it stays where the episode put it. Each episode
    starts the goal at the path's first point (``goal_start="first"``) or at a point drawn
    uniformly along it (``"random"``), drawn from ``self.np_random``.

    ## Observation Space

    The goal relative to the robot in polar form, as the paper's Section V suggests:
    ``observation="polar"``, ``Box(-1, 1, (2,))``: the distance to the goal's centre over the
    field's diagonal, times 2, minus 1, and the bearing to it over pi (NavigationEnv's polar
    observation, towards the current goal). ``"cartesian_polar"``, ``Box(-1, 1, (4,))``: the
    robot's position scaled to the field (NavigationEnv's cartesian observation), then the
    same two numbers; a robot that must go round obstacles needs to know where it is.

    ## Transition, reward, episode end

    A step moves the robot as NavigationEnv's does (its noise drawn first) and judges it
    against the goal where it stood; then, unless the episode ended, the goal moves (its
    draws after the robot's). Terminated when the robot ends a move inside the goal region.
    ``info`` is NavigationEnv's plus ``goal``, the goal centre after the step; ``is_success``
    is whether the robot reached the goal on this step.

    ## Arguments

    NavigationEnv's (``layout``, ``step_length``, the noises and rewards, ``bump_terminates``,
    ``render_mode``), and ``observation="polar"``, ``goal_motion="path"``, ``goal_path=None`` (a
    vertical path through the layout's goal centre, over the middle half of the field's height),
    ``goal_speed=4.0``, ``goal_jump_probability=0.02``, ``goal_start="first"``. The path's goal
    regions must stay inside the field, clear of the obstacles and off the start (each leg's
    sweep is checked).

    ``optimal_path_length`` and ``optimal_steps`` are NavigationEnv's, for the layout's goal.
    """

    def __init__(self, layout: str | Path | NavigationLayout = "default", *, observation: str = "polar",
                 goal_motion: str = "path", goal_path: Sequence[Sequence[float]] | None = None,
                 goal_speed: float = 4.0, goal_jump_probability: float = 0.02, goal_start: str = "first",
                 **kwargs: Any) -> None:
        if observation not in MOVING_OBSERVATIONS:
            raise ConfigError(f"observation must be one of {', '.join(MOVING_OBSERVATIONS)} with a moving goal "
                              f"(the goal moves, so it must be observed), got {observation!r}")
        if goal_motion not in MOTIONS:
            raise ConfigError(f"goal_motion must be one of {', '.join(MOTIONS)}, got {goal_motion!r}")
        if goal_start not in STARTS:
            raise ConfigError(f"goal_start must be one of {', '.join(STARTS)}, got {goal_start!r}")
        check_non_negative("goal_speed", goal_speed)
        check_unit_interval("goal_jump_probability", goal_jump_probability)
        super().__init__(layout, observation="polar", **kwargs)
        if goal_speed > 0:  # a goal that stands still (speed 0) is allowed; one faster than the field is not
            check_step_scale(f"layout {self.layout.name!r}", "goal_speed", float(goal_speed), self.layout.field)
        self.observation = observation
        self.goal_motion, self.goal_start = goal_motion, goal_start
        self.goal_speed, self.goal_jump_probability = float(goal_speed), float(goal_jump_probability)
        self.goal_path = _goal_path(self.layout, goal_path)
        self._lengths = path_lengths(self.goal_path)
        g = self.layout.goal
        self._half = (0.5 * (g.x1 - g.x0), 0.5 * (g.y1 - g.y0))
        _check_path(self.layout, self.goal_path, self._half)
        dims = 4 if observation == "cartesian_polar" else 2
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(dims,), dtype=np.float32)
        self._cartesian = self._world._replace(polar=False)
        self._s, self._direction, self._reached = 0.0, 1.0, False
        self._set_goal(0.0)

    # --- Gymnasium API -----------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super(NavigationEnv, self).reset(seed=seed)  # gymnasium.Env's seeding; the placing is below
        start = self.start_of(options)
        total = self._lengths[-1]
        s = self.np_random.uniform(0.0, total) if self.goal_start == "random" and total > 0.0 else 0.0
        self._direction, self._reached = 1.0, False
        self._set_goal(float(s))
        self._place(start)
        if self.render_mode == "human":
            self.render()
        return self._observe(), self._info(bumped=False)

    def step(self, action):
        reward, terminated, bumped = self._move(action)
        self._reached = terminated and not bumped
        if not terminated:
            s, self._direction = next_goal(self.goal_motion, self._s, self._direction, self._lengths[-1],
                                           self.goal_speed, self.goal_jump_probability, self.np_random)
            self._set_goal(s)
        if self.render_mode == "human":
            self.render()
        return self._observe(), reward, terminated, False, self._info(bumped)

    @property
    def goal_centre(self) -> tuple[float, float]:
        return (self._world.goal_centre_x, self._world.goal_centre_y)

    # --- internals ---------------------------------------------------------------------

    def _set_goal(self, s: float) -> None:
        self._s = s
        cx, cy = goal_at(self.goal_path, self._lengths, s)
        hx, hy = self._half
        self._world = self._world._replace(goal=(cx - hx, cy - hy, cx + hx, cy + hy), goal_centre_x=cx,
                                           goal_centre_y=cy)

    def _observe(self) -> np.ndarray:
        obs = np.empty(self.observation_space.shape[0], dtype=np.float32)
        if obs.shape[0] == 4:
            observe(self._cartesian, self._x, self._y, obs[:2])
        observe(self._world, self._x, self._y, obs[-2:])
        return obs

    def _info(self, bumped: bool) -> dict[str, Any]:
        return {"position": (self._x, self._y), "bumped": bumped, "steps": self._steps,
                "distance_travelled": self._travelled, "is_success": self._reached, "goal": self.goal_centre}

    def _draw(self) -> np.ndarray:
        if self._background is None:
            self._background = self._draw_background()
        canvas = self._background.copy()
        goal = Rect(*self._world.goal)
        canvas.rect(goal, _GOAL_FILL)
        canvas.rect(goal, _GOAL_EDGE, fill=False, width=2)
        canvas.polyline(list(self._trail), (40, 90, 200), width=2)
        canvas.disc((self._x, self._y), 0.4 * self.step_length, (220, 50, 40))
        return canvas.to_array()

    def _draw_background(self) -> Canvas:
        layout = self.layout
        canvas = Canvas(layout.field, background=(255, 255, 255))
        for obstacle in layout.obstacles:
            canvas.rect(obstacle, (90, 90, 90))
        if len(self.goal_path) > 1:
            canvas.polyline([tuple(p) for p in self.goal_path], _PATH, width=1)
        canvas.disc(layout.start, 0.3 * self.step_length, (70, 110, 220))
        canvas.rect(layout.field, (40, 40, 40), fill=False, width=2)
        return canvas


def _goal_path(layout: NavigationLayout, path) -> tuple[tuple[float, float], ...]:
    if path is None:
        cx = layout.goal.centre[0]
        f = layout.field
        return ((cx, f.y0 + 0.25 * (f.y1 - f.y0)), (cx, f.y0 + 0.75 * (f.y1 - f.y0)))
    try:
        points = tuple((float(x), float(y)) for x, y in path)
    except (TypeError, ValueError):
        raise ConfigError(f"goal_path must be a list of points [x, y], got {path!r}") from None
    if not points or not all(math.isfinite(v) for p in points for v in p):
        raise ConfigError(f"goal_path must be a non-empty list of finite points [x, y], got {path!r}")
    return points


def _check_path(layout: NavigationLayout, path, half: tuple[float, float]) -> None:
    """Each leg's sweep of the goal region (its bounding box) inside the field, clear of obstacles and the start."""
    f, (hx, hy) = layout.field, half
    legs = list(zip(path, path[1:])) or [(path[0], path[0])]
    for (x0, y0), (x1, y1) in legs:
        box = Rect(min(x0, x1) - hx, min(y0, y1) - hy, max(x0, x1) + hx, max(y0, y1) + hy)
        where = f"goal_path leg ({x0:g}, {y0:g}) -> ({x1:g}, {y1:g})"
        if not (f.x0 <= box.x0 and box.x1 <= f.x1 and f.y0 <= box.y0 and box.y1 <= f.y1):
            raise ConfigError(f"{where}: the goal region leaves the field")
        for o in layout.obstacles:
            if o.x0 < box.x1 and box.x0 < o.x1 and o.y0 < box.y1 and box.y0 < o.y1:
                raise ConfigError(f"{where}: the goal region overlaps obstacle [{o.x0:g}, {o.y0:g}, {o.x1:g}, {o.y1:g}]")
        if box.contains(layout.start):
            raise ConfigError(f"{where}: the goal region reaches the start {layout.start}")
