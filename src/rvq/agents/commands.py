"""Commands: the action box split into sub-boxes that Q-learning chooses between.

A command is a sub-box with a centre and a half-width per action dimension. Agents pick a
command and then an *offset* inside it, in normalised units: -1 and +1 are the sub-box's
edges, 0 its centre. For headings (a 1-D action read as an angle, the paper's robots) the
first dimension is circular: command 0 is centred on heading 0 ("right"), and sectors wrap
around +-1 (that is, +-pi), so four commands are RIGHT, UP, LEFT, DOWN, each +-45 degrees.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rvq.errors import ConfigError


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
            raise ConfigError(f"commands must be at least 1, got {n}")
        span = high - low
        # sector 0 is centred on the middle of the range (heading 0), the others follow counter-clockwise
        centres = np.array([[low + ((0.5 * span + k * span / n) % span)] for k in range(n)])
        return cls(centres, np.full((n, 1), 0.5 * span / n), np.array([low]), np.array([high]), circular=True)

    @classmethod
    def grid(cls, low: Sequence[float], high: Sequence[float], splits: Sequence[int]) -> CommandSet:
        """The box cut into ``splits[i]`` equal parts along dimension i (C order)."""
        low_a, high_a = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        if len(splits) != low_a.shape[0] or any(s < 1 for s in splits):
            raise ConfigError(f"command splits {list(splits)} do not fit a {low_a.shape[0]}-D action box")
        widths = (high_a - low_a) / np.asarray(splits)
        index = np.stack(np.meshgrid(*[np.arange(s) for s in splits], indexing="ij"), -1).reshape(-1, len(splits))
        centres = low_a + (index + 0.5) * widths
        return cls(centres, np.broadcast_to(0.5 * widths, centres.shape).copy(), low_a, high_a)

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
