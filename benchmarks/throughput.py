"""Agent-steps per second, learning included, for navigation training on each engine.

    python benchmarks/throughput.py            # a table
    python benchmarks/throughput.py --json     # the same numbers as JSON
    python benchmarks/throughput.py --quick    # smaller budgets, for a smoke test

An agent-step is one environment step of a training episode with the agent's act and
update (evaluation episodes are not counted; the runs evaluate once, at their end). Rows:

- ``user loop``: what a user writes, ``gymnasium.make("rvq/Navigation-v0")`` and
  ``agent.act`` / ``agent.update`` from Python every step (rvq only);
- ``reference``: rvq.experiments.navigation.train_seed on one core;
- ``fast, 1 core``: the compiled engine, seeds one after another on one thread;
- ``fast, all cores``: the compiled engine, one thread per core.

Then an estimate of ``rvq train navigation --seeds 100 --episodes 1000`` on the fast engine
(evaluations every 50 episodes included), from a few seeds of that very run on all cores;
``--full`` runs all 100 seeds instead.

The machine is timed as it is: other processes running at the same time slow every row
down, which the load average (before the run) hints at. Each row also reports the CPU
time this process used: steps per CPU-second is what one core does when it is given to
the run, and CPU-seconds over wall-seconds shows how many cores it was given.

JSON (``--json``): an object with
    ``machine``: {``cores``: usable cores, ``load_average``: 1-minute load before the run,
                  ``python``, ``numpy``, ``numba``: versions (numba null when missing)};
    ``rows``: a list of {``agent``: "rvq" | "srv" | "q4", ``engine``: "user loop" |
              "reference" | "fast", ``workers``: threads or processes used, ``steps``:
              agent-steps timed, ``seconds``: wall-clock seconds, ``cpu_seconds``: CPU time of
              this process (all threads), ``steps_per_second``: steps / seconds,
              ``steps_per_cpu_second``: steps / cpu_seconds, ``vs_user_loop``:
              steps_per_second over the rvq user loop's};
    ``train_100_seeds``: a list of {``agent``, ``seeds_run``: seeds actually run,
              ``seconds``: their wall-clock time, ``cpu_seconds``, ``estimated_seconds``: the
              wall-clock time for 100 seeds (measured when seeds_run is 100),
              ``estimated_seconds_all_cores_free``: 100 seeds' CPU time over the cores, the
              time on an otherwise idle machine, ``workers``}.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import time

import numpy as np

from rvq import fast
from rvq.experiments.engines import train_navigation_seeds
from rvq.experiments.navigation import NavigationConfig, train_seed
from rvq.experiments.runs import available_cores

AGENTS = ("rvq", "srv", "q4")


class Timer:
    """Wall-clock and process CPU time of a block."""

    def __enter__(self) -> Timer:
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


def user_loop_rate(steps: int) -> tuple[int, Timer]:
    import gymnasium

    from rvq.agents import make_agent

    env = gymnasium.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, seed=0)
    obs, _ = env.reset(seed=0)
    with Timer() as timer:
        for _ in range(steps):
            action = agent.act(obs)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated)
            obs = next_obs
            if terminated or truncated:
                obs, _ = env.reset()
                agent.reset()
    return steps, timer


def training_config(agent: str, episodes: int) -> NavigationConfig:
    return NavigationConfig(agent=agent, episodes=episodes, eval_every=episodes)


def reference_rate(agent: str, episodes: int) -> tuple[int, Timer]:
    with Timer() as timer:
        run = train_seed(training_config(agent, episodes), 0)
    return int(run.episodes["steps"].sum()), timer


def fast_rate(agent: str, episodes: int, seeds: int, workers: int) -> tuple[int, Timer]:
    cfg = training_config(agent, episodes)
    train_navigation_seeds(cfg, [0], engine="fast", workers=1)  # compile or load before timing
    with Timer() as timer:
        runs = train_navigation_seeds(cfg, range(seeds), engine="fast", workers=workers)
    return sum(int(r.episodes["steps"].sum()) for r in runs), timer


def train_100_seeds(agent: str, seeds: int) -> dict:
    cfg = dataclasses.replace(NavigationConfig(agent=agent, episodes=1000), seeds=100)
    with Timer() as timer:
        train_navigation_seeds(cfg, range(seeds), engine="fast", workers=0)
    cores = available_cores()
    return {"agent": agent, "seeds_run": seeds, "seconds": timer.wall, "cpu_seconds": timer.cpu,
            "estimated_seconds": timer.wall * 100 / seeds,
            "estimated_seconds_all_cores_free": timer.cpu * 100 / seeds / cores, "workers": cores}


def run(quick: bool, full: bool) -> dict:
    cores = available_cores()
    machine = {"cores": cores, "load_average": os.getloadavg()[0], "python": platform.python_version(),
               "numpy": np.__version__, "numba": None}
    rows = []

    def add(agent: str, engine: str, workers: int, steps: int, timer: Timer) -> None:
        rows.append({"agent": agent, "engine": engine, "workers": workers, "steps": steps, "seconds": timer.wall,
                     "cpu_seconds": timer.cpu, "steps_per_second": steps / timer.wall,
                     "steps_per_cpu_second": steps / timer.cpu})

    add("rvq", "user loop", 1, *user_loop_rate(3_000 if quick else 20_000))
    for agent in AGENTS:
        add(agent, "reference", 1, *reference_rate(agent, 10 if quick else 60))
        if fast.available():
            episodes, seeds = (200, 2) if quick else (4000, 4 * cores)
            add(agent, "fast", 1, *fast_rate(agent, episodes, seeds, 1))
            add(agent, "fast", cores, *fast_rate(agent, episodes, seeds, cores))
    user = rows[0]["steps_per_second"]
    for row in rows:
        row["vs_user_loop"] = row["steps_per_second"] / user
    estimates = []
    if fast.available():
        import numba

        machine["numba"] = numba.__version__
        seeds = 100 if full else (2 * cores if quick else 8 * cores)
        estimates = [train_100_seeds(agent, seeds) for agent in ("rvq", "srv", "q4", "q8")]
    return {"machine": machine, "rows": rows, "train_100_seeds": estimates}


def print_table(result: dict) -> None:
    m = result["machine"]
    print(f"{m['cores']} cores, load average {m['load_average']:.2f}, python {m['python']}, numpy {m['numpy']}, "
          f"numba {m['numba'] or 'not installed'}")
    print(f"{'agent':6} {'engine':10} {'workers':>7} {'agent-steps':>12} {'wall s':>7} {'cpu s':>7} "
          f"{'steps/s':>12} {'steps/cpu-s':>12} {'x user':>8}")
    for r in result["rows"]:
        print(f"{r['agent']:6} {r['engine']:10} {r['workers']:>7} {r['steps']:>12,} {r['seconds']:>7.2f} "
              f"{r['cpu_seconds']:>7.2f} {r['steps_per_second']:>12,.0f} {r['steps_per_cpu_second']:>12,.0f} "
              f"{r['vs_user_loop']:>8.1f}")
    for e in result["train_100_seeds"]:
        how = "measured" if e["seeds_run"] == 100 else f"from {e['seeds_run']} seeds"
        print(f"rvq train navigation --agent {e['agent']} --seeds 100 --episodes 1000 (fast, {e['workers']} cores): "
              f"{e['estimated_seconds']:.1f} s ({how}); {e['estimated_seconds_all_cores_free']:.1f} s with the "
              f"cores to itself")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--quick", action="store_true", help="small budgets (a smoke test, noisy numbers)")
    parser.add_argument("--full", action="store_true", help="run all 100 seeds for the training-time row")
    args = parser.parse_args()
    result = run(args.quick, args.full)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_table(result)


if __name__ == "__main__":
    main()
