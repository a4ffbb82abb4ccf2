"""What a user waits for on a cold cache: from building an agent to its first act, and to compiled speed.

    taskset -c 1 python benchmarks/cold_start.py                # the single agent and a batch
    python benchmarks/cold_start.py --case batch --compile here  # compiling in the process, as engine fast does

Each case runs twice, each time in a fresh process with ``NUMBA_CACHE_DIR`` set to one new,
empty temporary directory: first cold (nothing cached), then warm (the same directory, now
filled, after any compiling process the cold run started has ended), whose median step cost
is what a step costs at compiled speed. A run builds the agent with ``make_agent(...,
engine="auto")`` and steps a training loop (act, env step, update) until ``--after`` seconds
after it runs its compiled steps (``agent.compiling`` turned False), or ``--seconds`` after its
first act. ``--compile background`` (the default) leaves the background compile on
(rvq.agents.background_compile); ``here`` sets ``RVQ_BACKGROUND_COMPILE=0``, so the first act
compiles. It prints, from the start of the agent's construction:

- ``first act``: when the first ``agent.act`` returned;
- ``compiled at``: when the agent was first seen on its compiled steps (checked after each block);
- ``compiled speed``: when the loop's step cost first stayed within ``--tolerance`` of the warm
  median for ten blocks of steps in a row;
- steps per second before the switch (the readable steps, the compile running beside them)
  and after it.

``single``: one agent on ``gymnasium.make("rvq/Navigation-v0")``, a step per observation;
``batch``: one batched agent on the native navigation vector env of 256 sub-envs
(``rvq.experiments.bench.vector_agent_start``'s), a step per batch.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BLOCK = {"single": 1000, "batch": 20}
"""Steps per timed block: each block's cost is its wall time over its steps."""
BLOCK_STEPS = {"single": 1, "batch": 256}
"""Agent-steps in one loop step: a batch is 256 streams' steps."""
HELD = 10
"""Blocks in a row within the tolerance that count as compiled speed."""


def child(case: str, seconds: float, after: float) -> dict:
    """Build the agent, step it until ``after`` seconds on its compiled steps (at most ``seconds`` after the
    first act); the times, from construction on."""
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
    compiled = None if agent.compiling else first_act
    learn = np.ones(256, dtype=bool)
    ends, block, until = [], BLOCK[case], time.perf_counter() + seconds
    while time.perf_counter() < min(until, started + (compiled if compiled is not None else seconds) + after):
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
        if compiled is None and not agent.compiling:
            compiled = ends[-1]
    env.close()
    return {"built": built, "first_act": first_act, "compiled": compiled, "block": block, "block_ends": ends}


def rates(run: dict) -> tuple[float | None, float | None]:
    """Steps per second before the agent ran compiled (from its first act) and after (to the end)."""
    ends, block, switched = [run["first_act"], *run["block_ends"]], run["block"], run["compiled"]
    before = [b for b in ends[1:] if switched is None or b <= switched]
    after = [b for b in ends[1:] if switched is not None and b > switched]

    def rate(blocks, start):
        return len(blocks) * block / (blocks[-1] - start) if blocks else None

    return rate(before, ends[0]), rate(after, switched)


def compiled_speed_at(cold: dict, warm_cost: float, tolerance: float) -> float | None:
    """The time at which ``cold``'s block cost first stayed within ``tolerance`` of ``warm_cost``."""
    ends = [cold["first_act"], *cold["block_ends"]]
    costs = [(b - a) / cold["block"] for a, b in zip(ends, ends[1:])]
    for i in range(len(costs) - HELD + 1):
        if all(c <= warm_cost * (1 + tolerance) for c in costs[i:i + HELD]):
            return ends[i]
    return None


def run(case: str, seconds: float, after: float, cache: str, compile_here: bool) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "RVQ_BACKGROUND_COMPILE": "0" if compile_here else "1"}
    out = subprocess.run([sys.executable, __file__, "--child", case, "--seconds", str(seconds), "--after", str(after)],
                         env=env, stdout=subprocess.PIPE, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])


def wait_for_compiles(cache: str) -> float:
    """Wait until no compiling process holds a lock under ``cache``; the seconds waited."""
    from rvq.agents.background_compile import taken

    started = time.perf_counter()
    while any(taken(lock) for lock in Path(cache).rglob("compiling-*.lock")):
        time.sleep(1.0)
    return time.perf_counter() - started


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=("single", "batch", "both"), default="both")
    parser.add_argument("--seconds", type=float, default=600.0, help="the loop's longest run after the first act")
    parser.add_argument("--after", type=float, default=10.0, help="the loop's run once the agent runs compiled")
    parser.add_argument("--compile", choices=("background", "here"), default="background",
                        help="the background compile on, or off (the first act compiles)")
    parser.add_argument("--tolerance", type=float, default=0.25, help="how far above the warm cost still counts")
    parser.add_argument("--child", choices=("single", "batch"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.seconds, args.after)))
        return
    for case in ("single", "batch") if args.case == "both" else (args.case,):
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory(prefix="rvq_cold_start_") as cache:
            cold = run(case, args.seconds, args.after, cache, args.compile == "here")
            waited = wait_for_compiles(cache)
            warm = run(case, args.seconds, args.after, cache, args.compile == "here")
        block_costs = sorted((b - a) / warm["block"] for a, b in zip(warm["block_ends"], warm["block_ends"][1:]))
        warm_cost = block_costs[len(block_costs) // 2]
        reached = compiled_speed_at(cold, warm_cost, args.tolerance)
        speed = f"{reached:.1f} s" if reached is not None else "not reached"
        switched = f"{cold['compiled']:.1f} s" if cold["compiled"] is not None else "never"
        before, after = rates(cold)
        per_second = " / ".join("-" if r is None else f"{r * BLOCK_STEPS[case]:,.0f}" for r in (before, after))
        print(f"{case} ({args.compile}): built in {cold['built']:.2f} s, first act at {cold['first_act']:.2f} s, "
              f"compiled at {switched}, compiled speed at {speed}; agent-steps/s before / after the switch "
              f"{per_second}, warm {BLOCK_STEPS[case] / warm_cost:,.0f} ({warm_cost * 1e6:.1f} us a step; warm "
              f"run's first act at {warm['first_act']:.2f} s; waited {waited:.0f} s for the compile after the cold "
              f"run; load average {load:.1f})", flush=True)


if __name__ == "__main__":
    main()
