"""A prototype (issue 13, item 1; not an rvq option): training in which each episode is, with probability P, run
by the plain greedy policy, learning as usual, to see whether learning from the greedy policy's own stalls removes them.

Usage: python scripts/nav_greedy_episodes.py P BASE_SEED SEEDS [RVQ_FIELD=VALUE ...]

The default navigation task and RVQ config (each RVQ_FIELD=VALUE replaces one field), 1000 episodes;
the compiled agent's steps in a Python loop (about 1 s a seed). P = 0 reproduces `rvq train navigation`'s
plain greedy numbers for the same seeds. Prints the final plain greedy success, the "late" success
(plain greedy evaluations after every 50 episodes past 500) and the median steps.
"""
import ast
import dataclasses
import sys
import time

import numpy as np
from rvq.agents import make_agent
from rvq.engine.episodes import run_episode
from rvq.engine.seeding import run_seeds
from rvq.config import from_mapping
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig

P, base, nseeds = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
extra = dict(a.split("=") for a in sys.argv[4:])
cfg = NavigationConfig(base_seed=base)
rc = cfg.rvq
for k, v in extra.items():
    value = v if isinstance(getattr(rc, k), str) else ast.literal_eval(v)
    rc = dataclasses.replace(rc, **{k: tuple(value) if isinstance(value, list) else value})
t0 = time.time()
finals, lates, steps = [], [], []
for seed in range(nseeds):
    env_seed, agent_seed, eval_seed, eval_policy_seed = run_seeds(base, seed, 4)
    env, eval_env = cfg.env.make(), cfg.env.make()
    agent = make_agent("rvq", env.observation_space, env.action_space, dataclasses.replace(rc, greedy_unstick=False),
                       seed=agent_seed, engine="fast")
    sched = np.random.default_rng(agent_seed + 7)
    env.reset(seed=env_seed); eval_env.reset(seed=eval_seed)
    late = []
    for ep in range(cfg.episodes):
        greedy = P > 0 and sched.random() < P
        if greedy:
            obs, _ = env.reset(); agent.reset()
            for t in range(500):
                a = agent.greedy(obs)
                nobs, r, term, trunc, info = env.step(a)
                agent.update(obs, a, r, nobs, term, trunc or t == 499)
                obs = nobs
                if term or trunc: break
        else:
            run_episode(env, agent, mode="learn", max_steps=500)
        if (ep + 1) % 50 == 0 and ep + 1 > 500:
            st = run_episode(eval_env, agent, mode="greedy", max_steps=500)
            late.append(st.success)
            if ep + 1 == cfg.episodes:
                finals.append(st.success); steps.append(st.steps if st.success else np.nan)
    lates.append(np.mean(late))
print(f"P={P} base={base} {extra}: final plain {np.mean(finals):.2f} late {np.mean(lates):.2f} median steps {np.nanmedian(steps):.1f} "
      f"mean steps {np.nanmean(steps):.2f} ({time.time()-t0:.0f}s)", flush=True)
