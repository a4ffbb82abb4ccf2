"""Interrupted sweeps: Ctrl-C, a worker killed mid-job, the driver itself killed."""

import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sweep_toyjobs
from rvq.sweep import load_results, run_sweep
from rvq.sweep.backends import WORKER_DIED

HERE = Path(__file__).resolve().parent


def recorded_ok(out):
    return {r["id"]: r for r in load_results(out) if r["status"] == "ok"}


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_after_a_keyboard_interrupt_a_rerun_runs_only_the_missing_jobs(tmp_path, make_spec, backend):
    trap = tmp_path / "trap"
    trap.touch()
    spec = make_spec(tmp_path, seeds=2, trap_file=str(trap), trap_a=2)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, sweep_toyjobs.interrupting_job, out, backend=backend, workers=2, progress=False)
    assert multiprocessing.active_children() == []  # the pool's workers were stopped
    finished_first = recorded_ok(out)
    assert 0 < len(finished_first) < 8
    assert not list(out.rglob(".tmp*"))

    outcome = run_sweep(spec, sweep_toyjobs.interrupting_job, out, backend=backend, workers=2, progress=False)
    assert (outcome.skipped, outcome.ran, outcome.failed) == (len(finished_first), 8 - len(finished_first), 0)
    assert len(recorded_ok(out)) == 8
    runs = sweep_toyjobs.completions(tmp_path)
    for record in finished_first.values():
        assert runs[sweep_toyjobs.job_key(record["params"], record["seed"])] == 1


def test_a_job_whose_worker_died_once_is_rerun_and_the_sweep_completes(tmp_path, make_spec):
    trap = tmp_path / "trap"
    trap.touch()
    spec = make_spec(tmp_path, seeds=2, trap_file=str(trap), trap_a=2)
    outcome = run_sweep(spec, sweep_toyjobs.worker_killing_job, tmp_path / "out", backend="process", workers=2, progress=False)
    assert not trap.exists()  # the trap did spring
    assert (outcome.ran, outcome.failed) == (8, 0)
    assert len(recorded_ok(tmp_path / "out")) == 8


def test_a_job_that_always_kills_its_worker_is_recorded_as_an_error(tmp_path, make_spec):
    spec = make_spec(tmp_path, seeds=1, grid={"a": [1, 2, 3], "b": [10]}, trap_a=2)
    out = tmp_path / "out"
    outcome = run_sweep(spec, sweep_toyjobs.always_killing_job, out, backend="process", workers=2, progress=False)
    assert outcome.failed == 1
    (failure,) = [r for r in load_results(out) if r["status"] == "error"]
    assert failure["params"]["a"] == 2 and failure["error"] == WORKER_DIED
    assert len(recorded_ok(out)) == 2

    again = run_sweep(spec, sweep_toyjobs.always_killing_job, out, backend="process", workers=2, progress=False)
    assert (again.skipped, again.ran, again.failed) == (2, 1, 1)


def _start_driver(tmp_path, backend):
    code = (
        "import sys, sweep_toyjobs\n"
        "from rvq.sweep import run_sweep\n"
        f"spec = sweep_toyjobs.make_spec({str(tmp_path)!r}, seeds=3, sleep=0.1, pid_dir={str(tmp_path / 'pids')!r})\n"
        f"run_sweep(spec, sweep_toyjobs.toy_job, {str(tmp_path / 'out')!r}, backend={backend!r}, workers=2, progress=False)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, "-c", code], env=env, stderr=subprocess.DEVNULL)


def _wait_for(condition, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.02)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_after_the_driver_is_killed_a_rerun_completes_without_redoing_recorded_jobs(tmp_path, make_spec, backend):
    (tmp_path / "pids").mkdir()
    jobs_dir = tmp_path / "out" / "jobs"
    driver = _start_driver(tmp_path, backend)
    try:
        _wait_for(lambda: jobs_dir.is_dir() and len(list(jobs_dir.glob("*.json"))) >= 3)
    finally:
        driver.send_signal(signal.SIGKILL)
        driver.wait()
    worker_pids = [int(p.name) for p in (tmp_path / "pids").iterdir() if int(p.name) != driver.pid]
    # Workers notice their driver is gone and exit instead of waiting for work forever.
    _wait_for(lambda: not any(_alive(pid) for pid in worker_pids), timeout=10)

    finished_first = recorded_ok(tmp_path / "out")
    spec = make_spec(tmp_path, seeds=3, sleep=0.1, pid_dir=str(tmp_path / "pids"))
    outcome = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    assert (outcome.skipped, outcome.ran, outcome.failed) == (len(finished_first), 12 - len(finished_first), 0)
    assert len(recorded_ok(tmp_path / "out")) == 12
    assert not list((tmp_path / "out").rglob(".tmp*"))
    runs = sweep_toyjobs.completions(tmp_path)
    for record in finished_first.values():
        assert runs[sweep_toyjobs.job_key(record["params"], record["seed"])] == 1
