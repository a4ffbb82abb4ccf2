"""Where a navigation step's time goes, on each engine: the floor under its speed targets.

    python benchmarks/step_costs.py

Fast engine: the kernels' pieces (rvq.compiled), each timed alone in a compiled loop of two
million calls on an agent trained for 300 episodes: the environment's step, one FCMAC
encoding, acting (encode, Q row, behaviour command, SRRV exploration, the action), and
learning (two encodings, the Q update of eq. 20 and the SRRV update of eq. 22). A
training step costs about env step + act + learn - encode (the kernels encode each state
once). Reference engine: NavigationEnv.step alone in Python, the budget every Python
loop has to share with the agent's act and update.

Each figure is CPU time per call, in nanoseconds (or microseconds for Python).
"""

from __future__ import annotations

import time

import numpy as np


def fast_costs(calls: int = 2_000_000) -> dict[str, float]:
    from numba import njit

    from rvq.agents import make_agent
    from rvq.runs import fast_runs
    from rvq.envs import navigation
    from rvq.experiments.navigation import NavigationConfig
    from rvq.compiled import kernels
    from rvq.features import fcmac
    from rvq.units import learner

    kernels()  # compiles the rules' code
    from rvq.compiled.rules import compiled as compile_rule  # imports numba, as kernels() does

    step_robot, observe = compile_rule(navigation.step_robot), compile_rule(navigation.observe)
    encode, act, learn = compile_rule(fcmac.encode_into), compile_rule(learner.act), compile_rule(learner.learn)
    cfg = NavigationConfig(agent="rvq")
    env = cfg.env.make()
    env.reset(seed=0)
    kind, agent_cfg = cfg.agent_kind_and_config()
    agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=1)
    eval_env = cfg.env.make()
    eval_env.reset(seed=2)
    fast_runs.run_navigation(agent, env, eval_env, np.random.default_rng(3), episodes=300, max_steps=1000,
                             q_first_episodes=0, checkpoints=[300], eval_epsilon=0.05, eval_epsilon_episodes=1)
    parts = agent.learner()
    fc, p, tables, ws, o = parts.fc, parts.p, parts.tables, parts.ws, parts.o
    world = env.world()
    loop = njit(nogil=True, _nrt=False, error_model="numpy")

    @loop
    def env_steps(world, rng, n, action):
        x, y, total = world.start_x, world.start_y, 0.0
        for _ in range(n):
            action[0] = np.float32(2.0 * rng.random() - 1.0)
            x, y, reward, terminated, _, _ = step_robot(world, rng, x, y, action[0])
            if terminated:
                x, y = world.start_x, world.start_y
            total += reward
        return total

    @loop
    def encodings(fc, world, rng, n, o):
        total = 0
        for _ in range(n):
            observe(world, 100.0 + 700.0 * rng.random(), 100.0 + 300.0 * rng.random(), o.obs)
            total += encode(fc, o.obs, o.fcmac, o.indices, o.weights)
        return total

    @loop
    def acts(fc, p, tables, ws, world, rng, n, o):
        total = 0
        for _ in range(n):
            observe(world, 100.0 + 700.0 * rng.random(), 100.0 + 300.0 * rng.random(), o.obs)
            home = encode(fc, o.obs, o.fcmac, o.indices, o.weights)
            total += act(p, tables, ws, rng, home, o.indices, o.weights, True, False, 0)  # no kept row
        return total

    @loop
    def learns(fc, p, tables, ws, world, rng, n, o):
        total = 0
        for i in range(n):
            observe(world, 100.0 + 700.0 * rng.random(), 100.0 + 300.0 * rng.random(), o.obs)
            home = encode(fc, o.obs, o.fcmac, o.indices, o.weights)
            observe(world, 100.0 + 700.0 * rng.random(), 100.0 + 300.0 * rng.random(), o.next_obs)
            next_home = encode(fc, o.next_obs, o.fcmac, o.next_indices, o.next_weights)
            ws.offset[0] = 0.1
            learn(p, tables, ws, home, o.indices, o.weights, i % p.centres.shape[0], ws.offset, -0.01, next_home,
                  o.next_indices, o.next_weights, False, True, True, True)
            total += home
        return total

    rng = np.random.default_rng(5)
    pieces = {
        "env step": (env_steps, (world, rng), (ws.action,)),
        "encode": (encodings, (fc, world, rng), (o,)),
        "act": (acts, (fc, p, tables, ws, world, rng), (o,)),
        "learn": (learns, (fc, p, tables, ws, world, rng), (o,)),
    }
    costs = {}
    for name, (kernel, head, tail) in pieces.items():
        kernel(*head, 1000, *tail)  # compile
        start = time.process_time()
        kernel(*head, calls, *tail)
        costs[name] = (time.process_time() - start) / calls * 1e9
    return costs


def python_env_step(calls: int = 50_000) -> float:
    from rvq.envs.navigation import NavigationEnv

    env = NavigationEnv()
    env.reset(seed=0)
    actions = [np.array([a], dtype=np.float32) for a in np.random.default_rng(0).uniform(-1, 1, 1000)]
    start = time.process_time()
    for i in range(calls):
        _, _, terminated, truncated, _ = env.step(actions[i % 1000])
        if terminated or truncated:
            env.reset()
    return (time.process_time() - start) / calls * 1e6


def main() -> None:
    from rvq import compiled

    if compiled.available():
        costs = fast_costs()
        for name, ns in costs.items():
            print(f"fast {name:9} {ns:7.1f} ns")
        total = costs["env step"] + costs["act"] + costs["learn"] - costs["encode"]
        print(f"fast training step, estimated: {total:.0f} ns = {1e9 / total / 1e6:.2f} M steps/s per core")
    else:
        print("numba is not installed: no fast-engine rows")
    us = python_env_step()
    print(f"reference NavigationEnv.step alone: {us:.2f} us = {1e6 / us:,.0f} steps/s, before any act or update")


if __name__ == "__main__":
    main()
