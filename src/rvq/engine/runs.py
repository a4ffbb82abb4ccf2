"""Seeds on either engine: the readable reference or the compiled one, over threads or processes.

``engine="reference"`` runs rvq.engine.navigation / rvq.engine.bar; ``engine="fast"`` runs
rvq.engine.fast_runs, whose SeedRun (episode arrays, checkpoint metrics, first success) and
saved agents are the reference's, bit for bit. ``engine="auto"`` is fast when numba is importable.

Seeds run in parallel on threads for the fast engine (its kernels release the GIL, and
threads share the compiled code) and on processes for the reference; each seed is a pure
function of (config, seed), so the results do not depend on the number of workers.
``cfg`` is an experiment's config, duck-typed as the reference modules describe.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from rvq.engine import bar, fast_runs
from rvq.engine.choice import Engine, resolve_engine
from rvq.engine.episodes import SeedRun
from rvq.engine.navigation import train_seed
from rvq.engine.pool import available_cores, map_seeds
from rvq.engine.warmup import ensure_compiled, to_stderr
from rvq.progress import ProgressBar

T = TypeVar("T")

# --- navigation ----------------------------------------------------------------------------


def train_navigation_seed(cfg: Any, seed: int, agent_dir: Path | None = None,
                          engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train navigation`` on the chosen engine; the same SeedRun either way."""
    if resolve_engine(engine) == "reference":
        return train_seed(cfg, seed, agent_dir)
    return fast_runs.train_navigation_seed(cfg, seed, agent_dir)


def train_navigation_seeds(cfg: Any, seeds: Sequence[int], engine: Engine = "auto",
                           workers: int = 0, agent_dir: Path | None = None,
                           progress: bool = False) -> list[SeedRun]:
    """``[train_navigation_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all)."""
    seeds = list(seeds)
    if resolve_engine(engine) == "reference":
        return map_seeds(_reference_seed, seeds, cfg, agent_dir, workers=workers, label="seeds", progress=progress)
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    ensure_compiled(("navigation",), note=to_stderr if progress else None)
    progress_bar = ProgressBar(len(seeds), enabled=progress, label="seeds")
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(fast_runs.train_navigation_seed, cfg, seed, agent_dir) for seed in seeds]
        for _ in as_completed(futures):
            progress_bar.advance()
    progress_bar.close()
    return [future.result() for future in futures]


def _reference_seed(cfg: Any, agent_dir: Path | None, seed: int) -> SeedRun:
    return train_seed(cfg, seed, agent_dir)


# --- the bar -------------------------------------------------------------------------------


def train_team(cfg: Any, seed: int, master=None, slave=None, env_overrides: dict | None = None,
               engine: Engine = "auto"):
    """bar.train_team on the chosen engine: the same (SeedRun, master, slave) either way."""
    if resolve_engine(engine) == "reference":
        return bar.train_team(cfg, seed, master, slave, env_overrides)
    return fast_runs.train_team(cfg, seed, master, slave, env_overrides)


def evaluate_team(cfg: Any, env, master, slave, min_steps: int, rng: np.random.Generator,
                  engine: Engine = "auto") -> dict:
    """bar.evaluate_team on the chosen engine (``env`` after its seeding reset)."""
    if resolve_engine(engine) == "reference":
        return bar.evaluate_team(cfg, env, master, slave, min_steps, rng)
    return fast_runs.evaluate_team(cfg, env, master, slave, min_steps, rng)


def train_bar_seed(cfg: Any, seed: int, agent_dir: Path | None = None, engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train bar`` (bar.train_seed) on the chosen engine."""
    if resolve_engine(engine) == "reference":
        return bar.train_seed(cfg, agent_dir, seed)
    return fast_runs.train_bar_seed(cfg, agent_dir, seed)


def train_bar_seeds(cfg: Any, seeds: Sequence[int], engine: Engine = "auto", workers: int = 0,
                    agent_dir: Path | None = None, progress: bool = False) -> list[SeedRun]:
    """``[train_bar_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all)."""
    fn = bar.train_seed if resolve_engine(engine) == "reference" else fast_runs.train_bar_seed
    kernels = ("bar", "navigation") if cfg.pretrain_master else ("bar",)
    return map_team_seeds(fn, seeds, cfg, agent_dir, engine=engine, workers=workers, label=f"bar {cfg.agent}",
                          progress=progress, kernels=kernels)


def map_team_seeds(fn: Callable[..., T], seeds: Sequence[int], *args, engine: Engine = "auto", workers: int = 0,
                   label: str = "seeds", progress: bool = False, kernels: Sequence[str] = ("bar",)) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``: on processes for the reference, on threads for the fast engine.

    ``kernels``: the tasks whose fast kernels ``fn`` runs (rvq.engine.warmup).
    """
    seeds = list(seeds)
    if resolve_engine(engine) == "reference":
        return map_seeds(fn, seeds, *args, workers=workers, label=label, progress=progress)
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    ensure_compiled(kernels, workers=workers, note=to_stderr if progress else None)
    progress_bar = ProgressBar(len(seeds), enabled=progress, label=label)
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(fn, *args, seed) for seed in seeds]
        for _ in as_completed(futures):
            progress_bar.advance()
    progress_bar.close()
    return [future.result() for future in futures]
