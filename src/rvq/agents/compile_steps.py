"""Compiling the agent's steps into numba's cache by taking them once: ``rvq compile``'s agent tasks.

``python -m rvq.agents.compile_steps TASK`` is the process rvq.agents.background_compile starts
(TASK ``agent``, the single-observation steps, or ``batch``, the batch steps); rvq.runs.warmup
calls :func:`compile_steps` for ``rvq compile``. One compiled step serves every agent kind,
config and space (the agent's structure has one numba type: tests/agents/test_background_compile.py
checks it), so the smallest agent compiles the steps any agent loads.
"""

from __future__ import annotations

import signal
import sys

import numpy as np

from rvq.agents.rvq_agent import RVQAgent, RVQConfig
from rvq.envs.navigation import NavigationEnv

TIME_LIMIT = 1800
"""Seconds after which the background process ends itself, compiled or not (a compile takes a minute or two)."""


def smallest_agent() -> tuple[RVQAgent, NavigationEnv]:
    """An RVQ agent on the navigation task's spaces, on the compiled engine, and its env."""
    env = NavigationEnv()
    return RVQAgent(env.observation_space, env.action_space, RVQConfig(), seed=0, engine="fast"), env


def compile_steps(task: str) -> None:
    """Take every step of ``task`` (``agent`` or ``batch``) once, so that numba compiles (or loads) them."""
    agent, env = smallest_agent()
    obs, _ = env.reset(seed=0)
    if task == "agent":
        action = agent.act(obs)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.update(obs, action, reward, next_obs, terminated, truncated)
        agent.greedy(next_obs)
        agent.reset()
    elif task == "batch":
        batch = np.stack([obs, obs])
        actions = agent.act(batch)
        agent.update(batch, actions, np.zeros(2), batch, np.zeros(2, dtype=bool), np.zeros(2, dtype=bool))
        agent.greedy(batch)
        agent.reset(np.ones(2, dtype=bool))
    else:
        raise ValueError(f"no agent steps for task {task!r}: agent or batch")


def main(argv: list[str]) -> int:
    # SIGALRM's default action ends the process: a compile that hangs does not stay on the machine
    signal.alarm(TIME_LIMIT)
    compile_steps(argv[0])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
