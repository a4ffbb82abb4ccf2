"""Summaries and files of a navigation training run (``rvq train navigation``).

Layout of an output folder:
- ``config.toml``: the resolved configuration (re-run it with ``--config``).
- ``episodes.csv``: one row per (seed, training episode).
- ``checkpoints.csv``: one row per (seed, evaluation checkpoint).
- ``summary.json``: per checkpoint, medians and IQRs over seeds; success rates; first success.
- ``agents/seed_NNN.npz``: each seed's trained agent.
- ``timing.json``: the run's wall clock and worker count, apart so that summary.json repeats exactly.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq import __version__
from rvq.config import dumps_toml, to_dict
from rvq.errors import CheckpointError
from rvq.files import finite_json, write_json_atomic, write_text_atomic
from rvq.experiments.runs import median_first_success, median_iqr

SPREAD_METRICS = ("greedy_return", "greedy_steps", "greedy_path_length", "greedy_path_ratio", "greedy_step_ratio",
                  "greedy_plain_steps", "greedy_plain_path_ratio", "greedy_plain_step_ratio", "epsilon_steps")
"""Navigation reports path length / optimal length; the bar, greedy steps / geometric minimum steps."""
RATE_METRICS = ("greedy_success", "greedy_plain_success", "epsilon_success")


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
    train_steps = np.stack([r.episodes["steps"] for r in runs])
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
        "training_steps_total_median": float(np.median(train_steps.sum(axis=1))),
        "final": checkpoints[-1],
        "final_per_seed": {k: [r.checkpoints[-1][k] for r in runs] for k in runs[0].checkpoints[-1] if k != "episode"},
        "checkpoints": checkpoints,
    })


def write_outputs(out: Path, cfg: Any, runs: list, summary: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "config.toml", dumps_toml(to_dict(cfg)))
    columns = list(runs[0].episodes)
    with _atomic_csv(out / "episodes.csv") as writer:
        writer.writerow(["seed", "episode", *columns])
        for r in runs:
            for ep in range(len(r.episodes[columns[0]])):
                writer.writerow([r.seed, ep + 1, *(_cell(r.episodes[c][ep]) for c in columns)])
    keys = list(runs[0].checkpoints[0])
    with _atomic_csv(out / "checkpoints.csv") as writer:
        writer.writerow(["seed", *keys])
        for r in runs:
            for row in r.checkpoints:
                writer.writerow([r.seed, *(_cell(row[k]) for k in keys)])
    write_json_atomic(out / "summary.json", summary)


def write_timing(out: Path, wall_clock_s: float, workers: int, engine: str | None = None) -> None:
    """``timing.json``: the run's seconds, kept out of summary.json, which repeats byte for byte
    whatever the machine's speed or the number of processes (``workers`` 0: every core).
    ``engine``: the one the seeds ran on, since the compiled one is far faster (and compiles on first use)."""
    timing: dict[str, Any] = {"wall_clock_s": wall_clock_s, "workers": workers}
    if engine is not None:
        timing["engine"] = engine
    write_json_atomic(out / "timing.json", timing)


def read_timing(folder: Path, summary: dict) -> dict:
    """``wall_clock_s`` (and rvq's ``workers``) of a run: a baseline's summary has it, rvq's timing.json.

    ``{}`` for an rvq folder written before rvq recorded its time.
    """
    if "wall_clock_s" in summary:
        return {"wall_clock_s": summary["wall_clock_s"]}
    path = folder / "timing.json"
    if not path.is_file():
        return {}
    try:
        timing = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    return timing if isinstance(timing, dict) else {}


def _cell(value: Any) -> Any:
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, float) and math.isnan(value):
        return ""
    return value.item() if isinstance(value, np.generic) else value


class _atomic_csv:
    """A csv.writer on a temporary file that replaces ``path`` only when the block succeeds."""

    def __init__(self, path: Path) -> None:
        self.path, self.tmp = path, path.with_name(path.name + ".tmp")

    def __enter__(self):
        self.fh = self.tmp.open("w", newline="")
        return csv.writer(self.fh)

    def __exit__(self, exc_type, exc, tb) -> None:
        self.fh.close()
        if exc_type is None:
            self.tmp.replace(self.path)
        else:
            self.tmp.unlink(missing_ok=True)
