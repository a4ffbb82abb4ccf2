"""``rvq sweep SPEC.toml``: a grid of configurations x seeds, resumable, on serial/process/ray."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.cli.common import check_workers, folder_arg
from rvq.errors import ConfigError, reporting
from rvq.files import staged_file


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="run a grid of configurations x seeds as resumable jobs, or summarise one")
    p.add_argument("spec", nargs="?", type=Path, help="the sweep's TOML file")
    p.add_argument("--backend", choices=("serial", "process", "ray"), default="process")
    p.add_argument("--address", help="ray: the cluster's address (default: a local runtime)")
    p.add_argument("--workers", type=int, help="processes or ray CPUs (default: every core)")
    p.add_argument("--out", type=folder_arg, help="the sweep's folder (re-running the same command resumes it)")
    p.add_argument("--summary", type=Path, metavar="DIR", help="summarise the sweep in DIR instead of running one")
    p.add_argument("--metric", default="greedy_steps", help="what --summary tabulates (default greedy_steps)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.summary is not None:
        return _summary(args)
    if args.spec is None or args.out is None:
        raise ConfigError("rvq sweep needs SPEC.toml and --out DIR (or --summary DIR)")
    from rvq.runs.folders import check_out
    from rvq.experiments.jobs import JOB_FUNCTIONS, validate
    from rvq.sweep import SweepSpec, run_sweep

    check_out(args.out)
    check_workers(args.workers, minimum=1)

    spec = SweepSpec.from_toml(args.spec, validate=validate)
    outcome = run_sweep(spec, JOB_FUNCTIONS[spec.experiment], args.out, backend=args.backend,
                        address=args.address, workers=args.workers, progress=not args.no_progress)
    # 1, not 2: the sweep itself was valid, some of its jobs failed (their records say why)
    return 1 if outcome.failed else 0


def _summary(args: argparse.Namespace) -> int:
    from rvq.sweep import load_results, plot_summary, summarise, swept_parameters
    from rvq.sweep.store import SweepFolder

    configurations = SweepFolder(args.summary).spec().get("configurations", [])
    swept = swept_parameters(configurations)
    rows = summarise(args.summary, args.metric)
    if not rows:
        raise ConfigError(f"{args.summary} holds no finished jobs")
    names = swept or ["(one configuration)"]
    lines = ["| " + " | ".join(names + ["runs", f"{args.metric} IQM", "median", "q25", "q75"]) + " |",
             "|" + "---|" * (len(names) + 5)]
    for row in rows:
        cells = [str(row.get(n, "")) for n in swept] or ["-"]
        stats = [row.get(k) for k in ("iqm", "median", "q25", "q75")]
        cells += [str(row["runs"])] + ["-" if v is None else f"{v:.4g}" for v in stats]
        lines.append("| " + " | ".join(cells) + " |")
    figure = None
    if swept:
        # drawn aside and renamed over the old figure: a failed summary prints nothing and leaves it whole
        figure = args.summary / f"summary_{args.metric}.png"
        with reporting("write", figure), staged_file(figure) as temp:
            plot_summary(rows, swept[0], swept[1] if len(swept) > 1 else None, "iqm", temp)
    print("\n".join(lines))
    if figure is not None:
        print(f"wrote {figure}", file=sys.stderr)
    n_results = len(load_results(args.summary))
    print(f"{n_results} job records in {args.summary}", file=sys.stderr)
    return 0
