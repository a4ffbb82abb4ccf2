"""Compiling the fast engine before a run needs it, one process per task.

Numba compiles a kernel the first time it is called and caches the machine code on disk
(rvq.fast.cache), so only the first run on a machine waits: about 45 s for the
navigation kernels and a minute for the bar's, on one core each. A run that needs both
(``rvq reproduce``, a bar run with a pretrained master) on more than one worker compiles
them side by side, so on two cores it waits for the longer one only. ``rvq compile`` does
it ahead of time.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

from rvq import fast
from rvq.experiments.runs import available_cores

KERNELS = {
    "navigation": ("train_run", "learn_episode", "eval_episode"),
    "bar": ("team_run", "learn_trial", "eval_trial"),
}
"""Each task's entry kernels: compiling these compiles everything they call."""

TASKS = tuple(KERNELS)


def missing(tasks: Sequence[str] = TASKS) -> list[str]:
    """The tasks among ``tasks`` whose kernels would compile on their first call."""
    k = fast.kernels()  # importing the kernels first drops a stale cache
    from rvq.fast.cache import is_compiled

    return [task for task in tasks if not all(is_compiled(getattr(k, name)) for name in KERNELS[task])]


def to_stderr(message: str) -> None:
    print(f"rvq: {message}", file=sys.stderr, flush=True)


def ensure_compiled(tasks: Sequence[str] = TASKS, *, workers: int = 0, now: bool = False,
                    note: Callable[[str], None] | None = None) -> dict[str, float]:
    """Compile the kernels of ``tasks`` that are not cached yet; the seconds of each task compiled here.

    Several tasks compile in parallel processes, one per task, on up to ``workers`` cores
    (0: all). One task, or one core, compiles in this process: at once with ``now``,
    otherwise on the kernels' first call, by the run that asked. ``note`` hears what is
    compiled, before the wait.
    """
    todo = missing(tasks)
    if not todo:
        return {}
    if note is not None:
        note(f"compiling the fast engine for {' and '.join(todo)} (the first run on this machine; "
             "cached for the next)")
    workers = min(available_cores() if workers <= 0 else workers, len(todo))
    if workers >= 2:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            return dict(zip(todo, pool.map(compile_task, todo)))
    return {task: compile_task(task) for task in todo} if now else {}


def compile_task(task: str) -> float:
    """Compile one task's kernels by running them on the smallest problem; the seconds it took."""
    from rvq.experiments.bar import BarConfig, BarEnvConfig
    from rvq.experiments.bar_engine import train_bar_seeds
    from rvq.experiments.engines import train_navigation_seeds
    from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig

    started = time.perf_counter()
    if task == "navigation":
        cfg = NavigationConfig(seeds=1, episodes=1, eval_every=1, eval_epsilon_episodes=1,
                               env=NavigationEnvConfig(max_episode_steps=2))
        train_navigation_seeds(cfg, [0], engine="fast", workers=1)
    elif task == "bar":
        cfg = BarConfig(seeds=1, trials=1, eval_every=1, eval_epsilon_episodes=1, env=BarEnvConfig(max_cycles=2))
        train_bar_seeds(cfg, [0], engine="fast", workers=1)
    else:
        raise ValueError(f"no fast kernels for task {task!r}; tasks: {', '.join(TASKS)}")
    return time.perf_counter() - started
