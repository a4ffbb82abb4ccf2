"""Markdown rows of docs/reproduction.md's tables for issue 13's variants, from `rvq train` output folders.

Usage: python scripts/variant_rows.py NAME=FOLDER [NAME=FOLDER ...] [--versus NAME]

Each row: plain greedy success (the headline), with the unstick aid, epsilon = 0.05 success,
plain greedy steps and their ratio to the layout's minimum (median / IQM [95% CI] over the
seeds that passed), median first success. ``--versus NAME``: add P(a seed of NAME takes fewer
plain greedy steps than one of this row), with its 95% bootstrap interval (a seed that failed
counts as the worst; 0.5 is no difference).
"""

import json
import sys
from pathlib import Path

from rvq.report.document import describe, fmt_stat
from rvq.report.verdicts import fewer


def take_options(args: list[str], option: str) -> list[str]:
    """The values of every ``option VALUE`` in ``args``, which loses them (scripts/nav_rows.py shares it)."""
    values = []
    while option in args:
        i = args.index(option)
        values.append(args[i + 1])
        del args[i:i + 2]
    return values


if __name__ == "__main__":
    args = sys.argv[1:]
    versus = (take_options(args, "--versus") or [None])[0]
    runs = {}
    for item in args:
        name, folder = item.rsplit("=", 1)
        runs[name] = json.loads((Path(folder) / "summary.json").read_text())
    for name, s in runs.items():
        f, per = s["final"], s["final_per_seed"]
        ratio = "greedy_plain_step_ratio" if "greedy_plain_step_ratio" in per else "greedy_plain_path_ratio"
        row = [name, f"{s['seeds']} x {s['episodes']}", f"{f['greedy_plain_success']:.2f}", f"{f['greedy_success']:.2f}",
               f"{f['epsilon_success']:.2f}", fmt_stat(describe(per["greedy_plain_steps"])),
               fmt_stat(describe(per[ratio]), 3), str(s["first_success_median"])]
        if versus is not None:
            row.append("-" if name == versus else
                       fewer(runs[versus]["final_per_seed"]["greedy_plain_steps"], per["greedy_plain_steps"]).interval)
        print("| " + " | ".join(row) + " |")
