"""The navigation tables of docs/reproduction.md: every agent and remedy, base seed 0, 20 seeds x 1000 episodes.

Usage: python scripts/navigation_table.py OUT_DIR  (prints one Markdown row per run)
"""
import json, sys, time
from pathlib import Path
from rvq.experiments import navigation
from rvq.experiments.navigation import NavigationConfig
from rvq.config import from_mapping, merge
from rvq.experiments.report import describe, fmt_stat

LIT = {"q_features": "cell", "reinforcement": "paper", "r_max_refresh": 0.0, "commands": 4}
RUNS = {
    "rvq": {"agent": "rvq"},
    "rvq (4 sectors)": {"agent": "rvq", "rvq": {"commands": 4}},
    "rvq-paper": {"agent": "rvq", "rvq": LIT},
    "srv": {"agent": "srv"},
    "srv-paper": {"agent": "srv", "srv": {"q_features": "cell", "reinforcement": "paper", "srv_alpha": 0.1}},
    "q4": {"agent": "q4"},
    "q4-paper": {"agent": "q4", "q": {"q_features": "cell"}},
    "q8": {"agent": "q8"},
    "rvq, reinforcement paper": {"agent": "rvq", "rvq": {"reinforcement": "paper"}},
    "rvq, reinforcement td": {"agent": "rvq", "rvq": {"reinforcement": "td"}},
    "rvq, no r_max refresh": {"agent": "rvq", "rvq": {"r_max_refresh": 0.0}},
    "rvq, r_max decay 0.05 (no refresh)": {"agent": "rvq", "rvq": {"r_max_refresh": 0.0, "r_max_decay": 0.05}},
    "rvq, Q only if moved": {"agent": "rvq", "rvq": {"q_update": "moved"}},
    "rvq, Q first 250": {"agent": "rvq", "q_first_episodes": 250},
    "rvq-paper, Q only if moved": {"agent": "rvq", "rvq": {**LIT, "q_update": "moved"}},
    "rvq-paper, Q first 250": {"agent": "rvq", "rvq": LIT, "q_first_episodes": 250},
}
if __name__ == "__main__":
    out = Path(sys.argv[1]); rows = {}
    for name, data in RUNS.items():
        cfg = from_mapping(NavigationConfig, merge({"seeds": 20, "episodes": 1000}, data))
        t = time.time()
        s = navigation.run(cfg, out / name.replace(" ", "_").replace(",", "").replace("(", "").replace(")", ""), workers=1, engine="fast", progress=False)
        f, per = s["final"], s["final_per_seed"]
        row = [name, f"{f['greedy_success']:.2f}", f"{f['greedy_plain_success']:.2f}", f"{f['epsilon_success']:.2f}",
               fmt_stat(describe(per["greedy_steps"])), fmt_stat(describe(per["greedy_path_ratio"]), 3),
               str(s["first_success_median"]), f"{time.time()-t:.1f}"]
        print("| " + " | ".join(row) + " |", flush=True)
