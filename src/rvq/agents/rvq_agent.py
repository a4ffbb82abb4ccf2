"""RVQ: Q-learning picks the command, an SRRV unit per (cell, command) refines it.

Section III.B of the paper: for state X and command a, the unit's recorded mean
w(X, a) and recursive v(X, a) give the action a_s ~ N(mu, sigma) (eqs. 17-19); Q learns
by eq. (20) and the unit by eq. (22) with the reinforcement r_s (eq. 21 or a variant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rvq.agents.base import CommandAgent, Transition, register_kind
from rvq.agents.config import CommandAgentConfig
from rvq.agents.reinforcement import Reinforcement, unit_reinforcement
from rvq.config import check_finite, check_non_negative, check_unit_interval
from rvq.units import srrv_sigma


@dataclass(frozen=True)
class RVQConfig(CommandAgentConfig):
    """Q-learning with SRRV units refining each (cell, command)."""

    reinforcement: Reinforcement = "advantage"
    """Which signal trains the units: ``paper`` (eq. 21), ``td`` or ``advantage`` (see rvq.agents.reinforcement)."""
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
    sigma_min: float = 0.0
    """Floor on the SRRV sigma, in units of the command half-width (0: the paper)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_non_negative("srrv_alpha", self.srrv_alpha)
        check_non_negative("srrv_beta", self.srrv_beta)
        check_finite("v_init", self.v_init)
        check_unit_interval("r_max_decay", self.r_max_decay)
        check_non_negative("r_max_refresh", self.r_max_refresh)
        check_unit_interval("sigma_min", self.sigma_min)


@register_kind
class RVQAgent(CommandAgent):
    kind = "rvq"
    config_class = RVQConfig

    def _init_units(self) -> None:
        rows, k, d = self.fcmac.n_features, self.commands.n, self.commands.dims
        self.srrv_mu = np.zeros((rows, k, d))
        self.srrv_v = np.full((rows, k, d), self.config.v_init)
        self.srrv_r_max = np.full((rows, k), -np.inf)

    def _unit_arrays(self) -> dict[str, np.ndarray]:
        return {"srrv_mu": self.srrv_mu, "srrv_v": self.srrv_v, "srrv_r_max": self.srrv_r_max}

    def _mean_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        return self.srrv_mu[home, command]  # eq. (17)

    def _explore_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        mu = self.srrv_mu[home, command]
        sigma = np.array([max(srrv_sigma(v), self.config.sigma_min) for v in self.srrv_v[home, command]])  # eq. (18)
        return np.clip(mu + sigma * self.rng.standard_normal(mu.shape[0]), -1.0, 1.0)  # eq. (19)

    def _learn_units(self, t: Transition) -> None:
        cfg = self.config
        v_next = self.interpolated_value(t.next_idx, t.next_w)
        v_here = self.interpolated_value(t.idx, t.w) if cfg.reinforcement == "advantage" else 0.0
        r_s = unit_reinforcement(cfg.reinforcement, t.reward, v_next, v_here, cfg.gamma, t.terminated)
        cell, command = t.home, t.command
        r_max = self.srrv_r_max[cell, command]
        mu, v = self.srrv_mu[cell, command], self.srrv_v[cell, command]
        # eq. (22), the vector form of rvq.units.srrv.srrv_update (one v per action dimension)
        if r_max == -math.inf:
            mu[:] = t.offset
            self.srrv_r_max[cell, command] = r_s
            return
        gap = abs(r_s - r_max)
        if r_s > r_max:
            v += cfg.srrv_alpha * gap - cfg.srrv_beta * np.abs(t.offset - mu)
            mu[:] = t.offset
            self.srrv_r_max[cell, command] = r_s
        else:
            v += cfg.srrv_alpha * gap
            if cfg.r_max_refresh > 0.0 and np.max(np.abs(t.offset - mu)) <= cfg.r_max_refresh:
                self.srrv_r_max[cell, command] = r_s
            else:
                self.srrv_r_max[cell, command] = r_max - cfg.r_max_decay * (r_max - r_s)
