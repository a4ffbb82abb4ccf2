"""The fuzz suite's signal cases off the process pool: a run on the compiled engine's threads (its seeds
are kernel calls that nothing can stop mid-way) sent SIGTERM, SIGHUP or Ctrl-C, once or twice, and
``rvq watch`` sent SIGTERM while its film is written aside.

A run so stopped ends with a non-zero status and no traceback, and leaves nothing where it ran:
no output folder, no hidden ``.X.tmp-PID`` sibling, no lock. Each case returns an outcome as
fuzz_folders' cases do (fuzz_paths has the pool's kill cases).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

from cli_judge import CLEAN, SILENT, TRACEBACK, cli
from fuzz_harness import NAV, proc, reap
from fuzz_paths import descendants

FAST_NAV = ["--episodes", "100000", "--seeds", "4", "--set", "env.max_episode_steps=150", "--set",
            "eval_every=50000", "--engine", "fast", "--workers", "2", "--no-progress"]
"""Four seeds on two threads of the compiled engine, each a kernel call of several seconds: a signal finds
two of them in their call and two waiting."""


def signalled(argv: list, folder: Path, ready, act, **popen) -> str:
    """Start ``rvq ARGV``, wait until ``ready(p)``, then ``act(p)``, which sends the signals (and returns False
    where the command already misbehaved). Clean if it then ends, non-zero and without a traceback, leaving
    ``folder`` empty."""
    p = proc(argv, start_new_session=True, **popen)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None and not ready(p):
            time.sleep(0.02)
        if p.poll() is not None or not ready(p):
            return SILENT  # it never reached what the case waits for, or ended on its own: nothing was tried
        if act(p) is False:
            return SILENT
        try:
            p.wait(timeout=120)
        except subprocess.TimeoutExpired:
            return SILENT  # it went on: the signal stopped nothing
    finally:
        err = reap(p)
    if "Traceback" in err:
        return TRACEBACK
    return CLEAN if not list(folder.iterdir()) and p.returncode != 0 else SILENT


def stopped_on_threads(*signals: signal.Signals):
    """``rvq train navigation`` on the compiled engine's threads, sent ``signals`` one after another
    once its run folder is staged: it ends, with nothing left in its folder."""
    def send(p):
        time.sleep(1.0)  # past the setup: the seeds are in their kernel calls
        for sig in signals:
            os.kill(p.pid, sig)
            time.sleep(0.3)  # the next one lands while the first one's cleanup waits for the kernels

    def case(ws, tmp):
        return signalled(["train", "navigation", *FAST_NAV, "--out", tmp / "X"], tmp,
                         lambda p: any(tmp.glob(".X.tmp-*")), send, cwd=tmp)
    return case


def stopped_while_filming(sig: signal.Signals):
    """``rvq watch`` of a long episode, sent ``sig`` while its film is written aside: no file is left beside it."""
    def case(ws, tmp):
        run = tmp / "run"
        assert cli(["train", "navigation", *NAV, "--episodes", "1", "--set", "env.max_episode_steps=600",
                    "--out", run]).code == 0
        films = tmp / "films"
        films.mkdir()
        return signalled(["watch", run, "--whole", "--gif", films / "w.gif"], films,
                         lambda p: any(films.glob(".tmp-*")), lambda p: os.kill(p.pid, sig))
    return case


POOL_NAV = ["--episodes", "400", "--seeds", "2", "--set", "env.max_episode_steps=150", "--set", "eval_every=50",
            "--engine", "reference", "--workers", "2", "--no-progress"]
"""Two seeds on two processes that train for minutes."""


def _ignore_hangups() -> None:
    signal.signal(signal.SIGHUP, signal.SIG_IGN)


def hangup_ignored_runs_on(ws, tmp):
    """``nohup rvq train ...``: a run started with SIGHUP ignored goes on when its terminal closes, and a
    SIGTERM then still stops it cleanly."""
    def send(p):
        os.kill(p.pid, signal.SIGHUP)
        time.sleep(2.0)
        if p.poll() is not None:
            return False  # the ignored hangup stopped the run
        p.send_signal(signal.SIGTERM)

    return signalled(["train", "navigation", *POOL_NAV, "--out", tmp / "X"], tmp,
                     lambda p: len(descendants(p.pid)) >= 3, send, cwd=tmp,  # two workers and the resource tracker
                     preexec_fn=_ignore_hangups)


SIGNAL_CASES = {
    "kill-term-navigation-threads": stopped_on_threads(signal.SIGTERM),
    "kill-hup-navigation-threads": stopped_on_threads(signal.SIGHUP),
    "kill-term-twice-navigation-threads": stopped_on_threads(signal.SIGTERM, signal.SIGTERM),
    "kill-int-then-term-navigation-threads": stopped_on_threads(signal.SIGINT, signal.SIGTERM),
    "kill-term-watch": stopped_while_filming(signal.SIGTERM),
    "kill-hup-ignored-navigation-pool": hangup_ignored_runs_on,
}
