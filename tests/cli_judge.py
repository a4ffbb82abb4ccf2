"""The one judge of a command line rvq must refuse, shared by tests/cli and tests/fuzz.

A refusal is clean only if all of these hold:

- stderr is exactly one line, it begins ``rvq: error:`` and names the case's needle;
- stdout is empty (a refused command has no result to print);
- nothing new appeared: no ``--out`` path, no file or folder in the case's working folder;
- the exit code is exactly 2, as the process would see it (``SystemExit(None)`` is 0, a
  non-integer code is 1), never rounded to 2.

Otherwise the outcome says what went wrong first: ``traceback`` (an exception escaped),
``silent`` (exit 0: the input was accepted), ``leftover`` (refused, but files were written),
``unclear`` (refused, but not with exactly one ``rvq: error:`` line naming the needle, on
an empty stdout, with exit code 2).
"""

from __future__ import annotations

import contextlib
import io
import os
import traceback
from dataclasses import dataclass
from pathlib import Path

from rvq.cli.main import main

CLEAN, TRACEBACK, SILENT, LEFTOVER, UNCLEAR = "clean", "traceback", "silent", "leftover", "unclear"
OUTCOMES = (CLEAN, TRACEBACK, UNCLEAR, SILENT, LEFTOVER)


@dataclass
class Result:
    code: int | None
    out: str
    err: str
    exc: str | None = None


@dataclass
class Verdict:
    outcome: str
    why: str = ""
    result: Result | None = None

    def __str__(self) -> str:
        return f"{self.outcome}: {self.why}" if self.why else self.outcome


def exit_code(code: object) -> int:
    """The status a process ends with on ``SystemExit(code)``, as the interpreter maps it."""
    if code is None:
        return 0
    return code if isinstance(code, int) else 1


def cli(argv: list, cwd: Path | None = None) -> Result:
    """``rvq ARGV`` in this process, in ``cwd``, its output captured and any escaping exception kept as text."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in argv])
            except SystemExit as exc:  # argparse's usage errors and --help end this way
                code = exit_code(exc.code)
            except BaseException:  # noqa: BLE001 - the point is to see what escapes
                return Result(None, out.getvalue(), err.getvalue(), traceback.format_exc())
    finally:
        os.chdir(old)
    return Result(code, out.getvalue(), err.getvalue())


def snapshot(folder: Path) -> set[str]:
    """Every path under ``folder``, relative to it."""
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")}


def out_paths(argv: list, cwd: Path) -> list[Path]:
    """The ``--out`` values of ``argv`` (an empty one is ``cwd``, which the snapshot covers)."""
    argv = [str(a) for a in argv]
    values = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
    values += [a.removeprefix("--out=") for a in argv if a.startswith("--out=")]
    return [cwd / v for v in values if v.strip()]


def judge(r: Result, needle: str | None = None, new_paths: list[str] = ()) -> Verdict:
    """The outcome of a case rvq must refuse; ``new_paths`` are those it left behind."""
    if r.exc is not None or "Traceback (most recent call last)" in r.err:
        return Verdict(TRACEBACK, (r.exc or r.err).strip().splitlines()[-1])
    if r.code == 0:
        return Verdict(SILENT, "exit 0")
    if new_paths:
        return Verdict(LEFTOVER, "created " + ", ".join(sorted(new_paths)[:3]))
    lines = r.err.splitlines()
    if r.code != 2:
        return Verdict(UNCLEAR, f"exit {r.code}")
    if len(lines) != 1:
        return Verdict(UNCLEAR, f"{len(lines)} stderr lines: {r.err.strip()[:200]!r}")
    if not lines[0].startswith("rvq: error: "):
        return Verdict(UNCLEAR, f"not an rvq: error: line: {lines[0][:200]!r}")
    if needle is not None and needle not in lines[0]:
        return Verdict(UNCLEAR, f"{needle!r} not in {lines[0][:200]!r}")
    if r.out:
        return Verdict(UNCLEAR, f"stdout not empty: {r.out.strip()[:200]!r}")
    return Verdict(CLEAN)


def refuse(argv: list, cwd: Path, needle: str | None = None) -> Verdict:
    """Run ``rvq ARGV`` in ``cwd`` (made beforehand, holding the case's inputs) and judge its refusal."""
    cwd = Path(cwd)
    # lexists: False, not an OSError, for a name too long; True for a link that leads nowhere
    outs = [p for p in out_paths(argv, cwd) if not os.path.lexists(p)]
    before = snapshot(cwd)
    r = cli(argv, cwd=cwd)
    new = sorted(snapshot(cwd) - before) + [str(p) for p in outs if os.path.lexists(p) and not p.is_relative_to(cwd)]
    verdict = judge(r, needle, new)
    verdict.result = r
    return verdict
