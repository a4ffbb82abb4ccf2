"""Environment steps to greedy success, the one yardstick that compares rvq with the deep baselines.

rvq evaluates every ``eval_every`` training *episodes*, the baselines every ``eval_every``
environment *steps*; counting training environment steps at each checkpoint puts both on one
axis. Evaluation episodes are never counted. Two definitions, both reported:

- per seed: the training steps before the first checkpoint whose deterministic (greedy)
  episode reached the goal; the run's figure is the median over seeds, a seed that never
  succeeded counting as infinitely late (``None`` when that is the median);
- per run (``env_steps_to_greedy_success_095``): the first checkpoint at which at least 95%
  of the seeds' greedy episodes succeed, and the training steps there (the median over
  seeds, since rvq's seeds have taken different numbers of steps by the same episode).

Both take the *first* such checkpoint, and a later checkpoint may fail again: greedy
success is one episode per seed and flips. ``env_steps_to_greedy_success_095_held`` is the
stricter reading, the first checkpoint from which the 95% holds at every later checkpoint.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from rvq.errors import CheckpointError

SUCCESS_FRACTION = 0.95


def greedy_success_env_steps(rows_by_seed: Mapping[int, Sequence[tuple[float, bool]]],
                             fraction: float = SUCCESS_FRACTION) -> dict:
    """The three figures from each seed's checkpoints, given as ``(env_steps, greedy_success)`` in order.

    Every seed must have the same number of checkpoints (they are the same checkpoints).
    """
    seeds = sorted(rows_by_seed)
    counts = {len(rows_by_seed[s]) for s in seeds}
    if len(counts) != 1:
        raise CheckpointError(f"seeds have different numbers of checkpoints: {sorted(counts)}")
    per_seed = []
    for s in seeds:
        hit = next((steps for steps, ok in rows_by_seed[s] if ok), None)
        per_seed.append(None if hit is None else float(hit))
    columns = [[rows_by_seed[s][i] for s in seeds] for i in range(counts.pop())]
    reached = [np.mean([ok for _, ok in column]) >= fraction for column in columns]
    steps_at = [float(np.median([steps for steps, _ in column])) for column in columns]
    first = next((i for i, ok in enumerate(reached) if ok), None)
    held = next((i for i in range(len(reached)) if all(reached[i:])), None)
    late = sorted(math.inf if v is None else v for v in per_seed)
    median = float(np.median(late))
    return {
        "env_steps_to_greedy_success_095": None if first is None else steps_at[first],
        "env_steps_to_greedy_success_095_held": None if held is None else steps_at[held],
        "env_steps_to_first_greedy_success": {"median": None if math.isinf(median) else median,
                                              "per_seed": per_seed},
    }


def from_output_folder(folder: Path, fraction: float = SUCCESS_FRACTION) -> dict:
    """The same figures from the output folder of ``rvq train`` or ``rvq baseline``.

    A baseline's ``checkpoints.csv`` has an ``env_steps`` column; for rvq's own runs the
    steps at a checkpoint are the cumulative ``steps`` of ``episodes.csv`` up to its episode.
    The bar's ``--pretrain-master`` episodes are logged nowhere, so they are not in rvq's count.
    """
    return greedy_success_env_steps(checkpoint_rows(folder), fraction)


def checkpoint_rows(folder: Path) -> dict[int, list[tuple[float, bool]]]:
    """Each seed's checkpoints as ``(training env steps so far, greedy success)``, in order."""
    try:
        return _checkpoint_rows(folder)
    except (KeyError, ValueError, TypeError) as exc:
        # a column missing or a cell that is not a number: the files were edited or mixed
        detail = f"no column {exc}" if isinstance(exc, KeyError) else str(exc)
        raise CheckpointError(f"{folder}: checkpoints.csv or episodes.csv is not rvq's ({detail})") from None


def _checkpoint_rows(folder: Path) -> dict[int, list[tuple[float, bool]]]:
    checkpoints = _read_csv(folder / "checkpoints.csv")
    cumulative = None if "env_steps" in checkpoints[0] else _cumulative_steps(_read_csv(folder / "episodes.csv"))
    rows: dict[int, list[tuple[float, bool]]] = {}
    for row in checkpoints:
        seed = int(row["seed"])
        if cumulative is None:
            steps = float(row["env_steps"])
        else:
            episode = int(row["episode"])
            if episode > len(cumulative.get(seed, [])):
                raise CheckpointError(f"{folder}: checkpoint at episode {episode} of seed {seed} is past episodes.csv")
            steps = float(cumulative[seed][episode - 1])
        rows.setdefault(seed, []).append((steps, float(row["greedy_success"]) == 1.0))
    return rows


def checkpoint_env_steps(folder: Path) -> list[float]:
    """The training env steps at each checkpoint, the median over seeds (the x of a chart on env steps)."""
    rows = checkpoint_rows(folder)
    counts = {len(r) for r in rows.values()}
    if len(counts) != 1:
        raise CheckpointError(f"{folder}: seeds have different numbers of checkpoints: {sorted(counts)}")
    return [float(np.median([rows[s][i][0] for s in rows])) for i in range(counts.pop())]


def _cumulative_steps(episodes: list[dict]) -> dict[int, np.ndarray]:
    per_seed: dict[int, list[int]] = {}
    for row in episodes:
        per_seed.setdefault(int(row["seed"]), []).append(int(row["steps"]))
    return {seed: np.cumsum(steps) for seed, steps in per_seed.items()}


def _read_csv(path: Path) -> list[dict]:
    if not path.is_file():
        raise CheckpointError(f"{path.parent} holds no {path.name}: is it the output folder of 'rvq train' or 'rvq baseline'?")
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise CheckpointError(f"{path}: not a CSV file of rvq's ({exc})") from None
    if not rows:
        raise CheckpointError(f"{path} is empty")
    return rows
