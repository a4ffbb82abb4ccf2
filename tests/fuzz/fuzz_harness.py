"""The fuzz suite's machinery: the runs a case needs and the trained folders it shares.

A case is hostile or careless input, tried as a new user would. A refused command line is
judged by ``tests/cli_judge.py`` (the same judge as tests/cli); a case that needs more
(fuzz_folders.py) returns one of that judge's outcomes itself. ``tally.py`` runs every case
and counts the outcomes; ``test_fuzz.py`` requires the cases listed clean to stay clean.
"""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cli_judge import cli  # noqa: E402

from rvq.cli.main import build_parser  # noqa: E402

NAV = ["--episodes", "2", "--seeds", "1", "--set", "env.max_episode_steps=10", "--set", "eval_every=1",
       "--set", "eval_epsilon_episodes=1", "--engine", "reference", "--workers", "1", "--no-progress"]
"""The tiniest navigation run: one seed, two short episodes, the reference engine (no compile wait)."""
BAR = ["--trials", "1", "--seeds", "1", "--set", "env.max_cycles=10", "--set", "eval_every=1",
       "--set", "eval_epsilon_episodes=1", "--engine", "reference", "--workers", "1", "--no-progress"]

SRC = str(Path(__file__).resolve().parents[2] / "src")


def as_a_shell_starts_it() -> None:
    """A child's Ctrl-C, kill and hangup as a terminal gives them: not ignored, not blocked. An ignored
    signal is inherited across exec, and rvq then leaves it ignored (Python installs no KeyboardInterrupt
    for an ignored SIGINT, and a run under nohup is meant to outlive its terminal), so a test process
    started with one ignored (a non-interactive shell's background job, ``make test &``, or ``nohup make
    test``) would make every kill case's run deaf to it. No test leaves one so (tests/conftest.py's
    ``ctrl_c_left_as_found`` fails one that does); a case that wants one ignored says so in its preexec_fn."""
    signal.pthread_sigmask(signal.SIG_SETMASK, set())
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def proc(argv: list[str], **kwargs) -> subprocess.Popen:
    """``rvq ARGV`` as its own process (the concurrency and kill cases need real ones)."""
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    also = kwargs.pop("preexec_fn", None)

    def start() -> None:
        as_a_shell_starts_it()
        if also is not None:
            also()
    return subprocess.Popen([sys.executable, "-m", "rvq.cli.main", *map(str, argv)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=start, **kwargs)


def reap(p: subprocess.Popen) -> str:
    """Kill what is left of ``p``'s session (started with ``start_new_session``), wait for ``p``; its stderr.

    Before stderr is read: a surviving worker holds it open, and the read would wait for it.
    """
    with contextlib.suppress(ProcessLookupError):
        os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    return p.stderr.read()


@functools.cache
def has_flag(command: str, flag: str) -> bool:
    """Whether ``rvq COMMAND`` takes ``flag`` (the tally also runs on code from before it existed)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return any(flag in a.option_strings for a in sub._actions)


class Workspace:
    """Trained output folders made once and shared; cases copy one before changing it."""

    def __init__(self, base: Path) -> None:
        self.base = Path(base)
        self._made: dict[str, Path] = {}

    def folder(self, name: str) -> Path:
        if name not in self._made:
            out = self.base / name
            argv = {"nav_rvq": ["train", "navigation", "--agent", "rvq", *NAV],
                    "nav_q4": ["train", "navigation", "--agent", "q4", *NAV],
                    "bar_rvq": ["train", "bar", "--agent", "rvq", *BAR, "--seeds", "2"]}[name]
            r = cli([*argv, "--out", out])
            assert r.code == 0, (name, r.err, r.exc)
            self._made[name] = out
        return self._made[name]

    def copy(self, name: str, dest: Path) -> Path:
        shutil.copytree(self.folder(name), dest)
        return dest
