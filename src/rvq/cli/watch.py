"""``rvq watch RUN [--seed K] [--gif FILE | --mp4 FILE]``: a trained run's greedy episode as a film.

The frames are the environment's own ``rgb_array`` renders of the saved agent of seed K
(the policy as learned; ``--unstick`` adds the evaluation-time deadlock aid), on the
navigation and bar tasks and on any ``rvq train gym:`` task whose env renders ``rgb_array``.
An episode (or the bar's trial) stops where it goes round a loop
(rvq.runs.episodes.CycleWatch), and the line printed says so. GIFs need only Pillow, which
matplotlib brings; MP4s need ffmpeg, and without it the error says so.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rvq.cli.common import working_dir_importable
from rvq.errors import ConfigError, reporting
from rvq.files import staged_file


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("watch", help="film a trained run's greedy episode as a GIF or MP4")
    p.add_argument("run", type=Path, help="an output folder of 'rvq train navigation', 'rvq train bar' or "
                                          "'rvq train gym:ENV_ID' (an env that renders rgb_array)")
    p.add_argument("--seed", type=int, default=0, help="whose agent to film (default 0)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--gif", type=Path, metavar="FILE", help="write a GIF (default: RUN/watch_seed_K.gif)")
    group.add_argument("--mp4", type=Path, metavar="FILE", help="write an MP4 (needs ffmpeg)")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    p.add_argument("--unstick", action="store_true", help="with the evaluation-time deadlock aid (greedy_unstick); "
                                                          "the episode then runs to its end")
    p.add_argument("--whole", action="store_true",
                   help="film to the episode's end even where it goes round a loop (by default an episode or "
                        "trial stops once its observations have gone round the same loop twice)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from rvq.runs.episodes import CycleWatch
    from rvq.report.animation import FFMPEG_HINT, check_fps, write_gif, write_mp4
    from rvq.report.plots import read_summary, run_kind

    # every flag is checked here, before the replay: a film refused after it would have cost the episode
    if not args.run.is_dir():
        raise ConfigError(f"no such folder: {args.run}")
    check_fps(args.fps)  # the bounds the film is written with
    if args.seed < 0:
        raise ConfigError(f"--seed must be non-negative, got {args.seed}")
    for flag, film in (("--gif", args.gif), ("--mp4", args.mp4)):
        if film is not None:
            _check_film(film, flag)  # before a summary is read: a wrong film is wrong whatever the run
    if args.mp4 is not None:
        from matplotlib import animation

        if not animation.writers.is_available("ffmpeg"):
            raise ConfigError(FFMPEG_HINT)  # before the replay, not after it
    summary = read_summary(args.run)
    if run_kind(args.run, summary) == "baseline":
        raise ConfigError(f"{args.run} is a baseline's folder: rvq watch films rvq's own agents")
    experiment = summary["experiment"]
    if experiment not in ("navigation", "bar", "gym"):
        raise ConfigError(f"rvq watch films navigation, bar and gym runs; {args.run} is a {experiment} run")
    if args.unstick and experiment == "gym":
        raise ConfigError("--unstick is the navigation and bar agents' aid; a gym run is filmed as learned")
    _check_seed(args.run, args.seed, experiment)
    film = args.mp4 or args.gif or args.run / f"watch_seed_{args.seed}.gif"
    _check_film(film, "--mp4" if args.mp4 is not None else "--gif")
    # written aside and renamed over the film at the end: a failed film leaves the old one whole
    with reporting("write", film), staged_file(film) as temp:
        # the aid remembers what it tried, so a repeated observation need not repeat the loop
        watch = None if args.whole or args.unstick else CycleWatch()
        if experiment == "navigation":
            from rvq.experiments.navigation import greedy_trace

            trace, success, steps, _ = greedy_trace(args.run, args.seed, unstick=args.unstick, film=True, until=watch)
            outcome = f"reached the goal in {steps} steps" if success else f"no goal in {steps} steps"
        elif experiment == "bar":
            from rvq.experiments.bar import greedy_team_trace

            trace, stats, _ = greedy_team_trace(args.run, args.seed, unstick=args.unstick, film=True, until=watch)
            outcome = f"through in {stats.steps} steps" if stats.success else f"not through in {stats.steps} steps"
        elif experiment == "gym":
            from rvq.experiments.gym_task import greedy_film

            working_dir_importable()  # a run of gym:MODULE:ID imports MODULE again
            trace, stats, cfg = greedy_film(args.run, args.seed, until=watch)
            outcome = f"{cfg.env_id}: return {stats.episode_return:.4g} in {stats.steps} steps"
        if watch is not None and watch.cycle is not None:
            start, period = watch.cycle
            outcome += (f", stopped: from step {start} the same {period}-step loop came round twice (a greedy "
                        "policy goes round it to the time limit; --whole films it all)")
        if args.mp4 is not None:
            write_mp4(trace.frames, temp, fps=args.fps)
        else:
            write_gif(trace.frames, temp, fps=args.fps)
    print(f"seed {args.seed}: {outcome}; wrote {film} ({len(trace.frames)} frames)", file=sys.stderr)
    return 0


def _check_seed(run: Path, seed: int, experiment: str) -> None:
    """Before the replay: the run saved an agent for ``--seed`` (a bar run saves a master and a slave)."""
    names = [f"seed_{seed:03d}_master.npz", f"seed_{seed:03d}_slave.npz"] if experiment == "bar" \
        else [f"seed_{seed:03d}.npz"]
    for name in names:
        if not (run / "agents" / name).is_file():
            raise ConfigError(f"agent file not found: {run / 'agents' / name} (--seed {seed}: the run saved no "
                              "agent for that seed)")


def _check_film(path: Path, flag: str) -> None:
    """Before the replay: a film's format follows its extension, and its folder must be writable."""
    from rvq.runs.folders import check_lengths, check_out

    check_lengths(path, flag)
    if path.is_dir():
        raise ConfigError(f"{flag} {path} is a folder, not a file")
    if path.suffix.lower() != "." + flag[2:]:
        raise ConfigError(f"{flag} {path} must end in .{flag[2:]}")
    check_out(path.parent, flag)
