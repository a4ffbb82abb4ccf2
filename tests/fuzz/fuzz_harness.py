"""The fuzz suite's machinery: running a case, judging its outcome, the trained folders it needs.

A case is hostile or careless input, tried as a new user would. Its outcome is one of
``clean`` (a one-line ``rvq: error:`` and exit 2, or the documented safe behaviour),
``traceback`` (an exception escaped, or Python's traceback on stderr) or ``silent`` (the
input was accepted and gave a wrong, mixed or degenerate result). ``tally.py`` runs every
case and counts them; ``test_fuzz.py`` requires each to be clean.
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import shutil
import subprocess
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

from rvq.cli.main import build_parser, main

CLEAN, TRACEBACK, SILENT = "clean", "traceback", "silent"

NAV = ["--episodes", "2", "--seeds", "1", "--set", "env.max_episode_steps=10", "--set", "eval_every=1",
       "--set", "eval_epsilon_episodes=1", "--engine", "reference", "--workers", "1", "--no-progress"]
"""The tiniest navigation run: one seed, two short episodes, the reference engine (no compile wait)."""
BAR = ["--trials", "1", "--seeds", "1", "--set", "env.max_cycles=10", "--set", "eval_every=1",
       "--set", "eval_epsilon_episodes=1", "--engine", "reference", "--workers", "1", "--no-progress"]

SRC = str(Path(__file__).resolve().parents[2] / "src")


@dataclass
class Result:
    code: int | None
    out: str
    err: str
    exc: str | None = None


def cli(argv: list[str], cwd: Path | None = None) -> Result:
    """``rvq ARGV`` in this process, its output captured and any escaping exception kept as text."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in argv])
            except SystemExit as exc:  # argparse's own usage errors: exit 2, no traceback
                code = exc.code if isinstance(exc.code, int) else 2
            except BaseException:  # noqa: BLE001 - the point is to see what escapes
                return Result(None, out.getvalue(), err.getvalue(), traceback.format_exc())
    finally:
        os.chdir(old)
    return Result(code, out.getvalue(), err.getvalue())


def judge_refusal(r: Result, names: str | None = None) -> str:
    """The outcome of a case that rvq must refuse: clean only for exit 2 with a one-line error."""
    if r.exc is not None or "Traceback (most recent call last)" in r.err:
        return TRACEBACK
    if r.code == 2:
        lines = [line for line in r.err.strip().splitlines() if line.strip()]
        if lines and (lines[-1].startswith("rvq: error:") or lines[-1].startswith("rvq ")):
            if names is None or names.lower() in r.err.lower():
                return CLEAN
        return SILENT
    return SILENT


def proc(argv: list[str], **kwargs) -> subprocess.Popen:
    """``rvq ARGV`` as its own process (the concurrency and kill cases need real ones)."""
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen([sys.executable, "-m", "rvq.cli.main", *map(str, argv)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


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
