"""``rvq train TASK``: train agents over many seeds and write metrics, summaries and agents."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.cli.common import (add_config_arguments, check_workers, folder_arg, print_json, resolve_config,
                            working_dir_importable)
from rvq.config import load_toml, merge, parse_overrides
from rvq.errors import ConfigError

TASKS = ("navigation", "bar")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train an agent on a task over many seeds",
                       epilog="Every key --set and --config take, with its default and meaning: "
                              "rvq config show TASK [--agent A].")
    p.add_argument("task", help="navigation, bar, or gym:ENV_ID (any Gymnasium environment with box spaces); "
                                "gym:MODULE:ENV_ID imports MODULE first (from the working directory or the Python "
                                "path), which registers ENV_ID: a custom env (docs/gym.md)")
    p.add_argument("--agent", help="rvq, srv or q on every task (default rvq); navigation also takes q4 / q8, "
                                   "aliases of q with 4 / 8 commands")
    p.add_argument("--seeds", type=int, help="independent runs (default 20; gym tasks 5)")
    p.add_argument("--episodes", type=int, help="navigation and gym: training episodes per seed (default 1000; gym 200)")
    p.add_argument("--trials", type=int, help="bar: training trials per seed (default 600)")
    p.add_argument("--pretrain-master", type=int, help="bar: trials of the master alone first (default 0)")
    p.add_argument("--robots", type=int, help="bar: robots in the team, a chain for 3 or more (default 2)")
    p.add_argument("--scheme", choices=("master-slave", "team-reward", "neighbours"),
                   help="bar: how the team learns (default master-slave: each robot from its own reward; "
                        "team-reward: all from one; neighbours: each also sees its follower)")
    p.add_argument("--base-seed", type=int, help="base seed (default 0)")
    p.add_argument("--layout", help="a built-in layout name or a layout TOML file")
    p.add_argument("--grid", help="gym: tiles (or FCMAC cells) per observation dimension, N or N,N,... "
                   "(default: 8 up to 3-D, 6 in 4-D, 4 beyond; docs/gym.md)")
    p.add_argument("--commands", help="gym: commands the action box is split into, N or N,N,... parts per action "
                                      "dimension (default: 4 on a 1-D action, 3 per dimension of a 2-D or 3-D one; docs/gym.md)")
    p.add_argument("--env-kwargs", dest="env_kwargs", action="append", default=[], metavar="KEY=VALUE",
                   help="gym: a keyword argument of gymnasium.make (repeatable), e.g. --env-kwargs g=9.81")
    p.add_argument("--no-warmup", action="store_true",
                   help="gym: no random warm-up rollout (an unbounded observation box then needs obs_low/obs_high)")
    p.add_argument("--out", type=folder_arg, help="output folder (default results/TASK-AGENT)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run already in --out (kept until the new one is complete)")
    p.add_argument("--workers", type=int, default=0, help="processes (default: every core)")
    p.add_argument("--engine", choices=("auto", "reference", "fast"), default="auto",
                   help="auto takes the compiled engine when numba is installed")
    p.add_argument("--label", help="the run's name in legends and tables (default: its agent and what sets it apart)")
    p.add_argument("--json", action="store_true", help="print the summary on stdout")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (it counts episodes, or the bar's trials, across seeds, and shows their "
                        "rate per second; on the compiled engine a seed's whole training is one kernel call, so its "
                        "episodes count when it finishes)")
    p.add_argument("--stream-metrics", action="store_true",
                   help="write each evaluation as it happens: a row of OUT.live/checkpoints_live.csv and, where "
                        "the tensorboard extra is installed, TensorBoard scalars in OUT.live/tensorboard (compiled "
                        "engine: a seed's rows when it finishes); once the run is complete the files are in OUT "
                        "and OUT.live links to it")
    add_config_arguments(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.runs.folders import check_out

    check_out(args.out)  # a folder that cannot be written fails now, not after the training
    check_workers(args.workers)
    if args.label is not None:
        from rvq.report.labels import check_label

        check_label(args.label)
    if args.task == "navigation":
        return _navigation(args)
    if args.task == "bar":
        return _bar(args)
    if args.task.startswith("gym:"):
        working_dir_importable()
        return _gym(args)
    raise ConfigError(f"unknown task '{args.task}' (known: {', '.join(TASKS)}, gym:ENV_ID)")


def _gym(args: argparse.Namespace) -> int:
    from rvq.experiments import gym_task

    if any(v is not None for v in (args.trials, args.pretrain_master, args.robots, args.scheme)) or args.layout:
        raise ConfigError("--trials, --pretrain-master, --robots, --scheme and --layout do not apply to gym tasks")
    explicit: dict = {"env_id": args.task[len("gym:"):], "agent": args.agent, "seeds": args.seeds,
                      "episodes": args.episodes, "base_seed": args.base_seed}
    if args.env_kwargs:
        explicit["env_kwargs"] = parse_overrides(args.env_kwargs)
    if args.no_warmup:
        explicit["warmup_episodes"] = 0
    agent = _given(args, explicit).get("agent", "rvq")
    table: dict = {}
    if args.grid:
        table["grid"] = _counts("--grid", args.grid)
    if args.commands is not None:
        counts = _counts("--commands", args.commands)
        table["commands"] = counts[0] if len(counts) == 1 else counts  # one integer keeps its layout's meaning
    if table:
        explicit[agent] = table
    cfg = resolve_config(gym_task.GymTaskConfig, args, explicit)
    given = _given(args, explicit)
    if "derive" not in given:
        # a value the user set is theirs: only the others are derived from the task
        cfg = gym_task.keep_given(cfg, set(given.get(cfg.agent, {})))
    out = args.out or Path("results") / f"gym-{cfg.env_id}-{cfg.agent}"
    summary = gym_task.run(cfg, out, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                           overwrite=args.overwrite, stream_metrics=args.stream_metrics,
                           label=args.label)
    if args.json:
        print_json(summary)
    final = summary["final"]
    ret = final["greedy_return"]["median"]
    success = (f"greedy success {final['greedy_success']:.2f} ({summary['success_rule']}), "
               f"median first success {_shown(summary['first_success_median'])}, "
               if "greedy_success" in final else "no success defined by the task, ")
    print(f"{cfg.env_id} {cfg.agent}: {success}median greedy return {_shown(ret, 2)}; "
          f"wrote {out}", file=sys.stderr)
    return 0


GYM_ONLY = (("grid", "--grid"), ("commands", "--commands"), ("env_kwargs", "--env-kwargs"),
            ("no_warmup", "--no-warmup"))
"""The flags only gym tasks take: navigation and bar set their agents with --set and their env with --layout."""


def _refuse_gym_flags(args: argparse.Namespace, task: str) -> None:
    given = [flag for dest, flag in GYM_ONLY if getattr(args, dest)]
    if given:
        raise ConfigError(f"{given[0]} applies to gym tasks only, not to {task}: set the agent with "
                          f"--set AGENT.KEY=VALUE (e.g. --set rvq.grid=[9,5]); 'rvq config show {task}' lists the keys")


def _counts(flag: str, text: str) -> list[int]:
    try:
        return [int(n) for n in text.split(",")]
    except ValueError:
        raise ConfigError(f"{flag} must be N or N,N,..., got '{text}'") from None


def _given(args: argparse.Namespace, explicit: dict) -> dict:
    """What the user set (config file < flags < --set), as resolve_config merges it."""
    data = load_toml(args.config) if args.config else {}
    data = merge(data, {k: v for k, v in explicit.items() if v is not None})
    return merge(data, parse_overrides(args.overrides))


def _report(summary: dict, args: argparse.Namespace, out: Path, unit: str) -> None:
    if args.json:
        print_json(summary)
    final = summary["final"]
    # the policy as learned leads; the evaluation-time unstick aid stands beside it
    steps = final["greedy_steps"]["median"]
    print(f"{summary['agent']}: greedy success {final['greedy_success']:.2f} (with the unstick aid "
          f"{final['greedy_aided_success']:.2f}), median greedy steps {_shown(steps, 1)} "
          f"(geometric minimum {summary['optimal_steps']}), median first success {unit} "
          f"{_shown(summary['first_success_median'])}; wrote {out}", file=sys.stderr)


def _shown(value, digits: int | None = None) -> str:
    """A median as the tables print it: '-' where no seed gave one (never None)."""
    if value is None:
        return "-"
    return str(value if digits is None else round(value, digits))


def _navigation(args: argparse.Namespace) -> int:
    from rvq.experiments import navigation

    if any(v is not None for v in (args.trials, args.pretrain_master, args.robots, args.scheme)):
        raise ConfigError("--trials, --pretrain-master, --robots and --scheme belong to the bar task")
    _refuse_gym_flags(args, "navigation")
    explicit = {"agent": args.agent, "seeds": args.seeds, "episodes": args.episodes, "base_seed": args.base_seed}
    if args.layout:
        explicit["env"] = {"layout": args.layout}
    cfg = resolve_config(navigation.NavigationConfig, args, explicit)
    cfg.env.make()  # a bad layout or env argument fails here, before any worker starts
    out = args.out or Path("results") / f"navigation-{cfg.agent}"
    summary = navigation.run(cfg, out, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                             overwrite=args.overwrite, stream_metrics=args.stream_metrics,
                           label=args.label)
    _report(summary, args, out, "episode")
    return 0


def _bar(args: argparse.Namespace) -> int:
    from rvq.experiments import bar

    if args.episodes is not None:
        raise ConfigError("the bar task counts trials: use --trials")
    _refuse_gym_flags(args, "bar")
    explicit = {"agent": args.agent, "seeds": args.seeds, "trials": args.trials, "base_seed": args.base_seed,
                "pretrain_master": args.pretrain_master, "scheme": args.scheme}
    env = {"layout": args.layout, "n_robots": args.robots}
    if any(v is not None for v in env.values()):
        explicit["env"] = {k: v for k, v in env.items() if v is not None}
    cfg = resolve_config(bar.BarConfig, args, explicit)
    cfg.env.make()
    out = args.out or Path("results") / f"bar-{cfg.agent}"
    summary = bar.run(cfg, out, workers=args.workers, engine=args.engine, progress=not args.no_progress,
                      overwrite=args.overwrite, stream_metrics=args.stream_metrics,
                           label=args.label)
    _report(summary, args, out, "trial")
    return 0
