"""``rvq scaling``: bar teams of N robots, each agent kind and scheme, and the table of how they scale."""

from __future__ import annotations

import argparse
from pathlib import Path

from rvq.cli.common import check_workers, folder_arg, print_json
from rvq.errors import ConfigError


def _names(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


def _sizes(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(part) for part in _names(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be team sizes such as 2,3,4, got {text!r}") from None


def add_parser(sub: argparse._SubParsersAction) -> None:
    # the defaults are rvq.experiments.team_scaling.ScalingConfig's, written again so that building the parser imports
    # no experiment; tests/experiments/test_team_scaling.py keeps the two equal
    p = sub.add_parser("scaling", help="train bar teams of 2, 3, 4, ... robots and tabulate how they scale")
    p.add_argument("--robots", type=_sizes, default=(2, 3, 4, 6), help="team sizes, e.g. 2,3,4 (default 2,3,4,6)")
    p.add_argument("--agents", type=_names, default=("rvq", "srv", "q"), help="agent kinds (default rvq,srv,q)")
    p.add_argument("--schemes", type=_names, default=("master-slave",),
                   help="learning schemes among master-slave, team-reward, neighbours (default master-slave)")
    p.add_argument("--seeds", type=int, default=20, help="independent teams per cell (default 20)")
    p.add_argument("--trials", type=int, default=600, help="training trials per seed, every N alike (default 600)")
    p.add_argument("--pretrain-master", type=int, default=0, help="trials of the master alone first (default 0)")
    p.add_argument("--eval-every", type=int, default=100, help="trials between checkpoints (default 100)")
    p.add_argument("--max-cycles", type=int, default=400, help="a trial's step limit (default 400)")
    p.add_argument("--follower-reward", choices=("link", "aligned", "aligned-to-wall", "close"), default="link",
                   help="what a chain's followers are paid for (env.follower_reward; 'rvq config show bar' says each); "
                        "two robots keep the paper's link reward (default link)")
    p.add_argument("--freeze-master", action="store_true", help="the master stops learning after --pretrain-master")
    p.add_argument("--far-side", choices=("layout", "chain"), default="chain",
                   help="chain: a chain's far side lengthened so that it fits there straight (env.far_side); layout: "
                        "the paper's field for every N; two robots keep the paper's field (default chain)")
    p.add_argument("--base-seed", type=int, default=0, help="the seed every cell's runs descend from (default 0)")
    p.add_argument("--out", type=folder_arg, default=Path("results") / "scaling",
                   help="output folder: one rvq train bar folder a cell, scaling.md and scaling.json "
                        "(default results/scaling); a cell already complete there with the same configuration is "
                        "read, not retrained")
    p.add_argument("--overwrite", action="store_true", help="retrain the cells already in --out")
    p.add_argument("--workers", type=int, default=0, help="processes or threads a cell's seeds use (default: every core)")
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto",
                   help="auto runs the agents' steps compiled when numba is installed")
    p.add_argument("--json", action="store_true", help="print the table's rows on stdout")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.runs.folders import check_out
    from rvq.experiments import team_scaling

    check_out(args.out)
    check_workers(args.workers)
    if not args.robots:
        raise ConfigError("--robots must name at least one team size")
    cfg = team_scaling.ScalingConfig(robots=args.robots, agents=args.agents, schemes=args.schemes, seeds=args.seeds,
                                     trials=args.trials, pretrain_master=args.pretrain_master,
                                     eval_every=min(args.eval_every, args.trials), base_seed=args.base_seed,
                                     max_cycles=args.max_cycles, follower_reward=args.follower_reward,
                                     freeze_master=args.freeze_master, far_side=args.far_side)
    rows = team_scaling.run(cfg, args.out, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                            overwrite=args.overwrite)
    if args.json:
        print_json(rows)
    else:
        print("\n".join(team_scaling.table(rows)))
    return 0
