"""The ray backend against a real local runtime (about 5-10 s to start).

Ray workers do not inherit the driver's ``sys.path``; they are given this folder through
``PYTHONPATH``, set before the runtime starts, so they can import ``sweep_toyjobs``.
"""

import os
from pathlib import Path

import pytest

import sweep_toyjobs
from rvq.sweep import load_results, run_sweep

ray = pytest.importorskip("ray", reason="ray is not installed (pip install -e '.[ray]')")

HERE = str(Path(__file__).resolve().parent)


@pytest.fixture(scope="module")
def local_ray():
    previous = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (HERE, previous) if p)
    try:
        ray.init(num_cpus=2, include_dashboard=False)
        yield
    finally:
        ray.shutdown()
        if previous is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = previous


def folder_bytes(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file() and p.name != ".sweep.lock"}


def test_ray_backend_writes_the_same_files_as_serial(tmp_path, make_spec, local_ray):
    curse = tmp_path / "curse"
    curse.touch()
    spec = make_spec(tmp_path, seeds=2, curse_file=str(curse))
    serial = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "serial", backend="serial", progress=False)
    on_ray = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "ray", backend="ray", progress=False)
    assert ray.is_initialized()  # a runtime the caller started is left running
    assert (on_ray.ran, on_ray.failed) == (serial.ran, serial.failed) == (8, 4)
    assert folder_bytes(tmp_path / "serial") == folder_bytes(tmp_path / "ray")
    assert sum(r["status"] == "ok" for r in load_results(tmp_path / "ray")) == 4

    resumed = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "ray", backend="ray", progress=False)
    assert (resumed.skipped, resumed.ran) == (4, 4)  # only the failed jobs are retried
