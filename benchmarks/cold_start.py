"""What a user waits for on a cold cache: from building an agent to its first act, and to compiled speed.

    python benchmarks/cold_start.py                # the single agent and a batch
    python benchmarks/cold_start.py --case batch --seconds 60

Each case runs twice, each time in a fresh process with ``NUMBA_CACHE_DIR`` set to one new,
empty temporary directory: first cold (nothing cached: whatever compiles, compiles now), then
warm (the same directory, now filled), whose median step cost is what a step costs at compiled
speed. A run builds the agent with ``make_agent(..., engine="auto")`` and steps a training loop
(act, env step, update) for ``--seconds`` after its first act returns. It prints, from the
start of the agent's construction:

- ``first act``: when the first ``agent.act`` returned;
- ``compiled speed``: when the loop's step cost first stayed within ``--tolerance`` of the warm
  median for ten blocks of steps in a row (a design that starts on the readable steps and
  switches to the compiled ones reaches it later than its first act; one that compiles before
  the first act, at about the same time).

``single``: one agent on ``gymnasium.make("rvq/Navigation-v0")``, a step per observation;
``batch``: one batched agent on the native navigation vector env of 256 sub-envs
(``rvq.bench.vector_agent_start``'s), a step per batch.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

BLOCK = {"single": 1000, "batch": 20}
"""Steps per timed block: each block's cost is its wall time over its steps."""
HELD = 10
"""Blocks in a row within the tolerance that count as compiled speed."""


def child(case: str, seconds: float) -> dict:
    """Build the agent, step it for ``seconds`` after the first act; the times, from construction on."""
    import gymnasium
    import numpy as np

    from rvq.agents import make_agent
    from rvq.experiments.navigation import NavigationConfig

    batch = case == "batch"
    if batch:
        env = gymnasium.make_vec("rvq/Navigation-v0", num_envs=256, vectorization_mode="vector_entry_point",
                                 infos=False)
        space, action_space = env.single_observation_space, env.single_action_space
    else:
        env = gymnasium.make("rvq/Navigation-v0")
        space, action_space = env.observation_space, env.action_space
    obs, _ = env.reset(seed=0)
    started = time.perf_counter()
    agent = make_agent("rvq", space, action_space, NavigationConfig().rvq, seed=0, engine="auto")
    built = time.perf_counter() - started
    action = agent.act(obs)
    first_act = time.perf_counter() - started
    learn = np.ones(256, dtype=bool)
    ends, block, until = [], BLOCK[case], time.perf_counter() + seconds
    while time.perf_counter() < until:
        for _ in range(block):
            next_obs, reward, terminated, truncated, _ = env.step(action)
            if batch:
                agent.update(obs, action, reward, next_obs, terminated, truncated, learn=learn)
                learn = ~(terminated | truncated)
            else:
                agent.update(obs, action, reward, next_obs, terminated, truncated)
                if terminated or truncated:
                    next_obs, _ = env.reset()
                    agent.reset()
            obs = next_obs
            action = agent.act(obs)
        ends.append(time.perf_counter() - started)
    env.close()
    return {"built": built, "first_act": first_act, "block": block, "block_ends": ends}


def compiled_speed_at(cold: dict, warm_cost: float, tolerance: float) -> float | None:
    """The time at which ``cold``'s block cost first stayed within ``tolerance`` of ``warm_cost``."""
    ends = [cold["first_act"], *cold["block_ends"]]
    costs = [(b - a) / cold["block"] for a, b in zip(ends, ends[1:])]
    for i in range(len(costs) - HELD + 1):
        if all(c <= warm_cost * (1 + tolerance) for c in costs[i:i + HELD]):
            return ends[i]
    return None


def run(case: str, seconds: float, cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, __file__, "--child", case, "--seconds", str(seconds)], env=env,
                         stdout=subprocess.PIPE, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=("single", "batch", "both"), default="both")
    parser.add_argument("--seconds", type=float, default=10.0, help="the loop's length after the first act")
    parser.add_argument("--tolerance", type=float, default=0.25, help="how far above the warm cost still counts")
    parser.add_argument("--child", choices=("single", "batch"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.seconds)))
        return
    for case in ("single", "batch") if args.case == "both" else (args.case,):
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory(prefix="rvq_cold_start_") as cache:
            cold = run(case, args.seconds, cache)
            warm = run(case, args.seconds, cache)
        block_costs = sorted((b - a) / warm["block"] for a, b in zip(warm["block_ends"], warm["block_ends"][1:]))
        warm_cost = block_costs[len(block_costs) // 2]
        reached = compiled_speed_at(cold, warm_cost, args.tolerance)
        speed = f"{reached:.1f} s" if reached is not None else f"not within {args.seconds:.0f} s of the first act"
        print(f"{case}: built in {cold['built']:.2f} s, first act at {cold['first_act']:.2f} s, compiled speed at "
              f"{speed} ({warm_cost * 1e6:.1f} us a step warm; warm run's first act at {warm['first_act']:.2f} s; "
              f"load average {load:.1f})", flush=True)


if __name__ == "__main__":
    main()
