"""Configurations of ``rvq baseline``: algorithm, budget in environment steps, seeds, evaluation.

The hyperparameter defaults are Stable-Baselines3's own (2.x) for each algorithm, written
out so that ``config.toml`` records what ran; the one change is TD3's exploration noise,
which SB3 leaves off by default and the TD3 paper sets to N(0, 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Literal

from rvq.config import check_positive, check_run_steps, check_seed, check_unit_interval, task_config
from rvq.errors import ConfigError
from rvq.experiments.bar import BarEnvConfig
from rvq.experiments.navigation import NavigationEnvConfig

ALGOS = ("sac", "td3", "ppo")


@dataclass(frozen=True)
class SACConfig:
    learning_rate: float = 3e-4
    buffer_size: int = 1_000_000
    learning_starts: int = 100
    batch_size: int = 256
    tau: float = 0.005
    gamma: float = 0.99
    train_freq: int = 1
    gradient_steps: int = 1
    net_arch: tuple[int, ...] = (256, 256)


@dataclass(frozen=True)
class TD3Config:
    learning_rate: float = 1e-3
    buffer_size: int = 1_000_000
    learning_starts: int = 100
    batch_size: int = 256
    tau: float = 0.005
    gamma: float = 0.99
    train_freq: int = 1
    gradient_steps: int = 1
    policy_delay: int = 2
    target_policy_noise: float = 0.2
    target_noise_clip: float = 0.5
    action_noise: float = 0.1
    """Std of the Gaussian exploration noise on each action dimension (0: none, SB3's default)."""
    net_arch: tuple[int, ...] = (400, 300)


@dataclass(frozen=True)
class PPOConfig:
    learning_rate: float = 3e-4
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (64, 64)


@dataclass(frozen=True)
class _BaselineRun:
    """What every baseline run shares: the algorithm, the budget, the seeds and the evaluation."""

    algo: Literal["sac", "td3", "ppo"] = "sac"
    seeds: int = 5
    steps: int = 50_000
    """Environment steps of training per seed (evaluation episodes are not counted)."""
    base_seed: int = 0
    eval_every: int = 2_500
    """Environment steps between evaluations of the deterministic and the epsilon policy."""
    eval_epsilon: float = 0.05
    eval_epsilon_episodes: int = 10
    sac: SACConfig = field(default_factory=SACConfig)
    td3: TD3Config = field(default_factory=TD3Config)
    ppo: PPOConfig = field(default_factory=PPOConfig)

    task: ClassVar[str]

    def __post_init__(self) -> None:
        for name in ("seeds", "steps", "eval_every", "eval_epsilon_episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}")
        check_unit_interval("eval_epsilon", self.eval_epsilon)
        check_seed("base_seed", self.base_seed)
        check_run_steps(self.seeds, self.steps, 1)
        hyper = self.hyperparameters
        if any(width < 1 for width in hyper.net_arch):
            raise ConfigError(f"{self.algo}.net_arch must list positive layer widths, got {list(hyper.net_arch)}")
        check_positive(f"{self.algo}.learning_rate", hyper.learning_rate)

    @property
    def hyperparameters(self) -> SACConfig | TD3Config | PPOConfig:
        return getattr(self, self.algo)

    @property
    def checkpoints(self) -> list[int]:
        """Environment steps at which the policies are evaluated; the last is always ``steps``."""
        points = list(range(self.eval_every, self.steps + 1, self.eval_every))
        return points if points and points[-1] == self.steps else points + [self.steps]


@task_config("baseline:navigation")
@dataclass(frozen=True)
class NavigationBaselineConfig(_BaselineRun):
    """``rvq baseline navigation``: one robot on ``rvq/Navigation-v0``, as ``rvq train navigation`` builds it."""

    env: NavigationEnvConfig = field(default_factory=NavigationEnvConfig)

    task: ClassVar[str] = "navigation"


@task_config("baseline:bar")
@dataclass(frozen=True)
class BarBaselineConfig(_BaselineRun):
    """``rvq baseline bar``: one centralised policy steering both robots (``rvq/BarCarryJoint-v0``)."""

    env: BarEnvConfig = field(default_factory=BarEnvConfig)
    slave_reward_weight: float = 1.0
    """The joint reward is the master's plus this times the slave's."""

    task: ClassVar[str] = "bar"
