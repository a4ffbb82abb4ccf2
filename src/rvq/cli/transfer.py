"""``rvq transfer DIR``: trained bar teams facing a longer bar, zero-shot and fine-tuned."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.cli.common import check_workers, folder_arg, print_json
from rvq.config import check_positive
from rvq.errors import ConfigError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("transfer", help="evaluate trained bar teams with a longer bar, zero-shot and fine-tuned")
    p.add_argument("folder", type=Path, help="output folder of 'rvq train bar'")
    p.add_argument("--bar-scale", type=float, default=1.5, help="multiplies the bar's limits (default 1.5)")
    p.add_argument("--trials", type=int, default=100, help="fine-tuning trials (default 100; 0: zero-shot only)")
    p.add_argument("--out", type=folder_arg, help="output folder (default FOLDER/transfer-SCALE)")
    p.add_argument("--overwrite", action="store_true", help="replace what --out already holds")
    p.add_argument("--workers", type=int, default=0)
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto",
                   help="auto takes the compiled engine when numba is installed")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.experiments import transfer

    from rvq.runs.folders import OutputFolder, check_out

    check_positive("--bar-scale", args.bar_scale)
    if args.trials < 0:
        raise ConfigError(f"--trials must be non-negative, got {args.trials}")
    check_workers(args.workers)
    out = check_out(args.out) or args.folder / f"transfer-{args.bar_scale:g}"
    transfer.check_source(args.folder)  # before the lock: a wrong folder is refused whatever --out is
    # the trained teams are read while the run writes: --out may not be their folder, nor hold it
    with OutputFolder(out, overwrite=args.overwrite, inputs=(args.folder,)) as stage:
        summary = transfer.run(args.folder, args.bar_scale, args.trials, stage, workers=args.workers,
                               engine=args.engine, progress=not args.no_progress)
    if args.json:
        print_json(summary)
    # plain greedy (the policy as learned) leads, the unstick aid in brackets
    def greedy(part: dict) -> str:
        return f"{part['greedy_success']:.2f} (with unstick {part['greedy_aided_success']:.2f})"

    z = summary["zero_shot"]
    line = f"bar x{args.bar_scale:g}: zero-shot greedy {greedy(z)}, epsilon {z['epsilon_success']:.2f}"
    if args.trials:
        f, frozen = summary["fine_tuned"], summary["fine_tuned_frozen"]
        line += (f"; after {args.trials} trials greedy {greedy(f)}, steps/trial (last 10, median) "
                 f"{f['steps_per_trial_last10']['median']:.0f}; with the master frozen "
                 f"{greedy(frozen)}, {frozen['steps_per_trial_last10']['median']:.0f}; "
                 f"fresh team greedy {greedy(summary['fresh'])}")
    print(line + f"; wrote {out / 'transfer.json'}", file=sys.stderr)
    return 0
