"""``rvq plot DIR [DIR ...]``: figures and a summary table of training runs.

The folders may mix ``rvq train``'s and ``rvq baseline``'s output; then the learning curves
are drawn against training environment steps, the axis both share. torch and
Stable-Baselines3 are imported only to replay a baseline's greedy episode, so plotting rvq's
own folders never needs them, and without them a baseline's panel says so instead.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

from rvq.cli.common import folder_arg
from rvq.errors import ConfigError, reporting
from rvq.files import TEMP_PREFIX


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot greedy paths, learning curves and a summary table of training runs")
    p.add_argument("folders", nargs="+", type=Path,
                   help="output folders of 'rvq train' or 'rvq baseline' (side by side, on one chart)")
    p.add_argument("--out", type=folder_arg, help="where to write the figures (default: the first folder)")
    p.add_argument("--seed", type=int, default=0, help="whose greedy path to draw in bold (every seed's is drawn)")
    p.add_argument("--label", action="append", metavar="NAME",
                   help="a run's name in legends and tables, once per folder in order (default: the name it was "
                        "trained with, else its agent and the config values that set it apart)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.report import plots

    for folder in args.folders:
        if not folder.is_dir():
            raise ConfigError(f"no such folder: {folder}")
    summaries = {f: plots.read_summary(f) for f in args.folders}
    kinds = {f: plots.run_kind(f, s) for f, s in summaries.items()}
    experiments = {s["experiment"] for s in summaries.values()}
    if len(experiments) > 1:
        raise ConfigError(f"the folders come from different experiments ({', '.join(sorted(experiments))}); plot them apart")
    experiment = experiments.pop()
    baselines = [f for f, kind in kinds.items() if kind == "baseline"]
    from rvq.runs.folders import check_out, made_for

    labels = plots.labels_of(args.folders, args.label)
    out = check_out(args.out or args.folders[0], "--out" if args.out else "the run folder")
    with made_for(out):  # a plot into a new folder that fails leaves no folder
        with reporting("write the figures into", out):
            out.mkdir(parents=True, exist_ok=True)
            # drawn beside the figures they replace, then renamed over them: a plot that fails half-way
            # changes none of them, and one that succeeds changes all of them at once
            stage = Path(tempfile.mkdtemp(dir=out, prefix=TEMP_PREFIX))
        try:
            with reporting("write the figures into", out):
                written = _draw(stage, args, experiment, baselines, labels)
                for name in written:
                    os.replace(stage / name, out / name)
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    sys.stdout.write((out / "summary.md").read_text())
    print("wrote " + ", ".join(str(out / name) for name in written), file=sys.stderr)
    return 0


def _draw(out: Path, args: argparse.Namespace, experiment: str, baselines: list[Path], labels) -> list[str]:
    """Every figure and the table of ``args.folders`` into ``out``; the names written."""
    from rvq.report import plots

    written = []
    if experiment == "navigation":
        from rvq.experiments.navigation import greedy_trace
        from rvq.report.nav_plots import greedy_paths

        greedy_paths(args.folders, out / "greedy_paths.png", greedy_trace, seed=args.seed,
                     tracers=_baseline_tracers(baselines, "navigation"), labels=labels)
        written.append("greedy_paths.png")
    elif experiment == "bar":
        from rvq.experiments.bar import greedy_team_trace
        from rvq.report.bar_plots import bar_traces

        bar_traces(args.folders, out / "bar_traces.png", greedy_team_trace, seed=args.seed,
                   tracers=_baseline_tracers(baselines, "bar"), labels=labels)
        written.append("bar_traces.png")
    # rvq counts episodes, the baselines environment steps: a mix shares only the second axis
    x = "env_steps" if baselines else "episode"
    plots.learning_curves(args.folders, out / "learning_curves.png", x=x, labels=labels,
                          marks=plots.FIG7_MARKS if experiment == "bar" and x == "episode" else None)
    written.append("learning_curves.png")
    table = plots.return_table(args.folders) if experiment == "gym" else plots.summary_table(args.folders, labels)
    (out / "summary.md").write_text(table)
    return [*written, "summary.md"]


def _baseline_tracers(folders: list[Path], experiment: str) -> dict:
    """Greedy-episode replays of baseline folders, from their SB3 models (imported here, lazily)."""
    if not folders:
        return {}
    from rvq.baselines import sb3

    try:
        sb3.require_sb3()
    except ConfigError:
        # the curves and the table need only the folder's files: draw them, and say what is missing
        print("rvq: the greedy paths of baseline folders need the extra rvq[baselines] (docs/baselines.md); "
              "drawing the rest", file=sys.stderr)
        return {f: (lambda folder, seed: "greedy path needs pip install -e '.[baselines]'") for f in folders}

    def navigation(folder: Path, seed: int):
        trace, stats, cfg = sb3.greedy_trace(folder, seed)
        return trace, stats.success, stats.steps, cfg

    def bar(folder: Path, seed: int):
        team, stats, cfg = sb3.greedy_trace(folder, seed)
        return team, stats, cfg.env.make()

    tracer = navigation if experiment == "navigation" else bar
    return {f: tracer for f in folders}
