"""Where ``learn`` and the callbacks record their numbers: the terminal, a CSV file, TensorBoard.

``agent.set_logger(configure("logs", ["stdout", "csv"]))``, as SB3's ``configure``: ``record(key,
value)`` keeps a value, ``dump(step)`` writes what was kept to every output and forgets it.
TensorBoard needs the ``tensorboard`` extra, imported only when asked for.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from rvq.agents.inputs import folder_to_make, make_folder
from rvq.errors import ConfigError

FORMATS = ("stdout", "csv", "tensorboard")


class StdoutOutput:
    """A two-column table per dump, the keys sorted."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream

    def write(self, values: dict[str, Any], step: int) -> None:
        out = self.stream or sys.stdout
        cells = {k: f"{v:.4g}" if isinstance(v, float) else str(v) for k, v in sorted(values.items())}
        wide_key, wide_value = max(map(len, cells)), max(map(len, cells.values()))
        rule = "-" * (wide_key + wide_value + 7)
        out.write("\n".join([rule, *(f"| {k:<{wide_key}} | {v:>{wide_value}} |" for k, v in cells.items()), rule]) + "\n")
        out.flush()

    def close(self) -> None:
        """Nothing to release: the stream is the caller's."""


class CsvOutput:
    """``progress.csv``, one row per dump; a key that appears later widens the file (earlier rows blank)."""

    def __init__(self, path: Path) -> None:
        self.path, self.rows, self.columns = path, [], []

    def write(self, values: dict[str, Any], step: int) -> None:
        self.rows.append(dict(values))
        new = [k for k in values if k not in self.columns]
        self.columns += new
        mode = "w" if new or len(self.rows) == 1 else "a"
        with self.path.open(mode, newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns, restval="")
            if mode == "w":
                writer.writeheader()
                writer.writerows(self.rows)
            else:
                writer.writerow(values)

    def close(self) -> None:
        """Every row is on disk when written."""


class TensorBoardOutput:
    """Scalars at ``step`` in an event file under the folder, written with the tensorboard package alone."""

    def __init__(self, folder: Path) -> None:
        try:
            from tensorboard.compat.proto.event_pb2 import Event
            from tensorboard.compat.proto.summary_pb2 import Summary
            from tensorboard.summary.writer.event_file_writer import EventFileWriter
        except ImportError:
            raise ConfigError("the tensorboard output needs the tensorboard extra (pip install -e '.[tensorboard]'): "
                              "install it, or configure the logger with stdout and csv only") from None
        self.event, self.summary, self.writer = Event, Summary, EventFileWriter(str(folder))

    def write(self, values: dict[str, Any], step: int) -> None:
        scalars = [self.summary.Value(tag=k, simple_value=float(v)) for k, v in values.items()
                   if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)]
        self.writer.add_event(self.event(wall_time=time.time(), step=step, summary=self.summary(value=scalars)))
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


class Logger:
    """Values recorded by key, written together at each ``dump``."""

    def __init__(self, folder: str | Path | None, outputs: list) -> None:
        self.folder = None if folder is None else Path(folder)
        self.outputs = outputs
        self.values: dict[str, Any] = {}

    def record(self, key: str, value: Any) -> None:
        self.values[key] = value

    def dump(self, step: int = 0) -> None:
        if self.values:
            for output in self.outputs:
                output.write(self.values, step)
        self.values = {}

    def close(self) -> None:
        for output in self.outputs:
            output.close()


def configure(folder: str | Path | None = None, format_strings: list[str] | tuple[str, ...] | None = None,
              *, stream: TextIO | None = None) -> Logger:
    """A logger writing to ``format_strings`` (``stdout``, ``csv``, ``tensorboard``; default stdout, and csv
    with a folder), the files in ``folder`` (created)."""
    formats = tuple(format_strings) if format_strings is not None else (("stdout", "csv") if folder else ("stdout",))
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise ConfigError(f"unknown logger output '{unknown[0]}': use any of {', '.join(FORMATS)}")
    if folder is None and set(formats) - {"stdout"}:
        raise ConfigError(f"the {' and '.join(f for f in formats if f != 'stdout')} output writes files: "
                          "give configure a folder")
    path = None if folder is None else folder_to_make(folder, "the logger's folder")
    if path is not None:
        make_folder(path)
    outputs: list = []
    for name in formats:
        if name == "stdout":
            outputs.append(StdoutOutput(stream))
        elif name == "csv":
            outputs.append(CsvOutput(path / "progress.csv"))
        else:
            outputs.append(TensorBoardOutput(path))
    return Logger(path, outputs)
