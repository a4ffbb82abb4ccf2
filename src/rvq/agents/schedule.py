"""How ``learn`` trains an agent over a budget: the annealing and the episode cap of ``rvq train gym:``.

An agent built from an environment (``make_agent(kind, env)``, rvq.agents.from_env) gets the
schedule that ``rvq train gym:`` runs; one built from spaces gets ``LearnSchedule()``, which changes
nothing, so its ``learn`` is the plain loop it always was.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from rvq.errors import ConfigError


@dataclass(frozen=True)
class LearnSchedule:
    """What ``learn(total_timesteps)`` does besides reset / act / step / update."""

    alpha_end: float = 1.0
    """Q's alpha at the end of a ``learn`` call as a fraction of the agent's own: it falls linearly with the
    share of ``total_timesteps`` done, set before each episode. 1: constant."""
    epsilon_end: float = 1.0
    """The exploration rate at the end of a ``learn`` call as a fraction of the agent's own, falling as
    ``alpha_end`` does. 1: constant."""
    episode_steps: int = 0
    """``learn`` truncates an episode after this many steps (the time limit the derived gamma assumes);
    0: only the environment ends it."""

    def __post_init__(self) -> None:
        for name in ("alpha_end", "epsilon_end"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1] (a fraction of the agent's value), got {value!r}: "
                                  f"set {name} = 1 to keep it constant")
        if isinstance(self.episode_steps, bool) or not isinstance(self.episode_steps, int) or self.episode_steps < 0:
            raise ConfigError(f"episode_steps must be a non-negative integer, got {self.episode_steps!r}: "
                              "set episode_steps = 0 to let the environment end episodes")


class Anneal:
    """Q's alpha and the exploration rate falling linearly over training, to fractions of the agent's own.

    Set between episodes through the agent's config (its tables are kept), so the steps' rules do
    not change; at fractions of 1 nothing is touched and a run is bit-identical to a constant one.
    """

    def __init__(self, agent: Any, alpha_end: float, epsilon_end: float) -> None:
        self.agent, self.start = agent, agent.config
        self.alpha_end, self.epsilon_end = alpha_end, epsilon_end

    @property
    def active(self) -> bool:
        return not (self.alpha_end == 1.0 and self.epsilon_end == 1.0)

    def to(self, progress: float) -> None:
        if not self.active:
            return
        cfg = self.start
        self.agent.config = dataclasses.replace(
            cfg, alpha=cfg.alpha * (1.0 - (1.0 - self.alpha_end) * progress),
            epsilon=cfg.epsilon * (1.0 - (1.0 - self.epsilon_end) * progress))

    def restore(self) -> None:
        """The agent's own alpha and epsilon back, so that another ``learn`` anneals from them again."""
        if self.active:
            self.agent.config = self.start
