"""How :class:`rvq.envs.bar_carry.BarCarryEnv` draws a frame: the field, the wall, the trails, the load and the robots."""

from __future__ import annotations

import numpy as np

from rvq.envs.bar_layouts import BarLayout
from rvq.envs.geometry import Point, Rect
from rvq.envs.render import Canvas

_MASTER_COLOUR = (31, 119, 180)
_SLAVE_COLOUR = (230, 120, 20)
_MASTER_TRAIL = (150, 190, 225)
_SLAVE_TRAIL = (245, 195, 150)
# the third robot on: the next colours of matplotlib's tab10, their trails halfway to white
_MORE_COLOURS = ((44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194), (127, 127, 127),
                 (188, 189, 34), (23, 190, 207))
_BAR_COLOUR = (30, 30, 30)
_WALL_COLOUR = (90, 90, 90)
_GOAL_COLOUR = (200, 235, 200)
_ROBOT_RADIUS_DRAWN = 9.0  # field units; robots are points for collisions, discs only on screen


def draw_team(layout: BarLayout, obstacles: np.ndarray, trails, points: tuple[Point, ...]) -> np.ndarray:
    """The frame of a team at ``points`` (master first) with its ``trails``, the wall as ``obstacles`` rows."""
    canvas = Canvas(layout.field)
    canvas.rect(layout.goal, _GOAL_COLOUR)
    for o in obstacles:  # the current wall, which a drawn gate moves
        canvas.rect(Rect(*(float(v) for v in o)), _WALL_COLOUR)
    colours = [robot_colours(k) for k in range(len(points))]
    if len(trails[0]) > 1:
        for trail, (_, trail_colour) in zip(trails, colours):
            canvas.polyline(trail, trail_colour, width=2)
    for k in range(1, len(points)):
        canvas.line(points[k - 1], points[k], _BAR_COLOUR, width=3)
    for k in reversed(range(len(points))):  # the master on top, as with two robots
        canvas.disc(points[k], _ROBOT_RADIUS_DRAWN, colours[k][0])
    return canvas.to_array()


def robot_colours(k: int) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    """Robot ``k``'s colour and its trail's, as :class:`BarCarryEnv` draws them."""
    if k < 2:
        return ((_MASTER_COLOUR, _MASTER_TRAIL), (_SLAVE_COLOUR, _SLAVE_TRAIL))[k]
    colour = _MORE_COLOURS[(k - 2) % len(_MORE_COLOURS)]
    return colour, tuple((c + 255) // 2 for c in colour)
