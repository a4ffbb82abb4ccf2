"""The output folder of a training run (``rvq train navigation|bar|gym:ENV``, and ``rvq baseline``'s).

Layout of an output folder:
- ``config.toml``: the resolved configuration (re-run it with ``--config``).
- ``episodes.csv``: one row per (seed, training episode).
- ``checkpoints.csv``: one row per (seed, evaluation checkpoint).
- ``summary.json``: per checkpoint, medians and IQRs over seeds; success rates; first success
  (rvq.report.summary.summarise makes it).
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

from rvq.config import dumps_toml, to_dict
from rvq.errors import CheckpointError
from rvq.files import write_json_atomic, write_text_atomic


def write_outputs(out: Path, cfg: Any, runs: list, summary: dict) -> None:
    """``config.toml`` (``cfg``, a config dataclass), ``episodes.csv`` and ``checkpoints.csv`` (``runs``,
    rvq.runs.episodes.SeedRun), and ``summary.json``."""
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
        timing = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except (UnicodeDecodeError, RecursionError):
        raise CheckpointError(f"{path}: not rvq's timing.json (not UTF-8 JSON of a plain table)") from None
    if not isinstance(timing, dict):
        return {}
    seconds = timing.get("wall_clock_s")
    if seconds is not None and (isinstance(seconds, bool) or not isinstance(seconds, (int, float))):
        raise CheckpointError(f"{path}: wall_clock_s must be a number of seconds, got {seconds!r}")
    return timing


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
