"""Greedy success of a drawn-gate bar run's saved teams on many gates: held-out against trained-on.

Usage: python tools/gate_eval.py FOLDER [--gates N]

For every seed's saved team (``rvq train bar`` with ``env.gate_y_held_out``), N greedy trials
on gates drawn from the held-out band and N on gates drawn as in training, each with the
unstick aid off (plain, the policy as learned) and on. The gates come from the environment's
own draw, seeded with 10_000 + seed, so every team meets the same gates.
"""

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from rvq.config import from_mapping, load_toml
from rvq.experiments.bar import BarConfig, load_team
from rvq.runs.bar import run_trial

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("folder", type=Path)
    parser.add_argument("--gates", type=int, default=10)
    args = parser.parse_args()
    cfg = from_mapping(BarConfig, load_toml(args.folder / "config.toml"))
    results = {}
    for draw in ("held_out", "train"):
        for unstick in (False, True):
            wins = []
            for seed in range(cfg.seeds):
                master, slave = load_team(args.folder, cfg, seed)
                for agent in (master, slave):
                    agent.config = dataclasses.replace(agent.config, greedy_unstick=unstick)
                env = cfg.env.make(gate_draw=draw)
                env.reset(seed=10_000 + seed)
                wins.append(np.mean([run_trial(env, master, slave, mode="greedy", max_cycles=cfg.env.max_cycles).success
                                     for _ in range(args.gates)]))
            results[(draw, unstick)] = wins
            print(f"{draw:8s} unstick={unstick!s:5s}: success {np.mean(wins):.3f} over {cfg.seeds} seeds x "
                  f"{args.gates} gates; seeds passing every gate {sum(w == 1.0 for w in wins)}, none {sum(w == 0.0 for w in wins)}")
