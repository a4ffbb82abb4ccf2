"""Serial and process-pool backends. Each is a generator of ``(job, outcome)`` pairs in order
of completion; closing it early (Ctrl-C, an error in the caller) stops its workers.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from rvq.runs.pool import exit_with_parent, interrupts_not_inherited, stop_workers
from rvq.sweep.execute import JobFn, error_outcome, execute_job
from rvq.sweep.jobs import Job

Completed = Iterator[tuple[Job, dict[str, Any]]]

WORKER_DIED = "worker process died while running this job (killed, out of memory, or os._exit)"


def local_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS and Windows have no affinity masks
        return os.cpu_count() or 1


def run_serial(jobs: Sequence[Job], job_fn: JobFn, *, workers: int | None = None, address: str | None = None) -> Completed:
    for job in jobs:
        yield job, execute_job(job_fn, job.params, job.seed)


def _prepare_worker() -> None:
    # Ctrl-C reaches the whole process group; only the driver should react to it, by
    # stopping the workers, instead of every worker printing its own traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent()


def _start_pool(workers: int) -> ProcessPoolExecutor:
    # spawn: workers start from a clean interpreter, which behaves the same on every OS and
    # never inherits locks or threads of the driver the way fork can.
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_prepare_worker)


def _submit(pool: ProcessPoolExecutor, fn, *args) -> Future:
    # a submit may start a worker, which must not take a Ctrl-C meant for the driver while it starts
    with interrupts_not_inherited():
        return pool.submit(fn, *args)


def _stop_pool(pool: ProcessPoolExecutor, *, abandon_running: bool) -> None:
    if abandon_running:
        stop_workers(pool)
    else:
        pool.shutdown(wait=True, cancel_futures=True)


def run_process(jobs: Sequence[Job], job_fn: JobFn, *, workers: int | None = None, address: str | None = None) -> Completed:
    """Jobs on a pool of ``workers`` local processes (default: all cores).

    At most ``workers`` jobs are handed out at a time, so when a worker dies the jobs that
    were lost with it are known. They are run again at the end one at a time in a fresh
    process, which tells the job that kills its worker (recorded as an error) from the ones
    that merely shared the pool with it (which then finish normally).
    """
    workers = workers or local_cores()
    try:
        pickled_fn = pickle.dumps(job_fn)
    except (pickle.PicklingError, AttributeError, TypeError):
        raise TypeError(f"job_fn must be a top-level function that worker processes can import, got {job_fn!r}") from None
    queue = deque(jobs)
    suspects: list[Job] = []
    while queue:
        lost = yield from _run_until_broken(queue, pickled_fn, min(workers, len(queue)))
        suspects.extend(lost)
    if suspects:
        _check_workers_start()
    for job in suspects:
        yield from _run_alone(job, pickled_fn)


def _no_op() -> None:
    return None


def _check_workers_start() -> None:
    # If workers die before running anything (the driver's main module cannot be re-imported,
    # a broken environment), every job would be retried alone and blamed; say so instead.
    pool = _start_pool(1)
    try:
        _submit(pool, _no_op).result()
    except BrokenProcessPool:
        raise RuntimeError(
            "process-pool workers die on start-up (see their output above); backend='serial' runs the jobs in this process"
        ) from None
    finally:
        _stop_pool(pool, abandon_running=False)


def _run_until_broken(queue: deque[Job], pickled_fn: bytes, workers: int) -> Iterator[tuple[Job, dict[str, Any]]]:
    """Run jobs from ``queue`` until it is empty or a worker dies; return the jobs lost then."""
    pool = _start_pool(workers)
    in_flight: dict[Future, Job] = {}
    finished = False
    try:
        while queue or in_flight:
            while queue and len(in_flight) < workers:
                try:
                    future = _submit(pool, execute_job, pickled_fn, queue[0].params, queue[0].seed)
                except BrokenProcessPool:  # broke since the last wait; queue[0] never started
                    return (yield from _harvest_broken(in_flight))
                in_flight[future] = queue.popleft()
            done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            broken = False
            for future in done:
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                yield in_flight.pop(future), outcome
            if broken:
                return (yield from _harvest_broken(in_flight))
        finished = True
        return []
    finally:
        _stop_pool(pool, abandon_running=not finished)


def _harvest_broken(in_flight: dict[Future, Job]) -> Iterator[tuple[Job, dict[str, Any]]]:
    """Results that still made it out of a broken pool; return the jobs that did not."""
    # A broken pool settles every future it holds, so this wait is short; it keeps a job
    # that finished just before the break from being run a second time.
    wait(in_flight)
    lost = []
    for future, job in in_flight.items():
        if future.exception() is None:
            yield job, future.result()
        else:
            lost.append(job)
    in_flight.clear()
    return lost


def _run_alone(job: Job, pickled_fn: bytes) -> Iterator[tuple[Job, dict[str, Any]]]:
    pool = _start_pool(1)
    finished = False
    try:
        try:
            outcome = _submit(pool, execute_job, pickled_fn, job.params, job.seed).result()
        except BrokenProcessPool:
            outcome = error_outcome(WORKER_DIED, "")
        finished = True
    finally:
        _stop_pool(pool, abandon_running=not finished)
    yield job, outcome
