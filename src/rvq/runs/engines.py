"""Seeds on either engine: the readable reference or the compiled one, over threads or processes.

``engine="reference"`` runs rvq.runs.navigation / rvq.runs.bar; ``engine="fast"`` runs
rvq.runs.fast_runs, whose SeedRun (episode arrays, checkpoint metrics, first success) and
saved agents are the reference's, bit for bit. ``engine="auto"`` is fast when numba is importable.

Seeds run in parallel on threads for the fast engine (its kernels release the GIL, and
threads share the compiled code) and on processes for the reference; each seed is a pure
function of (config, seed), so the results do not depend on the number of workers.
``cfg`` is an experiment's config, duck-typed as the reference modules describe.

The compiled loops run the paper's tasks (``cfg.env.compiled_loop``); the variants of the
paper's Section V (a drawn gate, a moving goal) step their environment in Python. For those, ``fast`` (and
``auto`` with numba) runs the reference loop with the agents' compiled steps, 5-10 times faster than
interpreted ones and the same numbers, and ``reference`` runs everything interpreted.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from rvq.compiled import Engine, resolve_engine
from rvq.runs import bar, fast_runs
from rvq.runs.episodes import SeedRun
from rvq.runs.monitor import RunMonitor
from rvq.runs.navigation import train_seed
from rvq.runs.pool import available_cores, map_seeds
from rvq.runs.signals import signals_held
from rvq.runs.warmup import ensure_compiled, to_stderr

T = TypeVar("T")


def loop_engines(cfg: Any, engine: Engine) -> tuple[str, str]:
    """``(loop, agents)``: the engine of the episode loop and that of the agents' steps."""
    chosen = resolve_engine(engine)
    # the compiled trial knows the paper's two learners alone, not the other schemes
    if chosen == "fast" and not (cfg.env.compiled_loop and bar.scheme_of(cfg) == "master-slave"):
        return "reference", "fast"
    return chosen, chosen


def _say_loop(progress: bool) -> None:
    if progress:
        to_stderr("this variant has no compiled loop: the Python loop runs it with the agents' compiled steps "
                  "(the same numbers as --engine reference, 5-10 times faster)")


def engine_label(cfg: Any, engine: Engine) -> str:
    """What ran, for timing.json: ``fast``, ``reference``, or the Python loop with compiled agents."""
    loop, agents = loop_engines(cfg, engine)
    return loop if loop == agents else "reference loop, compiled agents"

# --- navigation ----------------------------------------------------------------------------


def train_navigation_seed(cfg: Any, seed: int, agent_dir: Path | None = None,
                          engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train navigation`` on the chosen engine; the same SeedRun either way."""
    loop, agents = loop_engines(cfg, engine)
    if loop == "reference":
        return train_seed(cfg, seed, agent_dir, agents)
    return fast_runs.train_navigation_seed(cfg, seed, agent_dir)


def train_navigation_seeds(cfg: Any, seeds: Sequence[int], engine: Engine = "auto",
                           workers: int = 0, agent_dir: Path | None = None,
                           progress: bool = False, streams: Sequence[Any] = ()) -> list[SeedRun]:
    """``[train_navigation_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all).

    The bar counts episodes across seeds; ``streams`` (rvq.runs.monitor) get each checkpoint's
    metrics, as it is evaluated on the reference engine and when its seed finishes on the compiled one.
    """
    seeds = list(seeds)
    monitor = RunMonitor(seeds, cfg.episodes, label=f"navigation {cfg.agent}", progress=progress, streams=streams)
    loop, agents = loop_engines(cfg, engine)
    if loop == "reference":
        if agents == "fast":
            _say_loop(progress)
            ensure_compiled(("agent",), note=to_stderr if progress else None)
        return map_seeds(_reference_seed, seeds, cfg, agent_dir, agents, workers=workers, monitor=monitor)
    ensure_compiled(("navigation",), samples={"navigation": cfg}, note=to_stderr if progress else None)
    return _on_threads(fast_runs.train_navigation_seed, seeds, (cfg,), (agent_dir,), workers, monitor)


def _on_threads(fn: Callable[..., T], seeds: list[int], before: tuple, after: tuple, workers: int,
                monitor: RunMonitor) -> list[T]:
    """``[fn(*before, seed, *after) ...]`` on threads; a kernel call tells nothing until its seed is done."""
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    monitor.start()
    pool = ThreadPoolExecutor(workers)
    try:
        futures = {pool.submit(fn, *before, seed, *after): seed for seed in seeds}
        pending = set(futures)
        while pending:
            # short waits: the kernels release the GIL, and the bar's clock moves between seeds
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in done:
                monitor.seed_done(futures[future], future.result())
            monitor.tick()
        pool.shutdown()
        return [future.result() for future in futures]
    except BaseException:
        # interrupted, or a seed failed: the seeds not started never start, and those in a kernel call,
        # which nothing stops, end theirs before the folder they write into is removed
        with signals_held():
            pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        monitor.close()


def _reference_seed(cfg: Any, agent_dir: Path | None, agents: str, seed: int) -> SeedRun:
    return train_seed(cfg, seed, agent_dir, agents)


# --- the bar -------------------------------------------------------------------------------


def train_team(cfg: Any, seed: int, master=None, slave=None, env_overrides: dict | None = None,
               engine: Engine = "auto"):
    """bar.train_team on the chosen engine: the same (SeedRun, master, slave) either way."""
    loop, agents = loop_engines(cfg, engine)
    if loop == "reference":
        return bar.train_team(cfg, seed, master, slave, env_overrides, agents)
    return fast_runs.train_team(cfg, seed, master, slave, env_overrides)


def evaluate_team(cfg: Any, env, master, slave, min_steps: int, rng: np.random.Generator,
                  engine: Engine = "auto") -> dict:
    """bar.evaluate_team on the chosen engine (``env`` after its seeding reset)."""
    if loop_engines(cfg, engine)[0] == "reference":
        return bar.evaluate_team(cfg, env, master, slave, min_steps, rng)
    return fast_runs.evaluate_team(cfg, env, master, slave, min_steps, rng)


def train_bar_seed(cfg: Any, seed: int, agent_dir: Path | None = None, engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train bar`` (bar.train_seed) on the chosen engine."""
    loop, agents = loop_engines(cfg, engine)
    if loop == "reference":
        return bar.train_seed(cfg, agent_dir, seed, agents)
    return fast_runs.train_bar_seed(cfg, agent_dir, seed)


def train_bar_seeds(cfg: Any, seeds: Sequence[int], engine: Engine = "auto", workers: int = 0,
                    agent_dir: Path | None = None, progress: bool = False,
                    streams: Sequence[Any] = ()) -> list[SeedRun]:
    """``[train_bar_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all).

    The bar counts trials across seeds (the master's pretraining aside); ``streams`` as for navigation.
    """
    loop, agents = loop_engines(cfg, engine)
    if loop == "fast":
        fn, kernels = fast_runs.train_bar_seed, (("bar", "navigation") if cfg.pretrain_master else ("bar",))
    else:
        fn = bar.train_seed if agents == "reference" else _bar_seed_compiled_agents
        kernels = ("agent",) if agents == "fast" else ()
        if kernels:
            _say_loop(progress)
            ensure_compiled(kernels, note=to_stderr if progress else None)
    monitor = RunMonitor(list(seeds), cfg.trials, label=f"bar {cfg.agent}", unit="trials", progress=progress,
                         streams=streams)
    return map_team_seeds(fn, seeds, cfg, agent_dir, engine=loop, workers=workers, kernels=kernels, sample=cfg,
                          monitor=monitor)


def _bar_seed_compiled_agents(cfg: Any, agent_dir: Path | None, seed: int) -> SeedRun:
    return bar.train_seed(cfg, agent_dir, seed, "fast")


def map_team_seeds(fn: Callable[..., T], seeds: Sequence[int], *args, engine: Engine = "auto", workers: int = 0,
                   sample: Any, label: str = "seeds", progress: bool = False, kernels: Sequence[str] = ("bar",),
                   monitor: RunMonitor | None = None) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``: on processes for the reference, on threads for the fast engine.

    ``kernels``: the tasks whose fast kernels ``fn`` runs (rvq.runs.warmup), compiled for ``sample``,
    the bar config of the teams' run. Without a ``monitor``, the bar counts finished seeds.
    """
    seeds = list(seeds)
    monitor = monitor or RunMonitor(seeds, 1, label=label, unit="seeds", progress=progress, listens=False)
    if resolve_engine(engine) == "reference":
        return map_seeds(fn, seeds, *args, workers=workers, monitor=monitor)
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    ensure_compiled(kernels, samples={task: sample for task in kernels}, workers=workers,
                    note=to_stderr if monitor.progress else None)
    return _on_threads(fn, seeds, args, (), workers, monitor)
