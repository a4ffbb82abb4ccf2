"""``rvq compile``: compile the fast engine's kernels now, so no run waits for them later."""

from __future__ import annotations

import argparse

from rvq.cli.common import check_workers


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile", help="compile the fast engine's kernels ahead of the first run (needs rvq[fast])")
    p.add_argument("--workers", type=int, default=0, help="processes, one per task (default: every core)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq import fast

    check_workers(args.workers)
    fast.resolve_engine("fast")  # a one-line error where it cannot run
    from rvq.engine.warmup import TASKS, ensure_compiled, to_stderr

    seconds = ensure_compiled(workers=args.workers, now=True, note=to_stderr)
    for task in TASKS:
        print(f"{task}: " + (f"compiled in {seconds[task]:.0f} s" if task in seconds else "already compiled"))
    return 0
