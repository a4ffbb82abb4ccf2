"""``rvq compile``: compile the fast engine's kernels now, so no run waits for them later."""

from __future__ import annotations

import argparse
import os
import time

from rvq.cli.common import check_workers


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile", help="compile the fast engine's kernels ahead of the first run (needs rvq[fast])")
    p.add_argument("--workers", type=int, default=0,
                   help="processes (default: every core); with fewer than tasks, tasks that share rules share one")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq import compiled

    check_workers(args.workers)
    compiled.resolve_engine("fast")  # a one-line error where it cannot run
    from rvq.experiments.bar import BarConfig
    from rvq.experiments.navigation import NavigationConfig
    from rvq.runs.warmup import TASKS, ensure_compiled, to_stderr

    started, cpu = time.perf_counter(), cpu_seconds()
    # the experiments' default runs: any run of the same agent and environment kinds then loads these kernels
    seconds = ensure_compiled(samples={"navigation": NavigationConfig(), "bar": BarConfig()}, workers=args.workers,
                              now=True, note=to_stderr)
    for task in TASKS:
        print(f"{task}: " + (f"compiled in {seconds[task]:.0f} s" if task in seconds else "already compiled"))
    print(f"total: {time.perf_counter() - started:.0f} s wall, {cpu_seconds() - cpu:.0f} s of CPU "
          "(this process and its compiling processes)")
    return 0


def cpu_seconds() -> float:
    """CPU time of this process and of its children that have ended (the pool's, once it is shut down)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system
