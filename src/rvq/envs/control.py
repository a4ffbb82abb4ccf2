"""What the small continuous-control environments share: the action check, rendering, wrapping angles.

:class:`ControlEnv` is a ``gymnasium.Env`` whose subclasses write the physics and a
``_draw(canvas)`` of the current state; it checks the render mode, clips a box action and
hands ``render()`` a :class:`~rvq.envs.render.Canvas` of the subclass's ``view``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas, close_human, show_human
from rvq.errors import ActionError, ConfigError


class ControlEnv(gym.Env):
    """A continuous-control task drawn on a numpy canvas; subclasses set ``view``, ``action_space``, ``_draw``."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}
    view: Rect = Rect(-1.0, -1.0, 1.0, 1.0)
    """The part of the plane a frame shows (the canvas's field)."""
    frame_width: int = 480

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._human_state: dict = {}

    def clipped_action(self, action: Any) -> np.ndarray:
        """``action`` as float64, clipped to the action box; a malformed one raises ``ActionError``.

        Finite values outside the box are clipped (as the environments document); NaN, an
        infinity or another shape is refused rather than silently turned into a force.
        """
        space = self.action_space
        try:
            array = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ActionError(f"action must be numbers in an array of shape {space.shape}, got {action!r}") from None
        if array.shape != space.shape:
            raise ActionError(f"action must have shape {space.shape}, got shape {array.shape}")
        if not np.all(np.isfinite(array)):
            raise ActionError(f"action must be finite, got {array.tolist()}")
        return np.clip(array, space.low.astype(np.float64), space.high.astype(np.float64))

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render mode; pass render_mode='rgb_array' or 'human'")
            return None
        canvas = Canvas(self.view, width_px=self.frame_width)
        self._draw(canvas)
        frame = canvas.to_array()
        if self.render_mode == "human":
            show_human(frame, self._human_state)
            return None
        return frame

    def _draw(self, canvas: Canvas) -> None:
        raise NotImplementedError

    def close(self) -> None:
        close_human(self._human_state)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_human_state"] = {}  # an open window cannot be pickled
        return state


def wrap_angle(angle: float) -> float:
    """``angle`` moved by whole turns into [-pi, pi] (a value already inside is returned unchanged)."""
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle < -math.pi:
        angle += 2.0 * math.pi
    return angle
