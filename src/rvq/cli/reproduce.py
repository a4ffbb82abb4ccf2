"""``rvq reproduce``: the paper, reproduced and compared, in one report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="run every experiment of the paper and write report.html / report.md")
    p.add_argument("--quick", action="store_true", help="small budgets: a smoke run of a couple of minutes")
    p.add_argument("--out", type=Path, default=Path("results/reproduce"), help="output folder")
    p.add_argument("--workers", type=int, default=0, help="processes (default: every core)")
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.experiments import reproduce

    rc = reproduce.QUICK if args.quick else reproduce.ReproduceConfig()
    page = reproduce.run(args.out, rc, workers=args.workers, engine=args.engine, progress=not args.no_progress)
    print(f"report: {page}  (and {page.with_suffix('.md')})")
    return 0
