"""Toy job functions for the sweep tests; top-level so worker processes can import them.

Jobs leave a marker file per completed run in ``params["marker_dir"]``, so tests can count
how often each job really ran, across processes and runs. Misbehaviour (raising, a
KeyboardInterrupt, killing the worker) is switched on by files named in the params, so the
same spec can misbehave in one run and not in the next.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

import numpy as np

from rvq.errors import ConfigError
from rvq.sweep import SweepSpec

KNOWN = {"a", "b", "marker_dir", "curse_file", "trap_file", "trap_a", "sleep", "pid_dir"}


def validate(experiment: str, params: dict) -> None:
    if experiment != "toy":
        raise ConfigError(f"unknown experiment '{experiment}' (known: toy)")
    for name in params:
        if name not in KNOWN:
            raise ConfigError(f"unknown parameter '{name}' for experiment 'toy'")


def make_spec(marker_dir: Path, *, seeds: int = 3, grid: dict | None = None, **base) -> SweepSpec:
    return SweepSpec(
        experiment="toy",
        seeds=seeds,
        base={"marker_dir": str(marker_dir), **base},
        grid={"a": [1, 2], "b": [10, 20]} if grid is None else grid,
        validate=validate,
    )


def job_key(params: dict, seed: int) -> str:
    return f"a{params.get('a')}-b{params.get('b')}-s{seed}"


def completions(marker_dir: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for marker in Path(marker_dir).glob("*.done"):
        key = marker.name.rsplit("-", 1)[0]
        counts[key] = counts.get(key, 0) + 1
    return counts


def _mark_done(params: dict, seed: int) -> None:
    Path(params["marker_dir"], f"{job_key(params, seed)}-{uuid.uuid4().hex}.done").touch()


def _sprung(params: dict) -> bool:
    """True once, for the trapped job: the trap file is removed as it springs."""
    trap = params.get("trap_file")
    if trap is None or params.get("a") != params.get("trap_a"):
        return False
    try:
        os.unlink(trap)
    except FileNotFoundError:
        return False
    return True


def toy_job(params: dict, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    if params.get("pid_dir"):
        Path(params["pid_dir"], str(os.getpid())).touch()
    time.sleep(params.get("sleep", 0))
    curse = params.get("curse_file")
    if curse and params.get("a") == 2 and Path(curse).exists():
        raise ValueError("a = 2 is cursed\nsecond line of the message")
    result = {"score": params["a"] * params["b"] + rng.normal(), "draw": rng.integers(1_000_000), "seed": seed}
    _mark_done(params, seed)
    return result


def interrupting_job(params: dict, seed: int) -> dict:
    if _sprung(params):
        raise KeyboardInterrupt
    return toy_job(params, seed)


def worker_killing_job(params: dict, seed: int) -> dict:
    if _sprung(params):
        os._exit(3)
    return toy_job(params, seed)


def always_killing_job(params: dict, seed: int) -> dict:
    if params.get("a") == params.get("trap_a"):
        os._exit(4)
    return toy_job(params, seed)


def non_dict_job(params: dict, seed: int) -> list:
    return [seed]


def numpy_job(params: dict, seed: int) -> dict:
    return {"f32": np.float32(0.5), "i64": np.int64(7), "vector": np.arange(3), "flag": np.bool_(True)}


def unjsonable_job(params: dict, seed: int) -> dict:
    return {"when": object()}
