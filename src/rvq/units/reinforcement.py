"""The reinforcement r_s that trains a refinement unit (SRV or SRRV) after a transition.

``paper`` is eq. (21) as written: r_s = sum_i b_i(x') V(X_i), the FCMAC-weighted value of
the next state. Eq. (21) leaves terminal states open; rvq gives them r_s = r, the
terminal reward, since a terminal state has no value of its own. ``td`` adds the reward
and discounts: r + gamma V_hat(x') (0 for V_hat at a terminal state). ``advantage``
subtracts the value of where the unit acted from: r + gamma V_hat(x') - V_hat(x), so
trials that start from different points of the same cell are compared fairly.
"""

from __future__ import annotations

from typing import Literal

from rvq.rule import rule

Reinforcement = Literal["paper", "td", "advantage"]
PAPER, TD, ADVANTAGE = 0, 1, 2
REINFORCEMENT_CODES = {"paper": PAPER, "td": TD, "advantage": ADVANTAGE}
"""p.reinforcement: the kinds as the steps read them."""


@rule
def unit_reinforcement(kind: int, reward: float, v_next: float, v_here: float, gamma: float, terminated: bool) -> float:
    """r_s for one transition; ``v_next`` and ``v_here`` are FCMAC-weighted values V_hat."""
    if kind == PAPER:
        return reward if terminated else v_next
    td = reward + (0.0 if terminated else gamma * v_next)
    if kind == TD:
        return td
    return td - v_here
