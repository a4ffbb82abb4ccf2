"""Running one job inside whichever process a backend chose, and turning the outcome into data.

Everything a job does wrong (raising, returning something that is not a JSON table) becomes an
``"error"`` outcome here, in the worker, so every backend records the same thing. Only
``KeyboardInterrupt`` escapes: it means "stop the sweep", not "this job failed".
"""

from __future__ import annotations

import copy
import json
import pickle
import traceback
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

JobFn = Callable[[dict[str, Any], int], Mapping[str, Any]]


def one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    first = text.splitlines()[0] if text else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def _numpy_to_python(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"job result holds a {type(value).__name__}, which is not JSON data")


def _as_json_data(result: Any) -> dict[str, Any]:
    if not isinstance(result, Mapping):
        raise TypeError(f"job_fn must return a dict, got {type(result).__name__}")
    return json.loads(json.dumps(dict(result), default=_numpy_to_python))


def error_outcome(message: str, trace: str) -> dict[str, Any]:
    return {"status": "error", "result": None, "error": message, "traceback": trace}


def execute_job(job_fn: JobFn | bytes, params: dict[str, Any], seed: int) -> dict[str, Any]:
    """``job_fn(params, seed)`` as an outcome record: status, result, error, traceback.

    ``job_fn`` may arrive pickled, so that a function the worker cannot import is reported as
    this job's error instead of killing the worker process.
    """
    try:
        function = pickle.loads(job_fn) if isinstance(job_fn, bytes) else job_fn
        # A private copy: a job function that edits its params must not change the record.
        result = function(copy.deepcopy(params), seed)
        return {"status": "ok", "result": _as_json_data(result), "error": None, "traceback": None}
    except (Exception, SystemExit) as exc:
        return error_outcome(one_line(exc), traceback.format_exc())
