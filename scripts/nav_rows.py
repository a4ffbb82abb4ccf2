"""Rows for docs/reproduction.md's navigation tables (issue 13), from `rvq train navigation` folders.

Usage: python scripts/nav_rows.py NAME=FOLDER [NAME=FOLDER ...] [--versus NAME] [--over NAME ...]

Each row: plain greedy success (the headline), with the unstick aid, "late" (the mean plain
greedy success over the checkpoints after episode 500: every seed's greedy policy judged
~10 times, which resolves finer than one final evaluation per seed), plain greedy steps:
median / IQM [95% bootstrap CI of the IQM] over the seeds that reached the goal, and the
median over all of each seed's late checkpoints that reached it. ``--versus NAME``: P(a seed
of NAME takes fewer plain greedy steps than one of this row) with its 95% bootstrap interval
(a failed seed counts as the worst; 0.5: no difference), and NAME's median plain greedy steps over
this row's with a 95% percentile bootstrap interval (the seeds that reached the goal of
each run resampled independently, 2000 resamples, Generator seed 0). ``--over NAME`` (repeatable):
a column of this row's median plain greedy steps over NAME's, with the same interval.
"""

import csv
import json
import sys
from pathlib import Path

import numpy as np

from rvq.report.document import describe, fmt_stat
from rvq.report.verdicts import fewer
from variant_rows import take_options  # scripts/ is on sys.path when a script in it runs


def median_ratio(a, b, resamples=2000):
    a = np.array([v for v in a if v is not None and np.isfinite(v)])
    b = np.array([v for v in b if v is not None and np.isfinite(v)])
    rng = np.random.default_rng(0)
    ra = np.median(a[rng.integers(0, len(a), (resamples, len(a)))], axis=1)
    rb = np.median(b[rng.integers(0, len(b), (resamples, len(b)))], axis=1)
    low, high = np.quantile(ra / rb, [0.025, 0.975])
    return f"{np.median(a) / np.median(b):.3f} [{low:.3f}, {high:.3f}]"


def late(folder: Path, after: int):
    rows = list(csv.DictReader((folder / "checkpoints.csv").open()))
    rows = [r for r in rows if int(r["episode"]) > after]
    success = np.mean([float(r["greedy_plain_success"]) for r in rows])
    steps = [float(r["greedy_plain_steps"]) for r in rows if r["greedy_plain_steps"]]
    return success, (float(np.median(steps)) if steps else float("nan"))


if __name__ == "__main__":
    args = sys.argv[1:]
    versus = (take_options(args, "--versus") or [None])[0]
    over = take_options(args, "--over")
    runs = {}
    for item in args:
        name, folder = item.rsplit("=", 1)
        runs[name] = (json.loads((Path(folder) / "summary.json").read_text()), Path(folder))
    for name, (s, folder) in runs.items():
        f, per = s["final"], s["final_per_seed"]
        late_success, late_steps = late(folder, s["episodes"] // 2)
        row = [name, f"{f['greedy_plain_success']:.2f}", f"{f['greedy_success']:.2f}", f"{late_success:.2f}",
               fmt_stat(describe(per["greedy_plain_steps"])), f"{late_steps:.1f}"]
        if versus is not None:
            theirs = runs[versus][0]["final_per_seed"]["greedy_plain_steps"]
            row += (["-", "-"] if name == versus else
                    [fewer(theirs, per["greedy_plain_steps"]).interval, median_ratio(theirs, per["greedy_plain_steps"])])
        for name_over in over:
            row.append(median_ratio(per["greedy_plain_steps"], runs[name_over][0]["final_per_seed"]["greedy_plain_steps"]))
        print("| " + " | ".join(row) + " |")
