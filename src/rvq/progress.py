"""A one-line progress bar on stderr, so rvq needs no progress-bar dependency."""

from __future__ import annotations

import sys
import time
from typing import TextIO

_WIDTH = 24
_REDRAW_SECONDS = 0.1


def _clock(seconds: float) -> str:
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


def _rate(per_second: float) -> str:
    """Three significant digits or so, without a run of zeros: 1234, 56.7, 0.891."""
    if per_second >= 100:
        return f"{per_second:.0f}"
    return f"{per_second:.1f}" if per_second >= 10 else f"{per_second:.3g}"


class ProgressBar:
    """Redraws itself in place on a terminal; elsewhere (logs, CI) prints a line per 10%.

    The line shows the rate (``unit`` per second) over the whole run so far, so where work
    arrives in lumps (a compiled seed's episodes at once) it is still the run's pace; on a
    terminal :meth:`tick` moves the clock while nothing is counted.
    """

    def __init__(self, total: int, *, enabled: bool = True, stream: TextIO | None = None, label: str = "sweep",
                 unit: str = "") -> None:
        self.label = label
        self.unit = unit
        self.total = total
        self.done = 0
        self.failed = 0
        self.stream = stream or sys.stderr
        self.enabled = enabled and total > 0
        self.interactive = bool(getattr(self.stream, "isatty", lambda: False)())
        self.started = time.monotonic()
        self._last_draw = 0.0
        self._last_tenth = 0
        if self.enabled and self.interactive:
            self._draw()

    def advance(self, n: int = 1, *, failed: bool = False) -> None:
        if n <= 0:
            return
        self.done = min(self.done + n, self.total)
        self.failed += failed
        if not self.enabled:
            return
        if self.interactive:
            now = time.monotonic()
            if now - self._last_draw >= _REDRAW_SECONDS or self.done == self.total:
                self._draw()
        elif (tenth := 10 * self.done // self.total) > self._last_tenth:
            self._last_tenth = tenth
            self.stream.write(self._line() + "\n")
            self.stream.flush()

    def tick(self) -> None:
        """Redraw the clock on a terminal, where nothing has been counted for a while."""
        if self.enabled and self.interactive and time.monotonic() - self._last_draw >= 1.0:
            self._draw()

    def _line(self) -> str:
        filled = _WIDTH * self.done // self.total
        bar = "#" * filled + "." * (_WIDTH - filled)
        elapsed = time.monotonic() - self.started
        parts = [f"{self.label} [{bar}] {self.done}/{self.total}" + (f" {self.unit}" if self.unit else "")]
        if self.failed:
            parts.append(f"{self.failed} failed")
        if self.done:
            remaining = elapsed / self.done * (self.total - self.done)
            rate = f"{_rate(self.done / elapsed)} {self.unit or 'done'}/s" if elapsed > 0 else ""
            parts.append(f"{rate}, {_clock(elapsed)} elapsed, {_clock(remaining)} left".lstrip(", "))
        else:
            parts.append(f"{_clock(elapsed)} elapsed")
        return "  ".join(parts)

    def _draw(self) -> None:
        self._last_draw = time.monotonic()
        line = self._line()
        # Padding wipes what a longer previous line left behind, without terminal escapes.
        self.stream.write("\r" + line.ljust(getattr(self, "_drawn", 0)))
        self._drawn = len(line)
        self.stream.flush()

    def close(self, message: str | None = None) -> None:
        if self.enabled and self.interactive:
            self.stream.write("\n")
        if message:
            self.stream.write(message + "\n")
        self.stream.flush()
