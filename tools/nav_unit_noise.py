"""What an SRRV record of a navigation RVQ agent measures: the heading, or where in the cell it was tried.

Usage: python tools/nav_unit_noise.py FOLDER   (a ``rvq train navigation --agent rvq`` folder, default layout)

For every unit (home cell, greedy command) that a seed's plain greedy path uses, takes the
path's positions in that cell, jitters each by up to +-30 units (positions staying in the same
home cell), and evaluates the unit's reinforcement, the advantage r_s = r + gamma V(x') - V(x)
with the final Q, over 21 offsets across the sector (-1 .. 1 half-widths). Prints, median over
units: the spread of r_s across offsets (std over offsets of its mean over positions: what the
record should learn) against its spread across positions at one offset (the noise a single
trial carries), |mu - the offset of the best mean r_s| in half-widths, and the record's r_max minus
the mean r_s of its own offset mu (how far the record overstates what its action earns).
"""

import math
import sys
from pathlib import Path

import numpy as np

from rvq.agents.checked import load_run_agent
from rvq.envs.navigation import step_robot
from rvq.experiments.navigation import greedy_trace


def main(folder: Path) -> None:
    rng = np.random.default_rng(0)
    heading_spread, position_spread, record_gap, optimism = [], [], [], []
    for f in sorted((folder / "agents").glob("seed_*.npz")):
        seed = int(f.stem.split("_")[1])
        trace, ok, n, cfg = greedy_trace(folder, seed)
        kind, acfg = cfg.agent_kind_and_config()
        agent = load_run_agent(f, kind=kind, role="robot", config=acfg, obs_dims=2, act_dims=1, engine="reference")
        env = cfg.env.make()
        world = env.unwrapped.world()
        gamma = acfg.gamma

        def encode(x, y):
            return agent.fcmac.encode(np.array([x / 450.0 - 1.0, y / 250.0 - 1.0]))

        def value(idx, w):
            return float((w * agent.q[idx].max(1)).sum())

        units = {}
        for x, y in trace[:-1]:
            home, idx, w = encode(x, y)
            c = int(np.argmax((w[:, None] * agent.q[idx]).sum(0)))
            units.setdefault((home, c), []).append((x, y))
        centres = agent.commands.centres[:, 0]
        half = agent.commands.half_widths[:, 0]
        offsets = np.linspace(-1, 1, 21)
        for (home, c), points in units.items():
            grid, at_mu = [], []
            mu = float(agent.srrv_mu[home, c, 0])
            for x, y in points:
                for _ in range(6):
                    px, py = x + rng.uniform(-30, 30), y + rng.uniform(-30, 30)
                    h2, idx, w = encode(px, py)
                    if h2 != home:
                        continue
                    v_here, row = value(idx, w), []
                    for o in offsets:
                        frac = centres[c] + o * half[c]
                        frac = (frac + 1.0) % 2.0 - 1.0
                        nx, ny, r, term, bumped, _ = step_robot(world, rng, px, py, frac)
                        _, i2, w2 = encode(nx, ny)
                        row.append(r + (0.0 if term else gamma * value(i2, w2)) - v_here)
                    grid.append(row)
                    frac = (centres[c] + mu * half[c] + 1.0) % 2.0 - 1.0
                    nx, ny, r, term, bumped, _ = step_robot(world, rng, px, py, frac)
                    _, i2, w2 = encode(nx, ny)
                    at_mu.append(r + (0.0 if term else gamma * value(i2, w2)) - v_here)
            if len(grid) < 3:
                continue
            g = np.array(grid)
            mean = g.mean(0)
            heading_spread.append(mean.std())
            position_spread.append(g.std(0).mean())
            record_gap.append(abs(mu - offsets[int(np.argmax(mean))]))
            optimism.append(float(agent.srrv_r_max[home, c]) - float(np.mean(at_mu)))
    print(f"{folder}: {len(heading_spread)} units; r_s spread across offsets {np.median(heading_spread):.4f}, "
          f"across positions {np.median(position_spread):.4f}; |mu - best offset| {np.median(record_gap):.2f} half-widths; "
          f"r_max - mean r_s at mu {np.median(optimism):.4f}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
