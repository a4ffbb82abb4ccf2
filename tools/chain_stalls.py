"""Where the plain greedy teams of `rvq train bar --robots N` folders stop.

Usage: python tools/chain_stalls.py FOLDER [FOLDER ...]

Replays every seed's saved team greedily without the unstick aid (rvq.experiments.bar.greedy_team_trace)
and counts, over the teams that do not finish, where the trial ended: the master past the wall, the
master in the goal region, how many robots were past the wall, and whether the team stood at a fixed
point (every move undone, the same positions to the end) for the last half of the trial.
"""

import sys
from pathlib import Path

from rvq.config import from_mapping, load_toml
from rvq.envs.bar_layouts import load_bar_layout
from rvq.experiments.bar import BarConfig, greedy_team_trace

if __name__ == "__main__":
    for folder in map(Path, sys.argv[1:]):
        cfg = from_mapping(BarConfig, load_toml(folder / "config.toml"))
        layout = load_bar_layout(cfg.env.layout)
        goal, finish = layout.goal, layout.finish_x
        gate = layout.gate
        failed = master_past = master_gate = master_goal = frozen = 0
        past_counts = []
        for seed in range(cfg.seeds):
            trace, stats, _ = greedy_team_trace(folder, seed)
            if stats.success:
                continue
            failed += 1
            last = trace[-1]
            (mx, my) = last[0]
            master_past += mx > finish
            master_gate += gate.x0 <= mx <= gate.x1 and gate.y0 <= my <= gate.y1
            master_goal += goal.x0 <= mx <= goal.x1 and goal.y0 <= my <= goal.y1
            past_counts.append(sum(x > finish for x, _ in last))
            frozen += all(points == last for points in trace[len(trace) // 2:])
        print(f"{folder.name}: {cfg.env.n_robots} robots, {failed} of {cfg.seeds} teams fail plain greedy; of those, "
              f"master in the gate {master_gate}, past the wall {master_past}, in the goal {master_goal}, robots past the wall "
              f"{sorted(past_counts)}, at a fixed point for the last half {frozen}")
