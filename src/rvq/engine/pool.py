"""Running the seeds of an experiment on all cores, one process per seed at a time.

Seeds are independent: each is a pure function of (config, seed index), so the results
do not depend on how many processes ran them or in which order they finished.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from rvq.engine.monitor import RunMonitor, drain, install, sink_to

T = TypeVar("T")


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def map_seeds(fn: Callable[..., T], seeds: Sequence[int], *args: Any, workers: int = 0,
              label: str = "seeds", progress: bool = True, monitor: RunMonitor | None = None) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``, on ``workers`` processes (0: every core).

    ``fn`` must be a module-level function so spawned workers can import it. ``monitor``
    (rvq.engine.monitor) collects the seeds' episode and checkpoint events while they run;
    without one, the bar counts finished seeds.
    """
    seeds = list(seeds)
    monitor = monitor or RunMonitor(seeds, 1, label=label, unit="seeds", progress=progress, listens=False)
    workers = available_cores() if workers <= 0 else workers
    workers = min(workers, len(seeds))
    monitor.start()
    try:
        if workers <= 1:
            out = []
            with sink_to(monitor.handle if monitor.live else None):
                for seed in seeds:
                    out.append(fn(*args, seed))
                    monitor.seed_done(seed, out[-1])
            return out
        return _on_processes(fn, seeds, args, workers, monitor)
    finally:
        monitor.close()


def _on_processes(fn: Callable[..., T], seeds: list[int], args: tuple, workers: int, monitor: RunMonitor) -> list[T]:
    context = multiprocessing.get_context("spawn")
    events = context.Queue() if monitor.live else None
    results: dict[int, T] = {}
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=install if events else None,
                               initargs=(events,) if events else ())
    futures = {pool.submit(fn, *args, seed): seed for seed in seeds}
    pending = set(futures)
    try:
        while pending:
            # short waits, so that the bar and the streams move while seeds run
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            if events is not None:
                drain(events, monitor.handle)
            monitor.tick()
            for future in done:
                seed = futures[future]
                results[seed] = future.result()
                monitor.seed_done(seed, results[seed])
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        _shut_down(pool, events, monitor)
    return [results[s] for s in seeds]


def _shut_down(pool: ProcessPoolExecutor, events: Any, monitor: RunMonitor) -> None:
    """Stop the workers while still reading their events: a worker exits only once its queue's
    buffer reached the pipe, which blocks while the pipe is full and nobody reads it."""
    if events is None:
        pool.shutdown()
        return
    closer = threading.Thread(target=pool.shutdown)
    closer.start()
    while closer.is_alive():
        drain(events, monitor.handle)
        closer.join(0.05)
    drain(events, monitor.handle)
