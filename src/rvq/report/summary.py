"""The summary of a training run over its seeds: what ``summary.json`` holds and ``--json`` prints.

``summarise`` reads of ``cfg`` (an experiment's config, duck-typed) its ``agent``, ``seeds``,
``episodes``, ``base_seed`` and ``checkpoints``; of each run (a rvq.engine.episodes.SeedRun) its
``checkpoints``, ``first_success`` and ``episodes["steps"]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rvq import __version__
from rvq.files import finite_json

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
