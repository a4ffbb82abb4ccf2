"""Markdown rows of docs/reproduction.md's bar table from `rvq train bar` output folders.

Usage: python scripts/bar_rows.py NAME=FOLDER [NAME=FOLDER ...]
"""

import json
import sys
from pathlib import Path

import numpy as np

from rvq.report.document import describe, fmt_stat

if __name__ == "__main__":
    for item in sys.argv[1:]:
        name, folder = item.split("=", 1)
        s = json.loads((Path(folder) / "summary.json").read_text())
        f, per = s["final"], s["final_per_seed"]
        steps = np.loadtxt(Path(folder) / "episodes.csv", delimiter=",", skiprows=1, usecols=(1, 2))
        windows = [steps[(steps[:, 0] > lo) & (steps[:, 0] <= hi), 1] for lo, hi in ((0, 100), (100, 450), (450, 10**9))]
        fig7 = ["-" if w.size == 0 else f"{np.median(w):.0f}" for w in windows]
        print(f"| {name} | {s['seeds']} x {s['episodes']} | {f['greedy_success']:.2f} | {f['greedy_plain_success']:.2f} | "
              f"{f['epsilon_success']:.2f} | {fmt_stat(describe(per['greedy_steps']))} | "
              f"{fmt_stat(describe(per['greedy_step_ratio']), 2)} | {s['never_succeeded']} | {s['first_success_median']} | "
              + " | ".join(fig7) + " |")
