"""The checks of what a caller hands :class:`rvq.envs.bar_carry.BarCarryEnv`: actions and reset options."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from rvq.envs.geometry import Point
from rvq.errors import ActionError, ConfigError


def action_value(agent: str, actions: Mapping[str, Any]) -> float:
    """``agent``'s action as a float (the heading in fractions of pi), refusing malformed input."""
    if agent not in actions:
        raise ActionError(f"no action given for {agent}")
    action = actions[agent]
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ActionError(f"action for {agent} must be a number or an array of shape (1,), got {action!r}") from None
    if values.size != 1 or values.ndim > 1:
        raise ActionError(f"action for {agent} must have shape (1,), got shape {values.shape}")
    value = float(values.reshape(-1)[0])
    if not math.isfinite(value):
        raise ActionError(f"action for {agent} is not finite: {value}")
    return value


def option_point(options: Mapping[str, Any], key: str, default: Point) -> Point:
    """The reset option ``key``, a point ``(x, y)``, or ``default`` when it is not given."""
    if key not in options:
        return default
    value = options[key]
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"reset option {key} must be a pair of numbers (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"reset option {key} must be finite, got {value!r}")
    return (x, y)


def option_points(value: Any, n_robots: int) -> tuple[Point, ...]:
    """The reset option ``starts``: one point ``(x, y)`` a robot, master first."""
    try:
        points = tuple((float(x), float(y)) for x, y in value)
    except (TypeError, ValueError):
        raise ConfigError(f"reset option starts must be {n_robots} pairs of numbers (x, y), got {value!r}") from None
    if len(points) != n_robots or not all(math.isfinite(v) for p in points for v in p):
        raise ConfigError(f"reset option starts must be {n_robots} finite pairs (x, y), got {value!r}")
    return points
