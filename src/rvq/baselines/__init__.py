"""Deep RL baselines (Stable-Baselines3's SAC, TD3, PPO) on rvq's own environments and metrics.

Importing this package imports neither Stable-Baselines3 nor torch: the configurations
(:mod:`rvq.baselines.config`) and the comparison of output folders
(:mod:`rvq.baselines.env_steps`) are plain Python; only :mod:`rvq.baselines.sb3` needs the
``rvq[baselines]`` extra, and it imports it when a run starts. See ``docs/baselines.md``.
"""

from rvq.baselines.config import ALGOS, BarBaselineConfig, NavigationBaselineConfig

__all__ = ["ALGOS", "BarBaselineConfig", "NavigationBaselineConfig"]
