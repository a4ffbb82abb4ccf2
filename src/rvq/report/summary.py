"""The summary of a training run over its seeds: what ``summary.json`` holds and ``--json`` prints.

``summarise`` reads of ``cfg`` (an experiment's config, duck-typed) its ``agent``, ``seeds``,
``episodes``, ``base_seed`` and ``checkpoints``; of each run (a rvq.runs.episodes.SeedRun) its
``checkpoints``, ``first_success`` and ``episodes["steps"]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rvq import __version__
from rvq.files import finite_json
from rvq.report.labels import label_problem

SPREAD_METRICS = ("greedy_return", "greedy_steps", "greedy_path_length", "greedy_path_ratio", "greedy_step_ratio",
                  "greedy_aided_steps", "greedy_aided_path_ratio", "greedy_aided_step_ratio", "epsilon_steps")
"""Navigation reports path length / optimal length; the bar, greedy steps / geometric minimum steps.
``greedy_*`` is the policy as learned; ``greedy_aided_*`` the same policy with the evaluation-time
deadlock aid (``greedy_unstick``), which the robot tasks report beside it."""
RATE_METRICS = ("greedy_success", "greedy_aided_success", "epsilon_success")


def summarise(cfg: Any, runs: list, optimal_path_length: float, optimal_steps: int, experiment: str) -> dict:
    """Per checkpoint: success rates (mean over seeds) and median / IQR of the step metrics."""
    checkpoints = []
    for i, episode in enumerate(cfg.checkpoints):
        rows = [r.checkpoints[i] for r in runs]
        entry: dict[str, Any] = {"episode": episode}
        for key in RATE_METRICS:
            if key in rows[0]:
                entry[key] = float(np.mean([row[key] for row in rows]))
        for key in SPREAD_METRICS:
            if key in rows[0]:
                entry[key] = median_iqr([row[key] for row in rows])
        checkpoints.append(entry)
    first = [r.first_success for r in runs]
    # seeds of a step-budgeted run complete different numbers of episodes
    train_steps = [int(np.sum(r.episodes["steps"])) for r in runs]
    # NaN as None here already, so the returned summary (printed by --json) equals summary.json
    return finite_json({
        "experiment": experiment,
        "rvq_version": __version__,
        "agent": cfg.agent,
        "seeds": cfg.seeds,
        "episodes": cfg.episodes,
        "base_seed": cfg.base_seed,
        "optimal_path_length": None if math.isnan(optimal_path_length) else optimal_path_length,
        "optimal_steps": optimal_steps,
        "first_success_median": median_first_success(first),
        "first_success": first,
        "never_succeeded": sum(f is None for f in first),
        "training_steps_total_median": float(np.median(train_steps)),
        "final": checkpoints[-1],
        "final_per_seed": {k: [r.checkpoints[-1][k] for r in runs] for k in runs[0].checkpoints[-1] if k != "episode"},
        "checkpoints": checkpoints,
    })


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


def _number_or_none(value: Any) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))


def _metric(value: Any) -> bool:
    """A summary's metric: a number (or null), or its spread over seeds, a table of them."""
    return _number_or_none(value) or (isinstance(value, dict) and all(map(_number_or_none, value.values())))


def summary_problem(s: dict) -> str | None:
    """What in a summary.json is not of the shape rvq writes (the keys readers use, with their types), or None.

    Keys it lacks are left to the reader that needs them, which names them; a key of the wrong type is refused
    here, before any reader trips on it.
    """
    def whole(key: str, least: int) -> bool:
        v = s[key]
        return isinstance(v, int) and not isinstance(v, bool) and v >= least

    for key, least in (("seeds", 1), ("episodes", 1), ("steps", 0), ("base_seed", 0)):
        if key in s and not whole(key, least):
            return f"{key} must be an integer of at least {least}, got {s[key]!r}"
    if "wall_clock_s" in s and not (_number_or_none(s["wall_clock_s"]) and s["wall_clock_s"] is not None):
        return f"wall_clock_s must be a number of seconds, got {s['wall_clock_s']!r}"
    for key in ("experiment", "agent", "algo", "episode_unit"):
        if key in s and not isinstance(s[key], str):
            return f"{key} must be a string, got {s[key]!r}"
    if s.get("label") is not None and not isinstance(s["label"], str):
        return f"label must be a string, got {s['label']!r}"
    if s.get("label") is not None and label_problem(s["label"]):
        return f"label {s['label'][:80]!r}: {label_problem(s['label'])}"
    if "final" in s and not (isinstance(s["final"], dict) and all(map(_metric, s["final"].values()))):
        return "final must be a table of numbers"
    if "checkpoints" in s and not (isinstance(s["checkpoints"], list) and all(
            isinstance(c, dict) and all(map(_metric, c.values())) for c in s["checkpoints"])):
        return "checkpoints must be a list of tables of numbers"
    per_seed = s.get("final_per_seed")
    if per_seed is not None and not (isinstance(per_seed, dict) and all(
            isinstance(v, list) and all(map(_number_or_none, v)) for v in per_seed.values())):
        return "final_per_seed must be a table of lists of numbers"
    return None
