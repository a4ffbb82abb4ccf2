"""``rvq demo``: the main job, what ``make demo`` runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.experiments import funcmax


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the paper's experiments with their defaults and write figures")
    p.add_argument("--out", type=Path, default=Path("results/demo"), help="output folder")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    rows = []
    for eta in (0.2, 0.1):
        results = [funcmax.run(funcmax.FuncMaxConfig(agent=agent, eta=eta)) for agent in ("srrv", "srv", "random")]
        out = args.out / "funcmax" / f"eta_{eta:g}"
        funcmax.write(results, out)
        rows += [(eta, r.config.agent, r.summary()["successes"], r.config.seeds) for r in results]
    print("function maximisation: success within 500 evaluations (|mean - x*| <= 1e-3)")
    for eta, agent, ok, n in rows:
        print(f"  eta={eta:<4g} {agent:<7} {ok:>3}/{n}")
    print(f"figures and summaries in {args.out / 'funcmax'}", file=sys.stderr)
    return 0
