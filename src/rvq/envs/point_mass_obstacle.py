"""A point mass pushed around a wall to a goal, registered as ``rvq/PointMassObstacle-v0``."""

from __future__ import annotations

from collections.abc import Sequence

from rvq.envs.geometry import Rect
from rvq.envs.point_mass import PointMassEnv

WALL = Rect(-1.0, -0.1, 0.4, 0.1)


class PointMassObstacleEnv(PointMassEnv):
    """
    ## Description

    The point mass of `rvq/PointMass-v0` (`rvq.envs.point_mass`) on the same square, with
    a wall between its start and its goal: the wall runs from the left edge to x = 0.4
    at heights -0.1 to 0.1, so the mass, starting at the bottom left, must go right
    through the gap, then back left to the goal at the top left. Pushing straight at
    the goal ends against the wall.

    ## Observation Space

    `Box(-1, 1, (4,), float32)`: `[x, y, vx, vy]`, as in `rvq/PointMass-v0`.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: the force `(fx, fy)` in newtons, clipped to the box.

    ## Transition

    That of `rvq/PointMass-v0`; besides, a step that would end inside the wall (the
    closed rectangle [-1, 0.4] x [-0.1, 0.1]) leaves the mass where it was and stops it
    (both velocity components 0).

    ## Reward

    `goal_reward` (1) on the step that ends inside the goal disc, 0 on every other step.

    ## Starting State

    At rest, uniform in the square of half-side 0.1 around (-0.6, -0.6), drawn from
    `self.np_random`.

    ## Episode End

    Terminated when the position is within `goal_radius` (0.15) of the goal (-0.6, 0.6)
    (`info["is_success"]`). Truncated after 300 steps by the `TimeLimit` that
    `gymnasium.make("rvq/PointMassObstacle-v0")` adds. The spec's `reward_threshold` is
    1, the return of an episode that reaches the goal.

    ## Arguments

    Those of `rvq/PointMass-v0`, with the defaults `goal=(-0.6, 0.6)` and
    `start=(-0.6, -0.6)`.
    """

    obstacles = (WALL,)

    def __init__(self, goal: Sequence[float] = (-0.6, 0.6), goal_radius: float = 0.15,
                 start: Sequence[float] = (-0.6, -0.6), start_spread: float = 0.1, damping: float = 0.5,
                 goal_reward: float = 1.0, render_mode: str | None = None) -> None:
        super().__init__(goal=goal, goal_radius=goal_radius, start=start, start_spread=start_spread,
                         damping=damping, goal_reward=goal_reward, render_mode=render_mode)
