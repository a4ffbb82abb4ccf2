"""RVQ: Q-learning picks the command, an SRRV unit per (cell, command) refines it.

Section III.B of the paper: for state X and command a, the unit's recorded mean
w(X, a) and recursive v(X, a) give the action a_s ~ N(mu, sigma) (eqs. 17-19); Q learns
by eq. (20) and the unit by eq. (22) with the reinforcement r_s (eq. 21 or a variant).
The rules are rvq.units.learner's, over the tables this agent allocates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rvq.agents.base import CommandAgent, register_kind
from rvq.agents.config import CommandAgentConfig
from rvq.agents.table_slot import Table
from rvq.config import check_reward_scale, check_finite, check_non_negative, check_unit_interval
from rvq.errors import ConfigError
from rvq.units.reinforcement import Reinforcement


@dataclass(frozen=True)
class RVQConfig(CommandAgentConfig):
    """Q-learning with SRRV units refining each (cell, command)."""

    reinforcement: Reinforcement = "advantage"
    """Which signal trains the units: ``paper`` (eq. 21), ``td`` or ``advantage`` (see rvq.units.reinforcement)."""
    srrv_alpha: float = 0.3
    """Convergence rate of eq. (22): v grows by alpha |r_s - r_max| each trial, narrowing the search."""
    srrv_beta: float = 3.0
    """Divergence rate of eq. (22): a better trial at distance |a_s - mu| widens the search by beta times it."""
    v_init: float = 0.0
    """Initial v; sigma = 1 / (1 + exp(v)) is 0.5 of the command's half-width at v = 0."""
    r_max_decay: float = 0.0
    """Stale-record remedy 1: a worse trial pulls r_max toward r_s by this fraction (0: the paper)."""
    r_max_refresh: float = 0.05
    """Stale-record remedy 2: a worse trial within this distance of the recorded action (in units of
    the command half-width, max over dimensions) re-measures the record, r_max <- r_s (0: the paper).
    Defaults (advantage, alpha 0.3, beta 3, refresh 0.05) are the best of a navigation sweep on tuning
    seeds; the paper's literal unit is reinforcement="paper", r_max_refresh=0, q_features="cell"."""
    mean_offset_rate: float = 0.0
    """The rate at which an exploring step takes the unit's recorded action mu (the greedy policy's)
    instead of a draw N(mu, sigma): Q then learns what the command does at the action the greedy policy
    will take, and the record is re-measured there (0: the paper, every exploring step draws)."""
    record_step: float = 1.0
    """How far a trial better than the record moves it, mu <- mu + record_step (a_s - mu), r_max likewise
    (1: the paper's eq. 22, the record jumps to the trial). Below 1 the record averages the trials that beat
    it instead of keeping the luckiest, for a reinforcement as noisy as the navigation's (docs/reproduction.md,
    the record step)."""
    centre_rate: float = 0.0
    """The share of exploring steps taken at the command's centre (offset 0), beside ``mean_offset_rate``'s at
    the record; above 0 the greedy policy acts at the record only once the record's running reinforcement
    beats the centre's, each a mean of the trials taken there (rvq.units.srrv.gate_learn), and at the centre
    until then (0: the paper, the greedy policy always acts at the record)."""
    centre_step: float = 0.1
    """The step of those two running means of the reinforcement, r <- r + centre_step (r_s - r)."""
    sigma_min: float = 0.0
    """Floor on the SRRV sigma, in units of the command half-width (0: the paper)."""
    reward_scale: float = 1.0
    """The unit's reinforcement r_s is divided by this (1: the paper); ``rvq train gym:`` derives it from
    the task (docs/gym.md), since a unit's update is in reward units."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_non_negative("srrv_alpha", self.srrv_alpha)
        check_non_negative("srrv_beta", self.srrv_beta)
        check_finite("v_init", self.v_init)
        check_unit_interval("r_max_decay", self.r_max_decay)
        check_non_negative("r_max_refresh", self.r_max_refresh)
        check_unit_interval("sigma_min", self.sigma_min)
        check_unit_interval("mean_offset_rate", self.mean_offset_rate)
        check_unit_interval("centre_rate", self.centre_rate)
        if self.centre_rate + self.mean_offset_rate > 1.0:
            raise ConfigError(f"centre_rate + mean_offset_rate must be at most 1, got {self.centre_rate} + "
                              f"{self.mean_offset_rate}: they are shares of the same exploring steps")
        if not 0.0 < self.centre_step <= 1.0:
            raise ConfigError(f"centre_step must lie in (0, 1], got {self.centre_step}")
        if not 0.0 < self.record_step <= 1.0:
            raise ConfigError(f"record_step must lie in (0, 1], got {self.record_step}: set record_step = 1 (move the "
                              "record to a better trial) or a fraction of that")
        check_reward_scale(self.reward_scale)


@register_kind
class RVQAgent(CommandAgent):
    """The paper's RVQ: Q-learning picks a command, and an SRRV unit per (cell, command) refines it into a
    real-valued action (eqs. 17-22); ``make_agent("rvq", ...)`` builds one."""

    kind = "rvq"
    config_class = RVQConfig

    srrv_mu = Table()
    srrv_v = Table()
    srrv_r_max = Table()
    srrv_gate = Table()

    def _init_units(self) -> None:
        rows, k, d = self.fcmac.n_features, self.commands.n, self.commands.dims
        self.srrv_mu = np.zeros((rows, k, d))
        self.srrv_v = np.full((rows, k, d), self.config.v_init)
        self.srrv_r_max = np.full((rows, k), -np.inf)
        # only an agent with the gate holds its table, so an agent file written without one still loads
        gated = self.config.centre_rate > 0.0
        self.srrv_gate = np.full((rows, k, 2) if gated else (0, 0, 0), -np.inf)

    def arrays(self) -> dict[str, np.ndarray]:
        arrays = {"q": self.q, "srrv_mu": self.srrv_mu, "srrv_v": self.srrv_v, "srrv_r_max": self.srrv_r_max}
        if self.config.centre_rate > 0.0:
            arrays["srrv_gate"] = self.srrv_gate
        return arrays
