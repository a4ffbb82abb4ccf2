"""PettingZoo entry points for the bar-carrying task, named the PettingZoo way.

``parallel_env`` is the native environment (:class:`rvq.envs.bar_carry.BarCarryEnv`);
``raw_env`` is its AEC view without wrappers and ``env`` the AEC view PettingZoo users
expect (order enforced). PettingZoo's ``ClipOutOfBoundsWrapper`` is deliberately left
out: it would turn a NaN action into a bare AssertionError and clip headings, whereas
the environment reports NaN as an :class:`rvq.errors.ActionError` and lets a heading
beyond [-1, 1] wrap around.
"""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import OrderEnforcingWrapper
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from rvq.envs.bar_carry import BarCarryConfig, BarCarryEnv
from rvq.envs.bar_inputs import action_value

__all__ = ["BarCarryConfig", "BarCarryEnv", "CheckedAEC", "env", "parallel_env", "raw_env"]


def parallel_env(**kwargs: Any) -> BarCarryEnv:
    """The parallel environment; keyword arguments as in :class:`BarCarryEnv`."""
    return BarCarryEnv(**kwargs)


class CheckedAEC(parallel_to_aec_wrapper):
    """PettingZoo's AEC view of the parallel environment, refusing a bad action at the turn it is given.

    The view keeps each robot's action until the last robot's turn, when the parallel step checks them
    all: an action refused only then would stay kept, and every later step would be refused until reset().
    """

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if action is not None or not (self.terminations.get(agent) or self.truncations.get(agent)):
            action_value(agent, {agent: action})  # a dead robot's turn takes None
        super().step(action)


def raw_env(**kwargs: Any) -> AECEnv:
    """The AEC view of the parallel environment, without wrappers."""
    return CheckedAEC(BarCarryEnv(**kwargs))


def env(**kwargs: Any) -> AECEnv:
    """The AEC environment: robots act in turn (master first), the move happens after the last robot's turn."""
    return OrderEnforcingWrapper(CheckedAEC(BarCarryEnv(**kwargs)))
