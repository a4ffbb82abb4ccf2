"""The ray backend: jobs as ray tasks on a local runtime or an existing cluster.

Ray is an optional dependency (``pip install -e '.[ray]'`` from a checkout) and is imported only here, when this
backend is asked for.

Shutdown: a local runtime started here has no dashboard (``include_dashboard=False``) and is
stopped with ``ray.shutdown()`` when the sweep ends, fails, is interrupted (Ctrl-C) or is sent
SIGTERM / SIGHUP. Only ``kill -9`` of the driver gives it no chance to: Ray's own processes
(raylet, GCS, the runtime-env agent) may then outlive it, and ``ray stop`` ends them. The
sweep itself loses nothing: re-running the same command resumes it (rvq.sweep.store).
"""

from __future__ import annotations

import contextlib
import logging
from collections import deque
from collections.abc import Sequence
from typing import Any

from rvq.errors import ConfigError
from rvq.runs.signals import terminations_interrupt
from rvq.sweep.backends import Completed
from rvq.sweep.execute import JobFn, error_outcome, execute_job, one_line
from rvq.sweep.jobs import Job


def import_ray() -> Any:
    """The ray module, or a ConfigError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError("ray backend needs ray: pip install -e '.[ray]' from a checkout of rvq") from None
    return ray


def run_ray(jobs: Sequence[Job], job_fn: JobFn, *, workers: int | None = None, address: str | None = None) -> Completed:
    """Jobs as ray tasks, one CPU each.

    Uses the runtime this process is already connected to if there is one; otherwise
    connects to ``address``, or starts a local runtime with ``workers`` CPUs (default: all
    cores). A runtime started here is shut down at the end. Ray re-runs a task whose worker
    died (its ``max_retries``); a task lost for good is recorded as an error.
    """
    ray = import_ray()
    if not jobs:
        return
    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.WARNING}
        if address is None:
            options["num_cpus"] = workers
        ray.init(address=address, **options)
    in_flight: dict[Any, Job] = {}
    restore = terminations_interrupt() if started_here else contextlib.nullcontext()
    try:
        restore.__enter__()
        remote_execute = ray.remote(num_cpus=1)(execute_job)
        shipped_fn = ray.put(job_fn)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        # Twice the CPUs, so each CPU has its next job waiting while a result travels back.
        window = 2 * (min(workers, cpus) if workers else cpus)
        queue = deque(jobs)
        while queue or in_flight:
            while queue and len(in_flight) < window:
                job = queue.popleft()
                in_flight[remote_execute.remote(shipped_fn, job.params, job.seed)] = job
            ready, _ = ray.wait(list(in_flight), num_returns=1)
            for ref in ready:
                job = in_flight.pop(ref)
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    outcome = error_outcome(f"ray could not run this job: {one_line(exc)}", str(exc))
                yield job, outcome
    finally:
        for ref in in_flight:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()
        restore.__exit__(None, None, None)
