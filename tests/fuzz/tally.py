"""Run every fuzz case and count the outcomes: ``python tests/fuzz/tally.py [-v]``.

Outcomes are tests/cli_judge.py's: clean, traceback, unclear (refused, but not in exactly one
``rvq: error:`` line naming the input, exit 2 and an empty stdout), silent (accepted) and
leftover (refused, but files written). Counted per case module, per group of cases (the
id's first word: the subcommand or the thing tried) and in total; ``-v`` lists each case
that is not clean, and why.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cli_judge import OUTCOMES, TRACEBACK, Verdict, refuse  # noqa: E402
from fuzz_bounds import BOUNDS_CLI_CASES, BOUNDS_FUNCTION_CASES  # noqa: E402
from fuzz_cases import CLI_CASES  # noqa: E402
from fuzz_folders import FUNCTION_CASES  # noqa: E402
from fuzz_harness import Workspace  # noqa: E402
from fuzz_paths import PATH_CASES, PATH_FUNCTION_CASES  # noqa: E402
from fuzz_signals import SIGNAL_CASES  # noqa: E402


def all_cases():
    """``(module, id, fn(ws, tmp) -> Verdict)`` for every case."""
    for module, cases in (("fuzz_cases", CLI_CASES), ("fuzz_paths", PATH_CASES)):
        for name, argv, needle in cases:
            yield module, name, lambda ws, tmp, argv=argv, needle=needle: refuse(argv(ws, tmp), tmp, needle)
    for module, cases in (("fuzz_folders", FUNCTION_CASES), ("fuzz_paths", PATH_FUNCTION_CASES),
                          ("fuzz_signals", SIGNAL_CASES)):
        for name, fn in cases.items():
            yield module, name, lambda ws, tmp, fn=fn: Verdict(fn(ws, tmp))
    for name, argv, needle in BOUNDS_CLI_CASES:
        yield "fuzz_bounds", name, lambda ws, tmp, argv=argv, needle=needle: refuse(argv(ws, tmp), tmp, needle)
    for name, fn in BOUNDS_FUNCTION_CASES.items():
        yield "fuzz_bounds", name, lambda ws, tmp, fn=fn: Verdict(fn(ws, tmp))


def row(label: str, counts: Counter) -> str:
    cells = "  ".join(f"{counts[o]:>9d}" for o in OUTCOMES)
    return f"{label:24s} {sum(counts.values()):>5d}  {cells}"


def main() -> int:
    verbose = "-v" in sys.argv
    base = Path(tempfile.mkdtemp(prefix="rvq-fuzz-"))
    ws = Workspace(base / "ws")
    by_module: dict[str, Counter] = defaultdict(Counter)
    by_group: dict[str, Counter] = defaultdict(Counter)
    started = time.monotonic()
    for i, (module, name, fn) in enumerate(all_cases()):
        tmp = base / f"case{i}"
        tmp.mkdir()
        try:
            verdict = fn(ws, tmp)
        except Exception as exc:  # noqa: BLE001 - a case that crashes its own harness is a traceback
            verdict = Verdict(TRACEBACK, f"{type(exc).__name__}: {exc}")
        by_module[module][verdict.outcome] += 1
        by_group[name.split("-")[0]][verdict.outcome] += 1
        if verbose and verdict.outcome != "clean":
            print(f"{verdict.outcome:9s} {name}: {verdict.why}", flush=True)
    header = f"{'':24s} {'tried':>5s}  " + "  ".join(f"{o:>9s}" for o in OUTCOMES)
    print(header)
    for group, counts in by_group.items():
        print(row(f"  {group}", counts))
    for module, counts in by_module.items():
        print(row(module, counts))
    print(row("total", sum(by_module.values(), Counter())))
    print(f"({time.monotonic() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
