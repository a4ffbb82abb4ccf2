"""Running the seeds of an experiment on all cores, and summarising them over seeds.

Seeds are independent: each is a pure function of (config, seed index), so the results
do not depend on how many processes ran them or in which order they finished.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

import numpy as np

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
            for future in _as_completed(futures):
                results[futures[future]] = future.result()
                bar.advance()
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    bar.close()
    return [results[s] for s in seeds]


def _as_completed(futures):
    from concurrent.futures import as_completed

    return as_completed(futures)


def checkpoint_schedule(total: int, every: int) -> list[int]:
    """Evaluate every ``every`` episodes and always after the last one."""
    points = list(range(every, total + 1, every))
    return points if points and points[-1] == total else points + [total]


def median_iqr(values: Sequence[float]) -> dict[str, float | None]:
    """Median and quartiles over seeds, ignoring NaN (a failed seed has no steps to goal)."""
    arr = np.asarray(values, dtype=np.float64)
    arr = arr[np.isfinite(arr)]
    if arr.size == 0:
        return {"median": None, "q25": None, "q75": None, "n": 0}
    q25, med, q75 = np.percentile(arr, [25, 50, 75])
    return {"median": float(med), "q25": float(q25), "q75": float(q75), "n": int(arr.size)}


def median_first_success(first: Sequence[int | None]) -> float | None:
    """The median first-success episode; a seed that never succeeded counts as infinitely late."""
    values = sorted(math.inf if f is None else f for f in first)
    med = float(np.median(values)) if values else math.inf
    return None if math.isinf(med) else med
