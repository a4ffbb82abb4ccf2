"""``rvq bench``: agent-steps per second on each engine (rvq.experiments.bench), as a table or JSON."""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="agent-steps per second, learning included, on each engine")
    p.add_argument("--json", action="store_true",
                   help="print JSON (keys documented in rvq.experiments.bench) instead of a table")
    p.add_argument("--quick", action="store_true", help="small budgets: a smoke test, noisy numbers")
    p.add_argument("--full", action="store_true", help="run all 100 seeds for the training-time estimate")
    p.add_argument("--task", choices=("navigation", "bar", "all"), default="all", help="which task's rows (default all)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.experiments import bench

    tasks = ("navigation", "bar") if args.task == "all" else (args.task,)

    def report(row: str) -> None:
        print(f"timing {row} ...", file=sys.stderr, flush=True)

    result = bench.run(bench.QUICK if args.quick else bench.Budgets(), full=args.full, tasks=tasks, report=report)
    print(json.dumps(result, indent=2) if args.json else bench.format_table(result))
    return 0
