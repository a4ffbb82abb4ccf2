"""How RVQ's greedy headings differ from fixed commands' along the greedy path.

Usage: python tools/nav_greedy_headings.py FOLDER [FOLDER ...]   (``rvq train navigation`` folders, default layout)

Replays each seed's saved agent greedily (plain, no unstick aid) and, for every move, compares
its heading with the direction of the shortest way to the goal from where it stands (over the
box's top corners, the unique shortest way on the default layout: straight to (400, 380) left of
the box, east along its top, then straight to the goal region's nearest point). Prints the
median over seeds of: greedy steps, the mean |heading error| (degrees), the share of moves more
than 10 degrees off; and, for RVQ, the units the greedy moves used: sigma, |mu| (the offset
from the sector's centre, in half-widths) and the share of records at a sector's edge
(|mu| >= 0.99), which a clipped draw piles up.
"""

import math
import sys
from pathlib import Path

import numpy as np

from rvq.agents.checked import load_run_agent
from rvq.experiments.navigation import greedy_trace
from rvq.units.srrv import srrv_sigma


def ideal_heading(x, y):
    if x < 400 and y < 380:
        return math.atan2(380 - y, 400 - x)
    if x < 480:
        return 0.0
    tx, ty = 800.0, min(max(y, 200.0), 300.0)
    return math.atan2(ty - y, tx - x)


def main(folder: Path) -> None:
    steps, errors, off10, sigmas, mus, edges = [], [], [], [], [], []
    for f in sorted((folder / "agents").glob("seed_*.npz")):
        seed = int(f.stem.split("_")[1])
        trace, ok, n, cfg = greedy_trace(folder, seed)
        kind, acfg = cfg.agent_kind_and_config()
        agent = load_run_agent(f, kind=kind, role="robot", config=acfg, obs_dims=2, act_dims=1, engine="reference")
        err, sig, mu = [], [], []
        for (x0, y0), (x1, y1) in zip(trace[:-1], trace[1:]):
            if (x0, y0) == (x1, y1):
                continue
            e = math.atan2(y1 - y0, x1 - x0) - ideal_heading(x0, y0)
            err.append(abs(math.degrees((e + math.pi) % (2 * math.pi) - math.pi)))
            if kind == "rvq":
                obs = np.array([x0 / 450.0 - 1.0, y0 / 250.0 - 1.0])
                home, idx, w = agent.fcmac.encode(obs)
                c = int(np.argmax((w[:, None] * agent.q[idx]).sum(0)))
                sig.append(srrv_sigma(float(agent.srrv_v[home, c, 0])))
                mu.append(abs(float(agent.srrv_mu[home, c, 0])))
        steps.append(n if ok else math.nan)
        errors.append(np.mean(err))
        off10.append(np.mean(np.array(err) > 10))
        if sig:
            sigmas.append(np.median(sig)); mus.append(np.median(mu)); edges.append(np.mean(np.array(mu) >= 0.99))
    out = (f"{folder}: greedy steps median {np.nanmedian(steps):.1f}, |heading error| {np.median(errors):.1f} deg, "
           f"moves > 10 deg off {np.median(off10):.2f}")
    if sigmas:
        out += f"; units used: sigma {np.median(sigmas):.2f}, |mu| {np.median(mus):.2f}, at an edge {np.median(edges):.2f}"
    print(out)


if __name__ == "__main__":
    for a in sys.argv[1:]:
        main(Path(a))
