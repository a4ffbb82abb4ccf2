"""Each agent's mean score over a suite's tasks, on a scale from the random policy (0) to the best IQM
that any of the given suites reached on the task (1): how whole-suite candidates are compared.

Usage: python tools/suite_scores.py NAME=SUITE_DIR [NAME=SUITE_DIR ...]   (held-out tasks left out)
"""
import json
import sys
from pathlib import Path

suites = dict(arg.split("=", 1) for arg in sys.argv[1:])
rows = {name: [r for r in json.loads(Path(d, "suite.json").read_text())["rows"] if not r["held_out"]]
        for name, d in suites.items()}
best = {}
for rs in rows.values():
    for r in rs:
        best[r["task"]] = max(best.get(r["task"], r["return_iqm"]), r["return_iqm"])
for name, rs in rows.items():
    scores = {}
    for r in rs:
        span = best[r["task"]] - r["random_return"]
        scores.setdefault(r["agent"], []).append((r["return_iqm"] - r["random_return"]) / span if span > 0 else 1.0)
    print(name, " ".join(f"{agent} {sum(v) / len(v):.2f} ({len(v)} tasks)" for agent, v in scores.items()))
