"""``rvq suite``: rvq, srv and q (and SB3's SAC, where the extra is installed) on Gymnasium tasks, one table.

The definition is rvq.experiments.suite's, the table and figures rvq.report.suite's; SAC comes
from rvq.baselines.gym, imported only when it runs.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from rvq.cli.common import check_workers, folder_arg
from rvq.errors import ConfigError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("suite", help="rvq, srv and q (and SB3 SAC with the extra) on seven low-dimensional "
                                     "control tasks on equal env-step budgets: a table and figures")
    p.add_argument("--quick", action="store_true", help="tiny budgets: a smoke run of every task")
    p.add_argument("--out", type=folder_arg, default=Path("results/suite"), help="output folder (default results/suite)")
    p.add_argument("--seeds", type=int, default=5, help="seeds per task and agent (default 5; --quick at most 2)")
    p.add_argument("--base-seed", type=int, default=0, help="base seed (default 0; tune on 1000)")
    p.add_argument("--agents", help="comma-separated, of rvq, srv, q, sac (default rvq,srv,q, and sac where "
                                    "stable-baselines3 is installed)")
    p.add_argument("--workers", type=int, default=0, help="processes per run (default: every core)")
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto",
                   help="rvq's agents: auto takes the compiled engine when numba is installed")
    p.add_argument("--overwrite", action="store_true",
                   help="train every run again (without it, complete runs of the same configuration are kept)")
    p.add_argument("--replace-changed", action="store_true",
                   help="train again the runs whose configuration differs from what --out holds, keep the others "
                        "(a run's configuration is its own agent's: --set rvq.KEY changes the rvq runs only)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting of every rvq run, as rvq train gym: takes it (repeatable), e.g. "
                        "--set rvq.trace_lambda=0.9; a deep baseline's runs ignore it")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from rvq.runs.folders import check_out
    from rvq.experiments import suite
    from rvq.report import suite as suite_report

    check_out(args.out)
    check_workers(args.workers)
    agents = _agents(args.agents)
    sc = suite.SuiteConfig(seeds=args.seeds, base_seed=args.base_seed, agents=agents, settings=tuple(args.overrides))
    for task in sc.tasks[:1]:  # a wrong key or value: one line before anything trains
        for agent in sc.agents:
            if agent in suite.RVQ_AGENTS:
                suite.gym_config(sc, task, agent)
    if args.quick:
        sc = suite.quick(sc)
    baseline = _sac_runner(args) if any(a in suite.BASELINE_AGENTS for a in agents) else None
    started = time.monotonic()
    with suite.claim(args.out, sc) as out:
        runs = suite.run(sc, out, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                         overwrite=args.overwrite, replace_changed=args.replace_changed, baseline=baseline)
        thresholds = {t.env_id: _threshold(t.env_id) for t in sc.tasks}
        random = {t.env_id: float(np.mean(suite.random_returns(sc, t))) for t in sc.tasks}
        rows = [suite_report.row(r.task.env_id, r.folder, thresholds[r.task.env_id], held_out=r.task.held_out,
                                 random_return=random[r.task.env_id]) for r in runs]
        suite_report.normalise(rows)
        head = (f"rvq suite: {', '.join(f'{t.env_id} {t.steps} env steps' for t in sc.tasks)} per seed, "
                f"{sc.seeds} seeds (base seed {sc.base_seed}), evaluated every "
                f"{', '.join(str(t.eval_every_steps) for t in sc.tasks)} steps on {sc.eval_episodes} greedy episodes. "
                f"Command: `{_command(args)}`.\n")
        text = suite_report.write_table(out, rows, [r.command for r in runs], head)
        by_task = {t.env_id: [r.folder for r in runs if r.task.env_id == t.env_id] for t in sc.tasks}
        suite_report.figures(out, by_task, thresholds)
    print(text, end="")
    print(f"wrote {out}/suite.md (.json, .csv), returns.png, final_returns.png in "
          f"{time.monotonic() - started:.0f} s", file=sys.stderr)
    return 0


def _agents(text: str | None) -> tuple[str, ...]:
    from rvq.experiments import suite

    if text is None:
        return suite.RVQ_AGENTS + (("sac",) if _sb3_importable() else ())
    agents = tuple(a.strip() for a in text.split(","))
    if not any(agents):
        raise ConfigError(f"--agents must name at least one agent, got '{text}'")
    if not all(agents):
        raise ConfigError(f"--agents {text!r} has an empty item: give names separated by single commas (rvq,srv,q)")
    return agents


def _sb3_importable() -> bool:
    import importlib.util

    return importlib.util.find_spec("stable_baselines3") is not None and importlib.util.find_spec("torch") is not None


def _threshold(env_id: str) -> float | None:
    import gymnasium as gym

    try:
        return gym.spec(env_id).reward_threshold
    except gym.error.Error as exc:
        raise ConfigError(f"cannot find Gymnasium environment '{env_id}': {exc}") from None


def _sac_runner(args: argparse.Namespace):
    """The suite's ``baseline``: SB3 with its defaults on the suite's budgets (the one-line error without the extra)."""
    from rvq.baselines import gym as gym_baselines
    from rvq.baselines.sb3 import require_sb3
    from rvq.experiments.suite import kept

    require_sb3()

    def train(agent: str, sc, task, folder: Path, overwrite: bool, replace_changed: bool) -> dict | None:
        cfg = gym_baselines.GymBaselineConfig(env_id=task.env_id, algo=agent, seeds=sc.seeds, steps=task.steps,
                                              base_seed=sc.base_seed, eval_every_steps=task.eval_every_steps,
                                              eval_episodes=sc.eval_episodes)
        if not overwrite and kept(folder, gym_baselines.GymBaselineConfig, cfg, replace_changed):
            print(f"{task.env_id} {agent}: kept the complete run in {folder}", file=sys.stderr)
            return None
        return gym_baselines.run(cfg, folder, workers=args.workers, progress=not args.no_progress,
                                 overwrite=overwrite or replace_changed)

    return train


def _command(args: argparse.Namespace) -> str:
    parts = ["rvq", "suite", *(["--quick"] if args.quick else []), "--out", str(args.out)]
    for flag, value, default in (("--seeds", args.seeds, 5), ("--base-seed", args.base_seed, 0),
                                 ("--workers", args.workers, 0), ("--engine", args.engine, "auto")):
        if value != default:
            parts += [flag, str(value)]
    if args.agents:
        parts += ["--agents", args.agents]
    for setting in args.overrides:
        parts += ["--set", setting]
    return shlex.join(parts)

