"""Running the seeds of an experiment on all cores, one process per seed at a time.

Seeds are independent: each is a pure function of (config, seed index), so the results
do not depend on how many processes ran them or in which order they finished.

A run on processes stops whole: SIGTERM and SIGHUP are taken as SIGINT while it runs
(rvq.runs.signals), an interrupt or a failed seed terminates the workers instead
of waiting for their seeds (:func:`stop_workers`), workers leave a terminal's Ctrl-C to the
parent (:func:`interrupts_not_inherited`), and a worker whose parent died, even by SIGKILL,
exits (:func:`exit_with_parent`). No worker outlives the run, and none holds the
caller's stdout open after it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from rvq.runs.monitor import RunMonitor, drain, install, sink_to
from rvq.runs.signals import signals_held, terminations_interrupt

T = TypeVar("T")


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def interrupts_not_inherited() -> Iterator[None]:
    """SIGINT blocked in this thread while the block starts worker processes, which keep the mask for good.

    A terminal's Ctrl-C reaches the whole process group: only the parent should act on it, by
    stopping its workers, not every worker with a traceback of its own, even one still starting.
    Blocked, not ignored: a Ctrl-C in the meantime reaches the parent when the block ends.
    """
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate ``pool``'s worker processes now, whatever they run, and wait for them."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
    else:
        # before 3.14 the executor offers no public way to give up on running calls
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def exit_with_parent() -> None:
    """In a worker process: exit once the parent is gone.

    A worker blocks on its task queue forever if the parent is killed (SIGKILL, OOM): it holds
    the queue's write end itself, so it never sees end-of-file.
    """
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_on, args=(parent.sentinel,), daemon=True).start()


def _exit_on(sentinel: int) -> None:
    multiprocessing.connection.wait([sentinel])
    os._exit(1)


def _start_worker(events: Any) -> None:
    exit_with_parent()
    if events is not None:
        install(events)


def map_seeds(fn: Callable[..., T], seeds: Sequence[int], *args: Any, workers: int = 0,
              label: str = "seeds", progress: bool = True, monitor: RunMonitor | None = None) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``, on ``workers`` processes (0: every core).

    ``fn`` must be a module-level function so spawned workers can import it. ``monitor``
    (rvq.runs.monitor) collects the seeds' episode and checkpoint events while they run;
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
    with terminations_interrupt():
        context = multiprocessing.get_context("spawn")
        events = context.Queue() if monitor.live else None
        results: dict[int, T] = {}
        pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker, initargs=(events,))
        finished = False
        try:
            with interrupts_not_inherited():  # the workers start as the seeds are submitted
                futures = {pool.submit(fn, *args, seed): seed for seed in seeds}
            pending = set(futures)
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
            finished = True
        finally:
            if finished:
                _shut_down(pool, events, monitor)
            else:  # interrupted, or a seed failed: the other seeds' results would be thrown away
                with signals_held():  # a second Ctrl-C would leave the workers not yet stopped running
                    stop_workers(pool)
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
