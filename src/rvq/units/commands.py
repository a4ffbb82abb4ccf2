"""Commands: sub-boxes of the action box, and actions as a command plus an offset inside it.

The rules behind rvq.agents.commands.CommandSet, over its plain arrays: ``centres`` and
``half_widths`` are (K, d), ``low`` and ``high`` the action box, and ``circular`` says
that dimension 0 is a heading that wraps around. Offsets are in units of the command's
half-width: -1 and +1 are its edges, 0 its centre.
"""

from __future__ import annotations

import numpy as np

from rvq.rule import rule


@rule
def to_action(centres, half_widths, low, high, circular, command, offset, action):
    """The action of ``command`` at ``offset`` (each entry clipped to [-1, 1]) into the float32 ``action``."""
    for j in range(action.shape[0]):
        a = centres[command, j] + min(max(offset[j], -1.0), 1.0) * half_widths[command, j]
        if j == 0 and circular:
            span = high[0] - low[0]
            r = a - low[0]
            if r < 0.0 or r >= span:  # inside [0, span) the modulo is r itself: skip its libm call
                r %= span
            a = r + low[0]
        action[j] = np.float32(min(max(a, low[j]), high[j]))


@rule(reach="called")
def locate(centres, half_widths, low, high, circular, action, offset):
    """The command whose sub-box holds ``action`` (the nearest in half-widths); its offset into ``offset``."""
    best, best_distance = 0, np.inf
    for c in range(centres.shape[0]):
        distance = 0.0
        for j in range(centres.shape[1]):
            distance = max(distance, abs(scaled_offset(centres, half_widths, low, high, circular, action, c, j)))
        if distance < best_distance:
            best, best_distance = c, distance
    for j in range(centres.shape[1]):
        offset[j] = min(max(scaled_offset(centres, half_widths, low, high, circular, action, best, j), -1.0), 1.0)
    return best


@rule(reach="called")
def scaled_offset(centres, half_widths, low, high, circular, action, c, j):
    """Where ``action`` lies along dimension j relative to command c, in c's half-widths (unclipped)."""
    delta = np.float64(action[j]) - centres[c, j]
    if j == 0 and circular:
        span = high[0] - low[0]
        delta = (delta + 0.5 * span) % span - 0.5 * span
    return delta / half_widths[c, j]
