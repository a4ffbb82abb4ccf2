"""The prototype of rvq.record_step (issue 13, item 3), kept because docs/reproduction.md quotes its runs: an SRRV record that moves part of the way to a better trial.

Usage: python scripts/nav_soft_record.py ETA BASE_SEED SEEDS OUT [--set KEY=VALUE ...]

Eq. (22)'s phase 1 sets mu <- a and r_max <- r_s on any trial better than the record, so under a
noisy reinforcement the record jumps to the luckiest trial. Here a better trial moves them by ETA:
mu <- mu + ETA (a - mu), r_max <- r_max + ETA (r_s - r_max) (ETA = 1 is the paper's rule; v as eq. 22).
Runs `rvq train navigation`'s reference engine in this process with rvq.units.learner's srrv_learn
replaced (interpreted: about 5 s a seed), and writes an ordinary run folder OUT for scripts/nav_rows.py.
"""

import math
import sys
from pathlib import Path

from rvq.config import from_mapping
from rvq.experiments import navigation
from rvq.units import learner


def soft_learn(eta):
    def srrv_learn(mu, v, r_max, action, r, alpha, beta, r_max_decay, r_max_refresh):
        d = action.shape[0]
        if r_max == -math.inf:
            for j in range(d):
                mu[j] = action[j]
            return r
        gap = abs(r - r_max)
        if r > r_max:
            for j in range(d):
                v[j] += alpha * gap - beta * abs(action[j] - mu[j])
                mu[j] += eta * (action[j] - mu[j])
            return r_max + eta * (r - r_max)
        distance = 0.0
        for j in range(d):
            v[j] += alpha * gap
            distance = max(distance, abs(action[j] - mu[j]))
        if r_max_refresh > 0.0 and distance <= r_max_refresh:
            return r
        return r_max - r_max_decay * (r_max - r)
    return srrv_learn


if __name__ == "__main__":
    eta, base, seeds, out = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), Path(sys.argv[4])
    sets = {}
    rest = sys.argv[5:]
    while rest:
        assert rest[0] == "--set"
        key, value = rest[1].split("=", 1)
        sets[key] = value
        rest = rest[2:]
    learner.srrv_learn = soft_learn(eta)
    data = {"seeds": seeds, "base_seed": base}
    for key, value in sets.items():
        node = data
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = float(value)
    cfg = from_mapping(navigation.NavigationConfig, data)
    navigation.run(cfg, out, workers=1, engine="reference", progress=False, overwrite=True)
    print(out)
