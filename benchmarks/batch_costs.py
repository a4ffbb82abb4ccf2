"""Where the batched row's time goes, and how it compares with the fast engine in one process.

    python benchmarks/batch_costs.py            # the breakdown, then the two rates
    python benchmarks/batch_costs.py --rates    # the two rates only (an A/B sample)

The breakdown drives ``rvq bench``'s batched row (the native navigation vector env of 256
robots and one batched rvq agent, rvq.experiments.bench.navigation_vector_agent) and times, with
``time.process_time``, each call of the Python loop: ``agent.act``, ``env.step``,
``agent.update`` and the loop's own glue, in microseconds per batch (three repeats of 2,000
batches). The rates are agent-steps per CPU-second of the fast engine on one core
(rvq.experiments.bench.navigation_fast, two seeds of 2,000 episodes) and of the batched row, one
after the other in this process, and their ratio (the aim: at least 2/3).
On a shared machine compare versions by alternating runs of this script.
"""

from __future__ import annotations

import sys
import time


def breakdown(num_envs: int = 256, steps: int = 2_000, repeats: int = 3) -> list[dict[str, float]]:
    from rvq.experiments import bench

    env, agent, obs, learn = bench.vector_agent_start(num_envs)  # the batched row's own set-up, untimed
    clock, out = time.process_time, []
    for _ in range(repeats):
        spent = dict.fromkeys(("act", "env step", "update", "glue"), 0.0)
        for _ in range(steps):
            t0 = clock()
            action = agent.act(obs)
            t1 = clock()
            next_obs, reward, terminated, truncated, _ = env.step(action)
            t2 = clock()
            agent.update(obs, action, reward, next_obs, terminated, truncated, learn=learn)
            t3 = clock()
            learn = ~(terminated | truncated)
            obs = next_obs
            t4 = clock()
            for key, dt in zip(spent, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                spent[key] += dt
        out.append({key: value / steps * 1e6 for key, value in spent.items()})
    env.close()
    return out


def rates() -> dict[str, float]:
    from rvq.experiments import bench

    steps, timer = bench.navigation_fast("rvq", 2_000, 2, 1)
    fast = steps / timer.cpu
    steps, timer = bench.navigation_vector_agent(bench.VECTOR_ENVS, 2_000)
    batched = steps / timer.cpu
    return {"fast, one core": fast, "vector env + batched agent": batched, "ratio": batched / fast}


def main() -> None:
    if "--rates" not in sys.argv:
        for row in breakdown():
            print("us per batch of 256: " + ", ".join(f"{key} {value:.1f}" for key, value in row.items()))
    r = rates()
    print(f"agent-steps per CPU-second: fast, one core {r['fast, one core'] / 1e6:.2f} M; vector env + batched "
          f"agent {r['vector env + batched agent'] / 1e6:.2f} M; ratio {100 * r['ratio']:.0f} %")


if __name__ == "__main__":
    main()
