"""``rvq plot DIR [DIR ...]``: figures and a summary table of training runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.errors import ConfigError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot greedy paths, learning curves and a summary table of training runs")
    p.add_argument("folders", nargs="+", type=Path, help="output folders of 'rvq train' (side by side)")
    p.add_argument("--out", type=Path, help="where to write the figures (default: the first folder)")
    p.add_argument("--seed", type=int, default=0, help="whose agent to draw the greedy path of")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.experiments import plots

    for folder in args.folders:
        if not folder.is_dir():
            raise ConfigError(f"no such folder: {folder}")
    out = args.out or args.folders[0]
    out.mkdir(parents=True, exist_ok=True)
    experiments = {plots.read_summary(f)["experiment"] for f in args.folders}
    if len(experiments) > 1:
        raise ConfigError(f"the folders come from different experiments ({', '.join(sorted(experiments))}); plot them apart")
    experiment = experiments.pop()
    written = []
    if experiment == "navigation":
        from rvq.experiments.nav_plots import greedy_paths

        greedy_paths(args.folders, out / "greedy_paths.png", seed=args.seed)
        written.append(out / "greedy_paths.png")
    elif experiment == "bar":
        from rvq.experiments.bar_plots import bar_traces

        bar_traces(args.folders, out / "bar_traces.png", seed=args.seed)
        written.append(out / "bar_traces.png")
    plots.learning_curves(args.folders, out / "learning_curves.png",
                          marks=plots.FIG7_MARKS if experiment == "bar" else None)
    written.append(out / "learning_curves.png")
    table = plots.summary_table(args.folders)
    (out / "summary.md").write_text(table)
    sys.stdout.write(table)
    print("wrote " + ", ".join(str(p) for p in written + [out / "summary.md"]), file=sys.stderr)
    return 0
