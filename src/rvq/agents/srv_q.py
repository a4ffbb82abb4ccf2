"""SRV-Q: Q-learning picks the command, an SRV unit per (cell, command) refines it.

This is the paper's comparison method (Figs. 4-6): Gullapalli's SRV unit (eqs. 3-8) with
the FCMAC memberships as its input vector, its mean being the offset inside the command.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from rvq.agents.base import CommandAgent, Transition, register_kind
from rvq.agents.config import CommandAgentConfig
from rvq.agents.reinforcement import Reinforcement, unit_reinforcement
from rvq.config import check_finite, check_positive, check_unit_interval
from rvq.errors import ConfigError
from rvq.units import map_reward, ml_update, ml_variance, srv_sigma
from rvq.units.numerics import weighted_sum


@dataclass(frozen=True)
class SRVQConfig(CommandAgentConfig):
    """Q-learning with SRV units refining each command."""

    reinforcement: Reinforcement = "advantage"
    """Which signal trains the units: ``paper`` (eq. 21), ``td`` or ``advantage`` (see rvq.agents.reinforcement)."""
    reward_low: float = -1.0
    """r_s at or below this maps to 0 for the SRV unit (whose reinforcement must lie in [0, 1])."""
    reward_high: float = 1.0
    """r_s at or above this maps to 1."""
    srv_alpha: float = 0.3
    """Learning rate of the mean weights, eq. (6); 0.3 with ``advantage`` was the best of a navigation sweep."""
    srv_beta: float = 0.1
    """Learning rate of the predicted reinforcement, eq. (8) (or eta of eq. 15 with the ML critic)."""
    sigma_min: float = 0.05
    """Floor on sigma = 1 - r_hat, which eq. (7) divides by."""
    critic: Literal["lms", "ml"] = "lms"
    """``lms``: r_hat by the delta rule of eq. (8); ``ml``: the maximum-likelihood unit of eqs. (9)-(15)."""
    ml_beta: float = 0.05
    """Learning rate of the ML critic's variance unit."""
    ml_v_th: float = 0.0
    """Offset v_th of eq. (10)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_finite("reward_low", self.reward_low)
        check_finite("reward_high", self.reward_high)
        if not self.reward_low < self.reward_high:
            raise ConfigError(f"reward_low must be below reward_high, got {self.reward_low} and {self.reward_high}")
        check_positive("srv_alpha", self.srv_alpha)
        check_positive("srv_beta", self.srv_beta)
        check_unit_interval("sigma_min", self.sigma_min)
        check_positive("ml_beta", self.ml_beta)


@register_kind
class SRVQAgent(CommandAgent):
    kind = "srv"
    config_class = SRVQConfig

    def _init_units(self) -> None:
        rows, k, d = self.fcmac.n_features, self.commands.n, self.commands.dims
        self.srv_w = np.zeros((rows, k, d))
        self.srv_v = np.zeros((rows, k))
        self.ml_u = np.zeros((rows, k))
        self.ml_v = np.zeros((rows, k))

    def _unit_arrays(self) -> dict[str, np.ndarray]:
        return {"srv_w": self.srv_w, "srv_v": self.srv_v, "ml_u": self.ml_u, "ml_v": self.ml_v}

    def _inputs(self, home: int, idx: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The unit's input vector: one-hot on the home cell, or the FCMAC memberships."""
        if self.config.q_features == "cell":
            return np.array([home]), np.ones(1)
        return idx, w

    def _r_hat(self, xi: np.ndarray, xw: np.ndarray, command: int) -> float:
        table = self.ml_u if self.config.critic == "ml" else self.srv_v
        return min(1.0, max(0.0, float(weighted_sum(xw, table[xi, command]))))

    def _mean_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        xi, xw = self._inputs(home, idx, w)
        return np.clip(weighted_sum(xw, self.srv_w[xi, command]), -1.0, 1.0)

    def _explore_offset(self, home: int, idx: np.ndarray, w: np.ndarray, command: int) -> np.ndarray:
        xi, xw = self._inputs(home, idx, w)
        mu = weighted_sum(xw, self.srv_w[xi, command])
        sigma = srv_sigma(self._r_hat(xi, xw, command), self.config.sigma_min)
        return np.clip(mu + sigma * self.rng.standard_normal(mu.shape[0]), -1.0, 1.0)

    def _learn_units(self, t: Transition) -> None:
        cfg = self.config
        xi, xw = self._inputs(t.home, t.idx, t.w)
        v_next = self.interpolated_value(t.next_idx, t.next_w)
        v_here = self.interpolated_value(t.idx, t.w) if cfg.reinforcement == "advantage" else 0.0
        r_s = unit_reinforcement(cfg.reinforcement, t.reward, v_next, v_here, cfg.gamma, t.terminated)
        r = map_reward(r_s, cfg.reward_low, cfg.reward_high)
        r_hat = self._r_hat(xi, xw, t.command)
        mu = weighted_sum(xw, self.srv_w[xi, t.command])
        sigma = srv_sigma(r_hat, cfg.sigma_min)
        # eqs. (6)-(7) on the gathered weights; offsets are in units of the command half-width
        delta_w = (r - r_hat) * (t.offset - mu) / sigma
        self.srv_w[xi, t.command] += cfg.srv_alpha * xw[:, None] * delta_w[None, :]
        if cfg.critic == "lms":
            self.srv_v[xi, t.command] += cfg.srv_beta * (r - r_hat) * xw  # eq. (8)
        else:
            u, v = ml_update(self.ml_u[xi, t.command], self.ml_v[xi, t.command], xw, r, cfg.ml_v_th,
                             cfg.srv_beta, cfg.ml_beta)
            self.ml_u[xi, t.command], self.ml_v[xi, t.command] = u, v

    def critic_variance(self, obs: np.ndarray, command: int) -> float:
        """sigma_r^2 of the ML critic at an observation (diagnostics)."""
        home, idx, w = self._encode(obs)
        xi, xw = self._inputs(home, idx, w)
        return ml_variance(self.ml_v[xi, command], xw, self.config.ml_v_th)
