"""One navigation seed on the reference engine: train an agent, evaluate it at checkpoints.

Each seed trains one agent for ``episodes`` episodes and, every ``eval_every`` episodes,
evaluates the greedy policy (with and without the deadlock remedy) and an epsilon = 0.05
policy. Seeds are independent runs drawn from SeedSequence(base_seed, spawn_key=(seed,)).

``cfg`` is duck-typed (rvq.experiments.navigation.NavigationConfig is one); these read its
``base_seed``, ``episodes``, ``checkpoints``, ``q_first_episodes``, ``eval_epsilon``,
``eval_epsilon_episodes``, ``agent_kind_and_config()`` (an agent kind and its config for
rvq.agents.make_agent), and ``env`` with ``make()`` and ``max_episode_steps``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq.agents import make_agent
from rvq.runs import monitor
from rvq.runs.episodes import EpisodeStats, SeedRun, run_episode, save_seed_agent
from rvq.runs.seeding import run_seeds


def evaluate(cfg: Any, agent, env, optimal: float, rng: np.random.Generator) -> dict:
    """Greedy (with and without the deadlock remedy) and epsilon-policy metrics at a checkpoint.

    ``env`` is the run's evaluation environment, seeded once; ``rng`` draws the epsilon
    policy's random actions.
    """
    steps_cap = cfg.env.max_episode_steps
    played = {}
    unstick = agent.config.greedy_unstick
    # the aided episode is played first, as it always was, so the evaluation environment's draws are unchanged
    for label, flag in (("greedy_aided", True), ("greedy", False)):
        agent.config = dataclasses.replace(agent.config, greedy_unstick=flag)
        played[label] = run_episode(env, agent, mode="greedy", max_steps=steps_cap)
    agent.config = dataclasses.replace(agent.config, greedy_unstick=unstick)
    greedy = {"greedy": played["greedy"], "greedy_aided": played["greedy_aided"]}  # the policy as learned first
    eps = [run_episode(env, agent, mode="epsilon", max_steps=steps_cap, rng=rng, epsilon=cfg.eval_epsilon)
           for _ in range(cfg.eval_epsilon_episodes)]
    return checkpoint_metrics(greedy, eps, optimal)


def checkpoint_metrics(greedy: dict[str, EpisodeStats], eps: list[EpisodeStats], optimal: float) -> dict:
    """A checkpoint's metrics from its greedy episodes (by label) and its epsilon-policy episodes.

    Shared with the compiled engine (rvq.runs.fast_runs), which runs the same episodes.
    """
    out: dict = {}
    for label, g in greedy.items():
        out[f"{label}_success"] = float(g.success)
        out[f"{label}_steps"] = float(g.steps if g.success else math.nan)
        out[f"{label}_path_length"] = g.path_length if g.success else math.nan
        out[f"{label}_path_ratio"] = g.path_length / optimal if g.success else math.nan
    out["epsilon_success"] = float(np.mean([e.success for e in eps]))
    ok = [e.steps for e in eps if e.success]
    out["epsilon_steps"] = float(np.median(ok)) if ok else math.nan
    return out


def train_seed(cfg: Any, seed: int, agent_dir: Path | None = None, agent_engine: str = "reference") -> SeedRun:
    """Train and evaluate one seed; deterministic given (cfg, seed). Compiled twin: rvq.compiled.episodes.train_run.

    ``agent_engine``: the agent's own steps, interpreted or compiled (``fast``, the same numbers),
    for an environment the compiled loop does not run (a moving goal; rvq.runs.engines).
    """
    env_seed, agent_seed, eval_seed, eval_policy_seed = run_seeds(cfg.base_seed, seed, 4)
    env, eval_env = cfg.env.make(), cfg.env.make()
    kind, agent_cfg = cfg.agent_kind_and_config()
    agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=agent_seed, engine=agent_engine)
    eval_rng = np.random.default_rng(eval_policy_seed)
    optimal = env.optimal_path_length
    n = cfg.episodes
    cols = {k: np.zeros(n, dtype=dtype) for k, dtype in
            (("steps", np.int64), ("return", np.float64), ("success", np.bool_), ("path_length", np.float64),
             ("bumps", np.int64))}
    checkpoints, first_success = [], None
    marks = set(cfg.checkpoints)
    # Gymnasium's convention: seed each environment once, at its first reset
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    for ep in range(n):
        agent.set_learning(q=True, units=ep >= cfg.q_first_episodes)
        stats = run_episode(env, agent, mode="learn", max_steps=cfg.env.max_episode_steps)
        cols["steps"][ep], cols["return"][ep], cols["success"][ep] = stats.steps, stats.episode_return, stats.success
        cols["path_length"][ep], cols["bumps"][ep] = stats.path_length, stats.bumps
        if stats.success and first_success is None:
            first_success = ep + 1
        if ep + 1 in marks:
            checkpoints.append({"episode": ep + 1, **evaluate(cfg, agent, eval_env, optimal, eval_rng)})
            monitor.checkpoint_done(seed, checkpoints[-1])
        monitor.episode_done(seed)
    path = save_seed_agent(agent, agent_dir, seed)
    return SeedRun(seed, cols, checkpoints, first_success, path)
