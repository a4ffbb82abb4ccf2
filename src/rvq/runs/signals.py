"""How a run stops on a signal: SIGTERM and SIGHUP as Ctrl-C, and a cleanup no second signal cuts short.

A run that holds something to undo (worker processes, a run folder written aside) takes
``kill PID`` and a closed terminal as an interrupt while it holds it (:func:`terminations_interrupt`),
so its cleanup runs instead of the process ending on the spot. The cleanup itself (stopping
threads that cannot be stopped mid-call, removing the folder) runs with the three signals
noted rather than acted on (:func:`signals_held`): a second Ctrl-C or ``kill`` in the middle
of it would leave half of what it removes.

Signal handlers belong to the main thread: off it, both blocks run as they are.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

TERMINATIONS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
"""The signals that end a run the way Ctrl-C does: ``kill PID`` and a closed terminal."""

STOPS = (signal.SIGINT, *TERMINATIONS)
"""Every signal a user stops a run with, short of SIGKILL."""


def _swapped(signals: tuple[int, ...], handler) -> dict[int, object]:
    """Install ``handler`` for each of ``signals`` that Python handles and nobody ignores; the old handlers."""
    saved = {}
    for sig in signals:
        old = signal.getsignal(sig)
        # None: a handler Python did not install, which it could not put back; SIG_IGN: the caller's choice
        if old is not None and old != signal.SIG_IGN:
            saved[sig] = signal.signal(sig, handler)
    return saved


def _restore(saved: dict[int, object]) -> None:
    for sig, handler in saved.items():
        signal.signal(sig, handler)


@contextlib.contextmanager
def terminations_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP raise KeyboardInterrupt while the block runs, so the cleanup around it runs.

    Their default ends the process at once, with its workers left running and its files half written.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    saved = _swapped(TERMINATIONS, interrupt)
    try:
        yield
    finally:
        _restore(saved)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP noted, not acted on, while the block runs; the first one noted is raised
    as KeyboardInterrupt once the block has run to its end (a block that raises keeps its own exception)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    heard: list[int] = []
    saved = _swapped(STOPS, lambda signum, frame: heard.append(signum))
    try:
        yield
    finally:
        _restore(saved)
    if heard:
        raise KeyboardInterrupt
