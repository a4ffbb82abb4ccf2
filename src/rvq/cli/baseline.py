"""``rvq baseline TASK``: Stable-Baselines3 SAC / TD3 / PPO on rvq's tasks, with rvq's metrics.

``rvq baseline compare DIR ...`` puts the output folders of ``rvq train`` and ``rvq baseline``
side by side on environment steps to greedy success. Parsing imports neither torch nor
Stable-Baselines3; a run without the ``rvq[baselines]`` extra is a one-line error.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.baselines.config import ALGOS, BarBaselineConfig, NavigationBaselineConfig
from rvq.cli.common import add_config_arguments, check_workers, folder_arg, print_json, resolve_config

CONFIGS = {"navigation": NavigationBaselineConfig, "bar": BarBaselineConfig}
HELP = {"navigation": "one robot on rvq/Navigation-v0",
        "bar": "both robots of the bar task under one centralised policy (rvq/BarCarryJoint-v0)"}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("baseline", help="deep RL baselines (SB3 SAC, TD3, PPO) on rvq's tasks; needs rvq[baselines]")
    tasks = p.add_subparsers(dest="task", required=True, metavar="TASK")
    for task, text in HELP.items():
        t = tasks.add_parser(task, help=text)
        t.add_argument("--algo", choices=ALGOS, help="the algorithm (default sac)")
        t.add_argument("--seeds", type=int, help="independent runs (default 5)")
        t.add_argument("--steps", type=int, help="environment steps of training per seed (default 50000)")
        t.add_argument("--eval-every", type=int, help="environment steps between evaluations (default 2500)")
        t.add_argument("--base-seed", type=int, help="base seed (default 0)")
        t.add_argument("--out", type=folder_arg, help=f"output folder (default results/baseline-{task}-ALGO)")
        t.add_argument("--workers", type=int, default=1, help="processes, one seed each (default 1)")
        t.add_argument("--overwrite", action="store_true", help="replace the run already in --out")
        t.add_argument("--json", action="store_true", help="print the summary on stdout")
        t.add_argument("--no-progress", action="store_true", help="no progress bar")
        add_config_arguments(t)
        t.set_defaults(handler=run)
    c = tasks.add_parser("compare", help="environment steps to greedy success of rvq and baseline output folders")
    c.add_argument("folders", nargs="+", type=Path, help="output folders of 'rvq train' or 'rvq baseline'")
    c.add_argument("--json", action="store_true", help="print the figures as JSON instead of a table")
    c.set_defaults(handler=compare)


def run(args: argparse.Namespace) -> int:
    from rvq.baselines import sb3
    from rvq.runs.folders import OutputFolder, check_out

    check_out(args.out)
    check_workers(args.workers, minimum=1)
    cfg = resolve_config(CONFIGS[args.task], args, {
        "algo": args.algo, "seeds": args.seeds, "steps": args.steps, "eval_every": args.eval_every,
        "base_seed": args.base_seed})
    sb3.require_sb3()
    sb3.make_env(cfg)  # a bad layout or env argument fails here, before any training
    out = args.out or Path("results") / f"baseline-{cfg.task}-{cfg.algo}"
    with OutputFolder(out, overwrite=args.overwrite) as stage:
        summary = sb3.run(cfg, stage, workers=args.workers, progress=not args.no_progress)
    if args.json:
        print_json(summary)
    final = summary["final"]
    print(f"{summary['label']} on {cfg.task}: greedy success {final['greedy_success']:.2f} after {cfg.steps} steps, "
          f"env steps to greedy success of 95% of seeds {_number(summary['env_steps_to_greedy_success_095'])}, "
          f"{cfg.seeds} seeds in {summary['wall_clock_s']:.0f} s; wrote {out}", file=sys.stderr)
    return 0


def compare(args: argparse.Namespace) -> int:
    from rvq.report.env_steps import from_output_folder
    from rvq.report.plots import ratio_key, read_summary

    rows = []
    for folder in args.folders:
        summary = read_summary(folder)
        final = summary["final"]
        figures = from_output_folder(folder)
        rows.append({
            "folder": str(folder),
            "run": summary.get("label") or summary["agent"],
            "experiment": summary["experiment"],
            "seeds": summary["seeds"],
            **figures,
            "final_greedy_success": final["greedy_success"],
            "final_epsilon_success": final["epsilon_success"],
            "final_ratio": final.get(ratio_key(final), {}).get("median"),
            "training_steps_total_median": summary.get("training_steps_total_median"),
            "wall_clock_s": summary.get("wall_clock_s"),
        })
    if args.json:
        print_json(rows)
        return 0
    print("| run | task | seeds | env steps to greedy success of 95% of seeds: first, held | first greedy success, "
          "median [per seed] | final greedy success | final eps=0.05 success | final path or steps / optimum "
          "| training steps (median) | wall clock (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        first = r["env_steps_to_first_greedy_success"]
        per_seed = ", ".join(_number(v) for v in first["per_seed"])
        print(f"| {r['run']} | {r['experiment']} | {r['seeds']} | {_number(r['env_steps_to_greedy_success_095'])}, "
              f"{_number(r['env_steps_to_greedy_success_095_held'])} "
              f"| {_number(first['median'])} [{per_seed}] | {r['final_greedy_success']:.2f} "
              f"| {r['final_epsilon_success']:.2f} | {_number(r['final_ratio'], 3, '-')} "
              f"| {_number(r['training_steps_total_median'], 0, '-')} | {_number(r['wall_clock_s'], 0, '-')} |")
    return 0


def _number(value: float | None, digits: int = 0, missing: str = "never") -> str:
    return missing if value is None else f"{value:.{digits}f}"
