"""What a gym RVQ run's units add to its Q: each seed's greedy policy as learned (acting at the units'
records) against the same agent with every record moved to its command's centre (Q's choice alone, as
a plain q agent acts), on the same 20 evaluation resets. An agent with the centre gate (``centre_rate`` > 0)
acts as learned through its gate, and is also played with the gate held open (every record taken, as without
the gate); the share of its units, among those tried at both the centre and the record, whose record's mean
beats the centre's is printed too.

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
gated = load_agent(run / "agents" / "seed_000.npz", env, engine="reference").config.centre_rate > 0
both = {"records": [], "open": [], "centres": []} if gated else {"records": [], "centres": []}
opened = []
for seed in range(seeds):
    for name in both:
        agent = load_agent(run / "agents" / f"seed_{seed:03d}.npz", env, engine="reference")
        if name == "centres":
            agent.srrv_mu[...] = 0.0  # offsets are in units of the command's half-width: 0 is its centre
        if name == "open":
            agent.srrv_gate[..., 0], agent.srrv_gate[..., 1] = 0.0, 1.0  # every record beats its centre
        both[name].append(greedy_metrics(env, agent, RESETS, env.spec.max_episode_steps, None)["greedy_return"])
        if name == "records" and agent.config.centre_rate > 0:
            gate = agent.srrv_gate
            tried = np.isfinite(gate[..., 0]) & np.isfinite(gate[..., 1])
            opened.append((tried & (gate[..., 1] > gate[..., 0])).sum() / max(tried.sum(), 1))
if opened:
    print(f"record beats centre in {np.mean(opened):.2f} of the units tried at both (mean over seeds)")
for name, returns in both.items():
    print(f"{name:8s} mean greedy return {np.mean(returns):9.3f}  per seed", " ".join(f"{r:.3f}" for r in returns))
