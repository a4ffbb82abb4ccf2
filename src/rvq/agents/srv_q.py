"""SRV-Q: Q-learning picks the command, an SRV unit per (cell, command) refines it.

This is the paper's comparison method (Figs. 4-6): Gullapalli's SRV unit (eqs. 3-8) with
the FCMAC memberships as its input vector, its mean being the offset inside the command.
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from rvq.agents.base import CommandAgent, register_kind
from rvq.agents.config import CommandAgentConfig
from rvq.agents.table_slot import Table
from rvq.config import check_reward_scale, check_finite, check_positive, check_unit_interval
from rvq.errors import ConfigError
from rvq.units import ml_variance
from rvq.units.reinforcement import Reinforcement
from rvq.units.srv import Critic, srv_inputs


@dataclass(frozen=True)
class SRVQConfig(CommandAgentConfig):
    """Q-learning with SRV units refining each command."""

    reinforcement: Reinforcement = "advantage"
    """Which signal trains the units: ``paper`` (eq. 21), ``td`` or ``advantage`` (see rvq.units.reinforcement)."""
    reward_low: float = -1.0
    """r_s at or below this maps to 0 for the SRV unit (whose reinforcement must lie in [0, 1])."""
    reward_high: float = 1.0
    """r_s at or above this maps to 1."""
    srv_alpha: float = 0.3
    """Learning rate of the mean weights, eq. (6); 0.3 with ``advantage`` was the best of a navigation sweep."""
    srv_beta: float = 0.1
    """Learning rate of the predicted reinforcement, eq. (8) (or eta of eq. 15 with the ML critic)."""
    sigma_min: float = 0.05
    """Floor on sigma = 1 - r_hat, which eq. (7) divides by: above 0."""
    reward_scale: float = 1.0
    """The unit's reinforcement r_s is divided by this (1: the paper); ``rvq train gym:`` derives it from
    the task (docs/gym.md), since a unit's update is in reward units."""
    critic: Critic = "lms"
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
            raise ConfigError(f"reward_low must be below reward_high, got {self.reward_low} and {self.reward_high}: "
                              "set reward_low below reward_high")
        check_positive("srv_alpha", self.srv_alpha)
        check_positive("srv_beta", self.srv_beta)
        check_unit_interval("sigma_min", self.sigma_min, open_left=True)  # eq. (7) divides by sigma
        check_reward_scale(self.reward_scale)
        check_positive("ml_beta", self.ml_beta)


@register_kind
class SRVQAgent(CommandAgent):
    """SRV-Q, the paper's comparison method: Q-learning picks a command, and Gullapalli's SRV unit per
    (cell, command) refines it (eqs. 3-8); ``make_agent("srv", ...)`` builds one."""

    kind = "srv"
    config_class = SRVQConfig

    srv_w = Table()
    srv_v = Table()
    ml_u = Table()
    ml_v = Table()

    def _init_units(self) -> None:
        rows, k, d = self.fcmac.n_features, self.commands.n, self.commands.dims
        self.srv_w = np.zeros((rows, k, d))
        self.srv_v = np.zeros((rows, k))
        self.ml_u = np.zeros((rows, k))
        self.ml_v = np.zeros((rows, k))

    def arrays(self) -> dict[str, np.ndarray]:
        return {"q": self.q, "srv_w": self.srv_w, "srv_v": self.srv_v, "ml_u": self.ml_u, "ml_v": self.ml_v}

    def critic_variance(self, obs: np.ndarray, command: int) -> float:
        """sigma_r^2 of the ML critic at an observation (diagnostics)."""
        home, idx, w = self.fcmac.encode(self._observation(obs, "observation"))
        ws = self.new_workspace()
        n = srv_inputs(self.params(), home, idx, w, ws)
        return ml_variance(self.ml_v[ws.unit_rows[:n], command], ws.unit_weights[:n], self.config.ml_v_th)
