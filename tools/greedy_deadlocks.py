"""Where and why the plain greedy teams of a `rvq train bar` folder stop.

Usage: python tools/greedy_deadlocks.py FOLDER

Replays every seed's saved team greedily without the unstick aid and, for each team that
does not reach the goal, prints how it stopped (a fixed point: both robots' moves undone
every step, or a cycle of N states), the bar fault, the bar length, and at the fixed point
the slave headings (every 15 degrees) that would pass with the master's greedy move, and
both robots' Q rows there.
"""

import collections
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from rvq.config import from_mapping, load_toml
from rvq.envs.bar_carry import MASTER, SLAVE
from rvq.envs.bar_rules import bar_transition
from rvq.experiments.bar import BarConfig, load_team


def replay(cfg, folder, seed):
    env = cfg.env.make()
    master, slave = load_team(folder, cfg, seed, engine="reference")
    for agent in (master, slave):
        agent.config = dataclasses.replace(agent.config, greedy_unstick=False)
    env.reset(seed=0)
    obs, infos = env.reset()
    master.reset()
    slave.reset()
    states = []
    for _ in range(cfg.env.max_cycles):
        am, asl = master.greedy(obs[MASTER]), slave.greedy(obs[SLAVE])
        nobs, _, term, trunc, infos = env.step({MASTER: am, SLAVE: asl})
        states.append((tuple(infos[MASTER]["position"]), tuple(infos[SLAVE]["position"]), infos[MASTER]["violation"]))
        if term[MASTER]:
            return None
        if trunc[MASTER]:
            break
        last = (obs, am, asl)
        obs = nobs
    return env, master, slave, states, last


def q_row(agent, obs):
    _, idx, w = agent.fcmac.encode(np.asarray(obs, dtype=np.float64))
    return (w[:, None] * agent.q[idx]).sum(0)


def main(folder: Path) -> None:
    cfg = from_mapping(BarConfig, load_toml(folder / "config.toml"))
    kinds = collections.Counter()
    np.set_printoptions(precision=3, suppress=True, linewidth=160)
    for seed in range(cfg.seeds):
        out = replay(cfg, folder, seed)
        if out is None:
            kinds["reached the goal"] += 1
            continue
        env, master, slave, states, (obs, am, asl) = out
        tail = states[-50:]
        distinct = len({s[:2] for s in tail})
        (mx, my), (sx, sy), fault = tail[-1]
        kind = f"fixed point, {fault}" if distinct == 1 else f"cycle of {distinct} states"
        kinds[kind.split(",")[0] if distinct > 1 else kind] += 1
        print(f"seed {seed}: {kind}; master ({mx:.0f}, {my:.0f}), slave ({sx:.0f}, {sy:.0f}), "
              f"bar {math.hypot(mx - sx, my - sy):.0f}")
        if distinct == 1:
            w = env.world()
            f = w.field
            passing = [deg for deg in range(0, 360, 15)
                       if bar_transition(mx, my, sx, sy, float(am[0]) * math.pi, math.radians(deg), w.master_step,
                                         w.slave_step, w.bar_min, w.bar_max, f[0], f[1], f[2], f[3], w.obstacles)[4] == 0]
            print(f"    greedy headings: master {float(am[0]) * 180:.0f}, slave {float(asl[0]) * 180:.0f} degrees; "
                  f"slave headings passing with the master's move: {passing or 'none'}")
            print(f"    Q rows: master {q_row(master, obs[MASTER])}, slave {q_row(slave, obs[SLAVE])}")
    print(dict(kinds))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
