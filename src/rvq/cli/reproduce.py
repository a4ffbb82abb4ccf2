"""``rvq reproduce``: the paper, reproduced and compared, in one report.

``--baselines DIR`` adds existing ``rvq baseline`` folders to the report's comparison;
``--run-baselines`` trains small ones first (the ``rvq[baselines]`` extra, imported only then).
Without either, the report says that no deep baseline was run, and nothing imports torch.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from rvq.cli.common import folder_arg
from rvq.errors import ConfigError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="run every experiment of the paper and write report.html / report.md")
    p.add_argument("--quick", action="store_true", help="small budgets: a smoke run of a couple of minutes, whose "
                                                         "report says so (its verdicts are indicative)")
    p.add_argument("--out", type=folder_arg, default=Path("results/reproduce"), help="output folder")
    p.add_argument("--workers", type=int, default=0, help="processes (default: every core)")
    p.add_argument("--overwrite", action="store_true", help="clear what --out holds first (a previous reproduction)")
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto")
    p.add_argument("--no-progress", action="store_true")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--baselines", type=Path, metavar="DIR",
                       help="compare with the 'rvq baseline' output folders under DIR (trained before)")
    group.add_argument("--run-baselines", action="store_true",
                       help="train SAC, TD3 and PPO on both tasks with small budgets first (needs rvq[baselines])")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.experiments import reproduce

    from rvq.cli.common import check_workers
    from rvq.runs.folders import check_out

    check_out(args.out)
    check_workers(args.workers)
    rc = reproduce.QUICK if args.quick else reproduce.ReproduceConfig()
    baselines = args.baselines
    if baselines is not None and not baselines.is_dir():
        raise ConfigError(f"--baselines {baselines}: no such folder")
    with reproduce.claim(args.out, overwrite=args.overwrite):
        if args.run_baselines:
            from rvq.baselines import sb3

            sb3.require_sb3()  # the one-line error comes before any training
            baselines = sb3.run_for_report(args.out / "baselines", rc, progress=not args.no_progress)
        page = reproduce.run(args.out, rc, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                             baselines=baselines, command=_command(args))
    print((args.out / "summary.txt").read_text(), end="")
    smoke = "; a smoke budget: its verdicts are indicative" if rc.smoke else ""
    print(f"report: {page}  (and {page.with_suffix('.md')}){smoke}")
    return 0


def _command(args: argparse.Namespace) -> str:
    """The command line as the report shows it, rebuilt from the arguments that change the results."""
    parts = ["rvq", "reproduce", *(["--quick"] if args.quick else []), "--out", str(args.out)]
    if args.workers:
        parts += ["--workers", str(args.workers)]
    if args.engine != "auto":
        parts += ["--engine", args.engine]
    if args.baselines is not None:
        parts += ["--baselines", str(args.baselines)]
    if args.run_baselines:
        parts.append("--run-baselines")
    return shlex.join(parts)
