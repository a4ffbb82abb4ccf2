"""Commands: the action box split into sub-boxes that Q-learning chooses between.

A command is a sub-box with a centre and a half-width per action dimension. Agents pick a
command and then an *offset* inside it, in normalised units: -1 and +1 are the sub-box's
edges, 0 its centre. For headings (a 1-D action read as an angle, the paper's robots) the
first dimension is circular: command 0 is centred on heading 0 ("right"), and sectors wrap
around +-1 (that is, +-pi), so four commands are RIGHT, UP, LEFT, DOWN, each +-45 degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rvq.errors import ConfigError

MAX_COMMANDS = 1024
"""The most commands an agent takes: Q holds a column per command and every step compares them all,
so a product grid over many dimensions (3^7 = 2187) is refused rather than built."""


@dataclass(frozen=True, eq=False)
class CommandSet:
    """Sub-boxes of the action box ``[low, high]``.

    Attributes:
        centres: (K, d) command centres in action units.
        half_widths: (K, d) half-widths in action units.
        low, high: (d,) the action box.
        circular: whether dimension 0 wraps around (a heading).
    """

    centres: np.ndarray
    half_widths: np.ndarray
    low: np.ndarray
    high: np.ndarray
    circular: bool = False

    @property
    def n(self) -> int:
        return self.centres.shape[0]

    @property
    def dims(self) -> int:
        return self.centres.shape[1]

    @classmethod
    def headings(cls, n: int, low: float = -1.0, high: float = 1.0) -> CommandSet:
        """``n`` equal heading sectors on a circular 1-D action; sector 0 centred on 0."""
        if n < 1:
            raise ConfigError(f"commands must be at least 1, got {n}: set commands = 4, say")
        span = high - low
        # sector 0 is centred on the middle of the range (heading 0), the others follow counter-clockwise
        centres = np.array([[low + ((0.5 * span + k * span / n) % span)] for k in range(n)])
        return cls(centres, np.full((n, 1), 0.5 * span / n), np.array([low]), np.array([high]), circular=True)

    @classmethod
    def grid(cls, low: Sequence[float], high: Sequence[float], splits: Sequence[int],
             centres: str = "cells") -> CommandSet:
        """``splits[i]`` commands along dimension i (C order).

        ``centres = "cells"``: the box cut into equal parts, a command at each part's centre.
        ``"bounds"``: along a dimension of n >= 2 commands, centres spaced evenly from the low bound to the
        high one, both included, each half a spacing wide (the end commands' outer halves are clipped to the
        box); a dimension of one command keeps the box's centre.
        """
        low_a, high_a = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        if len(splits) != low_a.shape[0] or any(s < 1 for s in splits):
            raise ConfigError(f"command splits {list(splits)} do not fit a {low_a.shape[0]}-D action box: set commands to one "
                              "integer or one count per action dimension")
        if centres not in ("cells", "bounds"):
            raise ConfigError(f"command_centres must be one of 'cells', 'bounds', got {centres!r}")
        n = np.asarray(splits)
        index = np.stack(np.meshgrid(*[np.arange(s) for s in splits], indexing="ij"), -1).reshape(-1, len(splits))
        if centres == "bounds":
            ends = n >= 2
            widths = np.where(ends, (high_a - low_a) / np.maximum(n - 1, 1), high_a - low_a)
            points = low_a + np.where(ends, index, 0.5) * widths
        else:
            widths = (high_a - low_a) / n
            points = low_a + (index + 0.5) * widths
        return cls(points, np.broadcast_to(0.5 * widths, points.shape).copy(), low_a, high_a)

    @classmethod
    def of_layout(cls, layout: str, commands: int | Sequence[int], low: Sequence[float],
                  high: Sequence[float], centres: str = "cells") -> CommandSet:
        """The commands of CommandAgentConfig's ``command_layout``, ``commands`` and ``command_centres``
        over the box ``[low, high]``."""
        dims = len(low)
        if layout == "headings":
            check_counts(layout, commands)
            if dims != 1:
                raise ConfigError(f"command_layout 'headings' needs a 1-D action, this one has {dims} dimensions: "
                                  "set command_layout = 'product' (commands over every dimension) or 'grid'")
            return cls.headings(int(commands), float(low[0]), float(high[0]))  # type: ignore[arg-type]
        return cls.grid(low, high, splits_of(layout, commands, dims), centres)

    def to_action(self, command: int, offset: np.ndarray) -> np.ndarray:
        """The action of ``command`` at normalised ``offset`` (each entry clipped to [-1, 1])."""
        a = self.centres[command] + np.clip(offset, -1.0, 1.0) * self.half_widths[command]
        if self.circular:
            span = self.high[0] - self.low[0]
            a[0] = (a[0] - self.low[0]) % span + self.low[0]
        return np.clip(a, self.low, self.high).astype(np.float32)

    def locate(self, action: np.ndarray) -> tuple[int, np.ndarray]:
        """The command whose sub-box holds ``action`` and the normalised offset in it."""
        a = np.asarray(action, dtype=np.float64).reshape(self.dims)
        delta = a - self.centres
        if self.circular:
            span = self.high[0] - self.low[0]
            delta[:, 0] = (delta[:, 0] + 0.5 * span) % span - 0.5 * span
        scaled = delta / self.half_widths
        command = int(np.argmin(np.max(np.abs(scaled), axis=1)))
        return command, np.clip(scaled[command], -1.0, 1.0)


def check_counts(layout: str, commands: int | Sequence[int]) -> None:
    """Refuse a ``commands`` setting no action could take, before the action is known."""
    if isinstance(commands, (list, tuple)):
        if layout == "headings":
            raise ConfigError(f"command_layout 'headings' takes one number of sectors, got commands = {list(commands)}: "
                              "set commands = N, or command_layout = 'product' for counts per action dimension")
        if not commands or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in commands):
            raise ConfigError(f"commands must be a positive integer or a list of positive integers (one per action "
                              f"dimension), got {list(commands)}: set commands = 4 or commands = [3, 3]")
        _check_total(list(commands))
    elif isinstance(commands, bool) or not isinstance(commands, int) or commands < 1:
        raise ConfigError(f"commands must be a positive integer or a list of positive integers (one per action "
                          f"dimension), got {commands!r}: set commands = 4 or commands = [3, 3]")
    elif commands > MAX_COMMANDS:
        raise ConfigError(f"commands = {commands} is more than {MAX_COMMANDS}: set fewer")


def splits_of(layout: str, commands: int | Sequence[int], dims: int) -> tuple[int, ...]:
    """Parts per action dimension: a list as given; one integer n along dimension 0 (``grid``) or every one (``product``)."""
    check_counts(layout, commands)
    if isinstance(commands, int):
        splits = (commands,) * dims if layout == "product" else (commands,) + (1,) * (dims - 1)
    elif len(commands) != dims:
        raise ConfigError(f"commands gives {len(commands)} counts for a {dims}-D action: set one per action dimension "
                          f"(e.g. commands = {[3] * dims}) or one integer")
    else:
        splits = tuple(int(c) for c in commands)
    _check_total(list(splits))
    return splits


def _check_total(splits: list[int]) -> None:
    total = math.prod(splits)
    if total > MAX_COMMANDS:
        raise ConfigError(f"commands {splits} make {total} commands, more than {MAX_COMMANDS}: set fewer parts "
                          "per dimension (e.g. 2 or 3)")
