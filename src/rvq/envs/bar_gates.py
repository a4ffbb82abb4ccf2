"""The bar task with a gate drawn at every reset (Section V's "cooperation may fail at some other cases").

The paper trains and tests the team on one gate. Section V warns that "the master doesn't
know the existence of the slave ... this cooperation may fail at some other cases"; drawing
the gate's position and width anew at every reset, and holding a band of positions out of
training, asks whether the team learned to pass *a* gate or only *the* gate.

:class:`GateDraw` is the draw's configuration as numbers; :func:`draw_gate` the draw,
:func:`gate_wall` the wall's rows around a drawn gate and :func:`observe_gate` what a
robot sees of it. They are rules over plain numbers like rvq.envs.bar_rules', but the
compiled loops (rvq.compiled) do not run them: a run with a drawn gate steps the environment
in Python, with the agents' compiled steps (rvq.runs.engines), so these stay plain Python.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rvq.envs.bar_layouts import BarLayout
from rvq.envs.bar_rules import unit_box
from rvq.errors import ConfigError


class GateDraw(NamedTuple):
    """How a reset draws the gate: centre y in ``[y_low, y_high]``, width in ``[width_low, width_high]``.

    Training draws (``held_out`` False) skip the band ``(held_low, held_high)`` when it is
    not empty (``held_low < held_high``); held-out draws take the band alone.
    """

    y_low: float
    y_high: float
    held_low: float
    held_high: float
    held_out: bool
    width_low: float
    width_high: float


def draw_gate(draw: GateDraw, rng: np.random.Generator) -> tuple[float, float]:
    """``(centre_y, width)`` of the next gate, from ``rng``: the centre's uniform first, then the width's.

    A training draw is uniform over ``[y_low, y_high]`` minus the held-out band (one uniform
    over the two bands' total length, mapped onto them); a range of zero length is its one
    value and draws nothing.
    """
    if draw.held_out:
        centre = _uniform(rng, draw.held_low, draw.held_high)
    elif draw.held_low < draw.held_high:
        below = draw.held_low - draw.y_low
        u = rng.uniform(0.0, below + draw.y_high - draw.held_high)
        centre = draw.y_low + u if u < below else draw.held_high + (u - below)
    else:
        centre = _uniform(rng, draw.y_low, draw.y_high)
    return centre, _uniform(rng, draw.width_low, draw.width_high)


def _uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return low if low == high else float(rng.uniform(low, high))


def gate_wall(other_rows, gx0: float, gx1: float, fy0: float, fy1: float, centre: float,
              width: float) -> tuple[tuple[float, ...], ...]:
    """The obstacle rows with the wall ``[gx0, gx1]`` cut by a gate of ``width`` centred at ``centre``.

    ``other_rows`` are the layout's obstacles that are not wall; the wall's two pieces
    follow them (a piece of no height is left out).
    """
    low, high = centre - 0.5 * width, centre + 0.5 * width
    rows = [tuple(float(v) for v in row) for row in other_rows]
    if low > fy0:
        rows.append((gx0, fy0, gx1, low))
    if high < fy1:
        rows.append((gx0, high, gx1, fy1))
    return tuple(rows)


def observe_gate(obs, height_at: int, width_at: int, y: float, centre: float, width: float, y_scale: float,
                 width_low: float, width_high: float) -> None:
    """What a robot at height ``y`` sees of the gate, into ``obs``.

    At ``height_at``, the gate centre's height relative to the robot, on the scale of the positions
    (``y_scale``, 2 / field height) and clipped to [-1, 1]; at ``width_at``, when widths vary, the width
    mapped from ``[width_low, width_high]`` to [-1, 1]. (The gate's x is the layout's: the robot's own x
    says it.) Appended after the robot's own observation, or, in the gate's frame, at ``height_at = 1``
    in place of the robot's height above the field's floor.
    """
    obs[height_at] = unit_box((centre - y) * y_scale)
    if width_low < width_high:
        obs[width_at] = unit_box(2.0 * (width - width_low) / (width_high - width_low) - 1.0)


def gate_observations(width_low: float, width_high: float, frame: bool = False) -> int:
    """How many numbers :func:`observe_gate` adds to a robot's observation (in the gate's frame, one fewer)."""
    return (2 if width_low < width_high else 1) - int(frame)


def split_wall(layout: BarLayout, y_range: tuple[float, float], width_range: tuple[float, float]):
    """The layout's obstacles that are not its wall, checked for a drawn gate; a ConfigError otherwise.

    The wall is every obstacle exactly as wide as the gate, in its column; it is redrawn
    around each gate. Every gate the ranges allow must fit in the field, and no other obstacle
    may stand in the wall's column (it could block a gate drawn there).
    """
    gate, field = layout.gate, layout.field
    wall = [o for o in layout.obstacles if (o.x0, o.x1) == (gate.x0, gate.x1)]
    others = [o for o in layout.obstacles if (o.x0, o.x1) != (gate.x0, gate.x1)]
    where = f"layout '{layout.name}'"
    if not wall:
        raise ConfigError(f"{where}: a drawn gate needs a wall, obstacles exactly as wide as the gate "
                          f"(x from {gate.x0:g} to {gate.x1:g}); there are none")
    for o in others:
        if o.x0 < gate.x1 and gate.x0 < o.x1:
            raise ConfigError(f"{where}: obstacle [{o.x0:g}, {o.y0:g}, {o.x1:g}, {o.y1:g}] stands in the wall's "
                              f"column, where a drawn gate could open")
    half = 0.5 * width_range[1]
    if y_range[0] - half < field.y0 or y_range[1] + half > field.y1:
        raise ConfigError(f"{where}: gates centred in [{y_range[0]:g}, {y_range[1]:g}] up to {width_range[1]:g} wide "
                          f"do not fit the field's height [{field.y0:g}, {field.y1:g}]")
    return tuple((o.x0, o.y0, o.x1, o.y1) for o in others)
