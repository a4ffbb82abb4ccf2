"""``rvq funcmax``: the function-maximisation experiment of Section III."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.cli.common import add_config_arguments, folder_arg, print_json, resolve_config
from rvq.experiments import funcmax


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("funcmax", help="maximise y = x sin(1/(eta x)) with SRRV, SRV or random search")
    p.add_argument("--agent", choices=sorted(funcmax.SEARCHERS), help="the searcher (default srrv)")
    p.add_argument("--eta", type=float, help="eta of the function (default 0.2)")
    p.add_argument("--evals", type=int, help="evaluations per seed (default 500)")
    p.add_argument("--seeds", type=int, help="independent runs (default 100)")
    p.add_argument("--base-seed", type=int, help="base seed of the runs (default 0)")
    p.add_argument("--out", type=folder_arg, default=Path("results/funcmax"), help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace what --out already holds")
    p.add_argument("--json", action="store_true", help="also print the summary on stdout")
    add_config_arguments(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    cfg = resolve_config(funcmax.FuncMaxConfig, args, {
        "agent": args.agent, "eta": args.eta, "evals": args.evals, "seeds": args.seeds, "base_seed": args.base_seed})
    from rvq.runs.folders import OutputFolder

    with OutputFolder(args.out, overwrite=args.overwrite) as stage:
        result = funcmax.run(cfg)
        summary = funcmax.write([result], stage)
    if args.json:
        print_json(summary)
    else:
        print(f"{cfg.agent} eta={cfg.eta:g}: success {summary['successes']}/{cfg.seeds} within {cfg.evals} "
              f"evaluations (x* = {result.maximiser:.6f}); wrote {args.out / 'summary.json'}", file=sys.stderr)
    return 0
