"""Deep RL baselines (Stable-Baselines3's SAC, TD3, PPO) on rvq's own environments and metrics.

Importing this package imports neither Stable-Baselines3 nor torch: the configurations
(:mod:`rvq.baselines.config`) are plain Python, and the yardstick that compares output folders
lives below, in :mod:`rvq.report.env_steps`, so that ``rvq plot`` and ``rvq reproduce``
use it without this package; only :mod:`rvq.baselines.sb3` needs the ``rvq[baselines]``
extra, and it imports it when a run starts. See ``docs/baselines.md``.
"""

from rvq.baselines.config import ALGOS, BarBaselineConfig, NavigationBaselineConfig

__all__ = ["ALGOS", "BarBaselineConfig", "NavigationBaselineConfig"]
