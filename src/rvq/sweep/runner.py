"""``run_sweep``: run every job of a spec that has no successful record yet, on one backend."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rvq.errors import ConfigError
from rvq.progress import ProgressBar
from rvq.sweep.backends import run_process, run_serial
from rvq.sweep.execute import JobFn
from rvq.sweep.jobs import Job
from rvq.sweep.spec import SweepSpec
from rvq.sweep.store import SweepFolder

BACKENDS = ("serial", "process", "ray")


@dataclass(frozen=True)
class SweepOutcome:
    """What one ``run_sweep`` call did. ``failed_ids`` name the jobs whose record is an error."""

    total: int
    skipped: int
    ran: int
    failed_ids: tuple[str, ...]

    @property
    def failed(self) -> int:
        return len(self.failed_ids)

    @property
    def ok(self) -> bool:
        return not self.failed_ids


def _backend(name: str) -> Any:
    if name == "serial":
        return run_serial
    if name == "process":
        return run_process
    if name == "ray":
        from rvq.sweep.ray_backend import import_ray, run_ray

        import_ray()  # fail before the out_dir is touched
        return run_ray
    raise ConfigError(f"unknown backend '{name}' (choose one of: {', '.join(BACKENDS)})")


def _record(job: Job, outcome: dict[str, Any]) -> dict[str, Any]:
    # No timings or host names: a record depends only on the job, so every backend writes
    # the same bytes and results can be compared file by file.
    return {
        "id": job.id,
        "experiment": job.experiment,
        "params": job.params,
        "seed_index": job.seed_index,
        "seed": job.seed,
        **outcome,
    }


def run_sweep(
    spec: SweepSpec,
    job_fn: JobFn,
    out_dir: str | Path,
    backend: str = "process",
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> SweepOutcome:
    """Run every job of ``spec`` not yet finished in ``out_dir``; return what happened.

    ``job_fn(params, seed) -> dict`` must be a top-level function (worker processes import it
    by name) returning JSON data (numpy scalars and arrays are converted). Each finished job
    is written at once to ``out_dir/jobs/<id>.json``, so an interrupted sweep loses only the
    jobs that were running; calling again runs the missing and the failed ones. A job that
    raises is recorded with ``status: "error"`` and the others go on. ``Ctrl-C`` stops the
    workers and re-raises ``KeyboardInterrupt``.

    ``backend``: ``"serial"`` (in this process), ``"process"`` (a local process pool with
    ``workers`` processes, default all cores) or ``"ray"`` (``address`` of a cluster, or a
    local runtime with ``workers`` CPUs). Results do not depend on the backend.
    """
    run_backend = _backend(backend)
    if address is not None and backend != "ray":
        raise ConfigError(f"address is only used by the ray backend, not '{backend}'")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"workers must be a positive integer, got {workers!r}")
    folder = SweepFolder(out_dir)
    with folder.locked():
        folder.claim(spec.to_dict())
        folder.remove_stale_temp_files()
        jobs = spec.jobs()
        finished = folder.finished_ids()
        todo = [job for job in jobs if job.id not in finished]
        bar = ProgressBar(len(todo), enabled=progress)
        failed: list[str] = []
        completed = run_backend(todo, job_fn, workers=workers, address=address)
        try:
            for job, outcome in completed:
                folder.write_record(_record(job, outcome))
                if outcome["status"] != "ok":
                    failed.append(job.id)
                bar.advance(failed=outcome["status"] != "ok")
        except KeyboardInterrupt:
            bar.close(f"sweep interrupted: {bar.done} of {len(todo)} jobs finished; run it again to resume" if progress else None)
            raise
        finally:
            completed.close()
    summary = SweepOutcome(total=len(jobs), skipped=len(jobs) - len(todo), ran=len(todo), failed_ids=tuple(failed))
    bar.close(_summary_line(summary, folder) if progress else None)
    return summary


def _summary_line(outcome: SweepOutcome, folder: SweepFolder) -> str:
    text = f"sweep: {outcome.total} jobs, {outcome.skipped} done before, {outcome.ran} ran now"
    if outcome.failed:
        text += f", {outcome.failed} failed (status \"error\" in {folder.jobs_dir}; a re-run retries them)"
    return text
