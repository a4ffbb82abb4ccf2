"""The default paper runs whose results are pinned, and their fingerprints.

Each task's record is one default seed's run, as the command beside it makes it: a SHA-256 of
its ``episodes.csv`` and ``checkpoints.csv`` and of every array of every saved agent (names,
dtypes, shapes and bytes, so the zip's own metadata does not count). ``golden_records.json`` holds
them; ``python tests/golden_runs.py`` rewrites it from the code as it is. Do that only for a
change that is meant to alter the default results, and say why in its commit.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

RECORDS = Path(__file__).with_name("golden_records.json")

COMMANDS = {
    "navigation": ["train", "navigation", "--seeds", "1"],
    "bar": ["train", "bar", "--seeds", "1"],
}
"""``rvq ...`` with its defaults but for one seed; funcmax is fingerprinted from its library call."""


def array_digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_folder(task: str, out: Path) -> dict[str, str]:
    from rvq.agents.agent_file import read_agent_file
    from rvq.cli.main import main

    if main([*COMMANDS[task], "--no-progress", "--out", str(out)]) != 0:
        raise RuntimeError(f"rvq {' '.join(COMMANDS[task])} failed")
    record = {name: file_digest(out / name) for name in ("episodes.csv", "checkpoints.csv")}
    for agent in sorted((out / "agents").iterdir()):
        record[f"agents/{agent.name}"] = array_digest(read_agent_file(agent)[1])
    return record


def funcmax() -> dict[str, str]:
    from rvq.experiments.funcmax import FuncMaxConfig, run

    result = run(FuncMaxConfig(seeds=1))
    return {"means": array_digest({"means": result.means})}


def fingerprints(task: str) -> dict[str, str]:
    if task == "funcmax":
        return funcmax()
    with tempfile.TemporaryDirectory() as tmp:
        return run_folder(task, Path(tmp) / task)


TASKS = (*COMMANDS, "funcmax")


def main() -> int:
    records = {task: {"command": "rvq " + " ".join(COMMANDS[task]) if task in COMMANDS
                      else "rvq.experiments.funcmax.run(FuncMaxConfig(seeds=1))",
                      "sha256": fingerprints(task)} for task in TASKS}
    RECORDS.write_text(json.dumps(records, indent=2) + "\n")
    print(f"wrote {RECORDS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
