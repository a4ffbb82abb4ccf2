"""What a run tells while it trains: episodes done (the progress bar) and each checkpoint's metrics.

The per-seed loops call :func:`episode_done` after every training episode (or trial) and
:func:`checkpoint_done` after every evaluation. Both do nothing unless a sink is installed in
their process: :func:`sink_to` in the main process (seeds one after another), or
:func:`install` as a worker process's initializer, with a queue the main process drains
(rvq.runs.pool). The main process's :class:`RunMonitor` turns those events into a progress
bar that counts episodes across seeds and into metric streams: a CSV row per evaluation as it
happens (:class:`CsvStream`) and TensorBoard scalars (:class:`TensorBoardStream`, the
``tensorboard`` extra, imported only when asked for).

The compiled engine runs a seed's whole training as one kernel call (rvq.compiled), which reports
nothing until it returns: there the bar advances by a seed's episodes, and its checkpoint rows
are streamed, when the seed finishes. :meth:`RunMonitor.seed_done` is that path, and it also
completes whatever a reference seed's events had not yet told.
"""

from __future__ import annotations

import contextlib
import csv
import math
import queue as queue_module
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from rvq.errors import ConfigError
from rvq.progress import ProgressBar
from rvq.runs.folders import live_folder

Event = tuple  # ("episodes", seed, n) | ("checkpoint", seed, row)

_sink: Callable[[Event], None] | None = None


def episode_done(seed: int, n: int = 1) -> None:
    """``n`` more training episodes (or trials) of ``seed`` are done."""
    if _sink is not None:
        _sink(("episodes", seed, n))


def checkpoint_done(seed: int, row: dict) -> None:
    """``seed`` was evaluated: ``row`` is its checkpoint (``episode`` and the metrics), as the SeedRun keeps it."""
    if _sink is not None:
        _sink(("checkpoint", seed, row))


def install(events: Any) -> None:
    """A worker process's initializer: its events go to the multiprocessing queue ``events``."""
    global _sink
    _sink = events.put


@contextlib.contextmanager
def sink_to(sink: Callable[[Event], None] | None) -> Iterator[None]:
    """This process's events go to ``sink`` while the block runs (None: nowhere)."""
    global _sink
    saved, _sink = _sink, sink
    try:
        yield
    finally:
        _sink = saved


def drain(events: Any, sink: Callable[[Event], None]) -> None:
    """Hand every event waiting in the queue ``events`` to ``sink``, without blocking."""
    while True:
        try:
            sink(events.get_nowait())
        except queue_module.Empty:
            return


class RunMonitor:
    """The main process's view of a run: ``units`` episodes per seed over ``seeds``, and its streams.

    ``live``: whether the seeds' events are worth collecting (a bar to draw or a stream to write);
    ``listens=False`` counts finished seeds only (``units`` = 1), for callers whose seeds' events
    mean something else (the transfer's seeds each train three teams).
    """

    def __init__(self, seeds: Sequence[int], units: int, *, label: str, unit: str = "episodes",
                 progress: bool = True, streams: Sequence[Any] = (), listens: bool = True) -> None:
        self.units = max(int(units), 1)
        self._bar_args = (len(seeds) * self.units, progress, label, unit)
        self._bar: ProgressBar | None = None
        self.progress = progress and len(seeds) > 0
        self.streams = list(streams)
        self.live = listens and (self.progress or bool(self.streams))
        self._counted = {seed: 0 for seed in seeds}
        self._streamed = {seed: 0 for seed in seeds}
        self._finished: set[int] = set()

    @property
    def bar(self) -> ProgressBar:
        """The bar, drawn from the first use on (after any compiling, so its clock is the run's)."""
        if self._bar is None:
            total, enabled, label, unit = self._bar_args
            self._bar = ProgressBar(total, enabled=enabled, label=label, unit=unit)
        return self._bar

    def start(self) -> None:
        """Draw the bar at 0 now."""
        self._bar = self.bar

    def handle(self, event: Event) -> None:
        kind, seed, payload = event
        if seed in self._finished:  # the seed's result told everything already
            return
        if kind == "episodes":
            step = min(int(payload), self.units - self._counted[seed])
            self._counted[seed] += step
            self.bar.advance(step)
        elif kind == "checkpoint":
            self._stream(seed, payload)

    def tick(self) -> None:
        """Nothing new yet: let the bar's clock move (a compiled seed tells nothing until it ends)."""
        if self._bar is not None:
            self._bar.tick()

    def seed_done(self, seed: int, result: Any = None) -> None:
        """``seed`` finished with ``result``: count the rest of its episodes, stream its unstreamed checkpoints."""
        if seed in self._finished:
            return
        checkpoints = getattr(result, "checkpoints", None) or []
        # a queue delivers one process's events in order: what was streamed is a prefix of the result's
        for row in checkpoints[self._streamed[seed]:]:
            self._stream(seed, row)
        self._finished.add(seed)
        self.bar.advance(self.units - self._counted[seed])
        self._counted[seed] = self.units

    def _stream(self, seed: int, row: dict) -> None:
        self._streamed[seed] += 1
        for stream in self.streams:
            stream.write(seed, row)

    def close(self) -> None:
        self.bar.close()
        for stream in self.streams:
            stream.close()


class CsvStream:
    """``seed,episode,<metrics>`` rows, one per evaluation, flushed as each arrives (seeds interleave).

    The columns are the first row's; ``checkpoints.csv`` (written at the end) is the ordered table.
    """

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._fh = path.open("w", newline="")
        self._writer: csv.DictWriter | None = None

    def write(self, seed: int, row: dict) -> None:
        record = {"seed": seed, **row}
        if self._writer is None:
            self._writer = csv.DictWriter(self._fh, fieldnames=list(record), extrasaction="ignore", restval="")
            self._writer.writeheader()
        self._writer.writerow({k: _cell(v) for k, v in record.items()})
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def _cell(value: Any) -> Any:
    return "" if isinstance(value, float) and math.isnan(value) else value


TENSORBOARD_MISSING = ("TensorBoard scalars need the tensorboard extra: pip install -e '.[tensorboard]' "
                       "from a checkout of rvq")


def tensorboard_available() -> bool:
    try:
        import tensorboard.summary.writer.event_file_writer  # noqa: F401
    except ImportError:
        return False
    return True


class TensorBoardStream:
    """Each checkpoint's metrics as TensorBoard scalars at step = episode, one TensorBoard run per seed.

    Written with the ``tensorboard`` package's own event writer (no torch, no TensorFlow);
    a metric that is NaN at a checkpoint (no successful episode to measure) is left out.
    """

    def __init__(self, folder: Path) -> None:
        try:
            from tensorboard.compat.proto.event_pb2 import Event as TbEvent
            from tensorboard.compat.proto.summary_pb2 import Summary
            from tensorboard.summary.writer.event_file_writer import EventFileWriter
        except ImportError:
            raise ConfigError(TENSORBOARD_MISSING) from None
        self.folder = folder
        self._event, self._summary, self._writer_class = TbEvent, Summary, EventFileWriter
        self._writers: dict[int, Any] = {}

    def write(self, seed: int, row: dict) -> None:
        writer = self._writers.get(seed)
        if writer is None:
            writer = self._writers[seed] = self._writer_class(str(self.folder / f"seed_{seed:03d}"))
        values = [self._summary.Value(tag=key, simple_value=float(value)) for key, value in row.items()
                  if key != "episode" and isinstance(value, (int, float)) and math.isfinite(value)]
        writer.add_event(self._event(wall_time=time.time(), step=int(row["episode"]),
                                     summary=self._summary(value=values)))
        writer.flush()

    def close(self) -> None:
        for writer in self._writers.values():
            writer.close()


def metric_streams(folder: Path | None, *, tensorboard: bool | None = None,
                   note: Callable[[str], None] | None = None) -> list:
    """The streams of a run writing to ``folder``: ``checkpoints_live.csv`` and, where it is installed
    (``tensorboard=None``) or insisted on (``True``), TensorBoard events under ``tensorboard/``.
    ``note`` is told where they go."""
    if folder is None:
        return []
    streams: list = [CsvStream(folder / "checkpoints_live.csv")]
    where = f"streaming each evaluation to {folder / 'checkpoints_live.csv'}"
    if tensorboard or (tensorboard is None and tensorboard_available()):
        streams.append(TensorBoardStream(folder / "tensorboard"))
        where += f" and TensorBoard scalars to {folder / 'tensorboard'}"
    elif tensorboard is None:
        where += f"; {TENSORBOARD_MISSING}"
    if note is not None:
        note(where)
    return streams


def live_streams(stage: Path | None, note: Callable[[str], None] | None = None) -> list:
    """``--stream-metrics``: the streams of the run being written into ``stage`` (an OutputFolder's), in
    ``NAME.live`` beside its folder, which outlives the run as a link to it (rvq.runs.folders)."""
    live = live_folder(stage)
    told = (lambda text: note(f"{text} (the path stays: once the run is complete, {live.name} links to its "
                              "folder)")) if note is not None and live is not None else note
    return metric_streams(live, note=told)
