"""Running the seeds of an experiment on all cores, one process per seed at a time.

Seeds are independent: each is a pure function of (config, seed index), so the results
do not depend on how many processes ran them or in which order they finished.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from rvq.progress import ProgressBar

T = TypeVar("T")


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def map_seeds(fn: Callable[..., T], seeds: Sequence[int], *args: Any, workers: int = 0,
              label: str = "seeds", progress: bool = True) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``, on ``workers`` processes (0: every core).

    ``fn`` must be a module-level function so spawned workers can import it.
    """
    workers = available_cores() if workers <= 0 else workers
    workers = min(workers, len(seeds))
    bar = ProgressBar(len(seeds), enabled=progress, label=label)
    if workers <= 1:
        out = []
        for seed in seeds:
            out.append(fn(*args, seed))
            bar.advance()
        bar.close()
        return out
    results: dict[int, T] = {}
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(fn, *args, seed): seed for seed in seeds}
        try:
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                bar.advance()
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    bar.close()
    return [results[s] for s in seeds]
