"""Run every fuzz case and count the outcomes: ``python tests/fuzz/tally.py [-v]``.

The numbers issue 14 asks for (tried / clean / traceback / silent); ``-v`` lists each case.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fuzz_cases import CLI_CASES  # noqa: E402
from fuzz_folders import FUNCTION_CASES  # noqa: E402
from fuzz_harness import TRACEBACK, Workspace, cli, judge_refusal  # noqa: E402


def all_cases():
    for name, argv, needle in CLI_CASES:
        yield name, lambda ws, tmp, argv=argv, needle=needle: judge_refusal(cli(argv(ws, tmp), cwd=tmp), needle)
    yield from FUNCTION_CASES.items()


def main() -> int:
    verbose = "-v" in sys.argv
    base = Path(tempfile.mkdtemp(prefix="rvq-fuzz-"))
    ws = Workspace(base / "ws")
    counts: Counter = Counter()
    started = time.monotonic()
    for i, (name, fn) in enumerate(all_cases()):
        tmp = base / f"case{i}"
        tmp.mkdir()
        try:
            outcome = fn(ws, tmp)
        except Exception as exc:  # noqa: BLE001 - a case that crashes its own harness is a traceback
            outcome = TRACEBACK
            name += f" ({type(exc).__name__}: {exc})"
        counts[outcome] += 1
        if verbose:
            print(f"{outcome:9s} {name}", flush=True)
    total = sum(counts.values())
    print(f"tried {total}: clean {counts['clean']}, traceback {counts['traceback']}, silent {counts['silent']} "
          f"({time.monotonic() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
