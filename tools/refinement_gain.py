"""What a gym RVQ run's units add to its Q: each seed's greedy policy as learned (acting at the units'
records) against the same agent with every record moved to its command's centre (Q's choice alone, as
a plain q agent acts), on the same 20 evaluation resets.

Usage: python tools/refinement_gain.py RUN_FOLDER ENV_ID     (RUN_FOLDER: an `rvq train gym:` run of rvq)
"""
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import rvq  # noqa: F401  (registers the environments)
from rvq.agents import load_agent
from rvq.runs.gym import greedy_metrics

RESETS = list(range(10_000, 10_020))  # resets no training run of base seed 0 evaluates on

run, env_id = Path(sys.argv[1]), sys.argv[2]
seeds = json.loads((run / "summary.json").read_text())["seeds"]
env = gym.make(env_id)
both = {"records": [], "centres": []}
for seed in range(seeds):
    for name in both:
        agent = load_agent(run / "agents" / f"seed_{seed:03d}.npz", env, engine="reference")
        if name == "centres":
            agent.srrv_mu[...] = 0.0  # offsets are in units of the command's half-width: 0 is its centre
        both[name].append(greedy_metrics(env, agent, RESETS, env.spec.max_episode_steps, None)["greedy_return"])
for name, returns in both.items():
    print(f"{name:8s} mean greedy return {np.mean(returns):9.3f}  per seed", " ".join(f"{r:.3f}" for r in returns))
