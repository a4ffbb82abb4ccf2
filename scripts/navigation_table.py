"""The navigation tables of docs/reproduction.md: every agent and remedy, base seed 0, 20 seeds x 1000 episodes.

The runs are rvq reproduce's own (rvq.experiments.reproduce.NAVIGATION_RUNS and NAVIGATION_REMEDIES).
Usage: python scripts/navigation_table.py OUT_DIR  (prints one Markdown row per run)
"""

import sys
import time
from pathlib import Path

from rvq.config import from_mapping
from rvq.experiments import navigation
from rvq.experiments.navigation import NavigationConfig
from rvq.experiments.reproduce import ReproduceConfig, folder_name, navigation_runs
from rvq.report.document import describe, fmt_stat

if __name__ == "__main__":
    out = Path(sys.argv[1])
    for name, data in navigation_runs(ReproduceConfig()).items():
        cfg = from_mapping(NavigationConfig, data)
        started = time.time()
        s = navigation.run(cfg, out / folder_name(name), workers=1, engine="fast", progress=False)
        f, per = s["final"], s["final_per_seed"]
        row = [name, f"{f['greedy_success']:.2f}", f"{f['greedy_plain_success']:.2f}", f"{f['epsilon_success']:.2f}",
               fmt_stat(describe(per["greedy_steps"])), fmt_stat(describe(per["greedy_path_ratio"]), 3),
               str(s["first_success_median"]), f"{time.time() - started:.1f} s"]
        print("| " + " | ".join(row) + " |", flush=True)
