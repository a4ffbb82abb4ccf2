"""Navigation training on either engine: the readable reference or the compiled one.

``engine="reference"`` is rvq.experiments.navigation.train_seed itself. ``engine="fast"``
builds the same agent and environments from the same seeds and hands them to the numba
kernels of rvq.fast, which train the agent's own arrays with the same random draws, so
the SeedRun (episode arrays, checkpoint metrics, first success) and the saved agent are
the reference's, bit for bit. ``engine="auto"`` is fast when numba is importable.

Seeds run in parallel on threads for the fast engine (its kernel releases the GIL, and
threads share the compiled code) and on processes for the reference; each seed is a pure
function of (config, seed), so the results do not depend on the number of workers.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Literal

import numpy as np

from rvq import fast
from rvq.agents import make_agent
from rvq.errors import ConfigError
from rvq.experiments.episodes import EpisodeStats
from rvq.experiments.navigation import NavigationConfig, SeedRun, checkpoint_metrics, train_seed
from rvq.experiments.runs import available_cores, map_seeds
from rvq.experiments.seeding import run_seeds
from rvq.experiments.warmup import ensure_compiled, to_stderr
from rvq.progress import ProgressBar

Engine = Literal["auto", "reference", "fast"]
ENGINES = ("auto", "reference", "fast")


def resolve_engine(engine: str) -> str:
    """``reference`` or ``fast``; ``auto`` picks fast when numba is importable."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        return "fast" if fast.available() else "reference"
    if engine == "fast" and not fast.available():
        raise ConfigError("the fast engine needs numba: pip install 'rvq[fast]'")
    return engine


def train_navigation_seed(cfg: NavigationConfig, seed: int, agent_dir: Path | None = None,
                          engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train navigation`` on the chosen engine; the same SeedRun either way."""
    if resolve_engine(engine) == "reference":
        return train_seed(cfg, seed, agent_dir)
    return _train_seed_fast(cfg, seed, agent_dir)


def train_navigation_seeds(cfg: NavigationConfig, seeds: Sequence[int], engine: Engine = "auto",
                           workers: int = 0, agent_dir: Path | None = None,
                           progress: bool = False) -> list[SeedRun]:
    """``[train_navigation_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all)."""
    seeds = list(seeds)
    if resolve_engine(engine) == "reference":
        return map_seeds(_reference_seed, seeds, cfg, agent_dir, workers=workers, label="seeds", progress=progress)
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    ensure_compiled(("navigation",), note=to_stderr if progress else None)
    bar = ProgressBar(len(seeds), enabled=progress, label="seeds")
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(_train_seed_fast, cfg, seed, agent_dir) for seed in seeds]
        for _ in as_completed(futures):
            bar.advance()
    bar.close()
    return [future.result() for future in futures]


def _reference_seed(cfg: NavigationConfig, agent_dir: Path | None, seed: int) -> SeedRun:
    return train_seed(cfg, seed, agent_dir)


def _train_seed_fast(cfg: NavigationConfig, seed: int, agent_dir: Path | None) -> SeedRun:
    # the same objects, seeds and resets as train_seed, so the kernels draw the same numbers
    env_seed, agent_seed, eval_seed, eval_policy_seed = run_seeds(cfg.base_seed, seed, 4)
    env, eval_env = cfg.env.make(), cfg.env.make()
    kind, agent_cfg = cfg.agent_kind_and_config()
    agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=agent_seed)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    checkpoints = cfg.checkpoints
    k = fast.kernels()
    box = env.action_space
    record = k.run_navigation(
        agent.learner(), agent.rng, k.world_of(env), env.np_random, eval_env.np_random, eval_rng,
        episodes=cfg.episodes, max_steps=cfg.env.max_episode_steps, q_first_episodes=cfg.q_first_episodes,
        checkpoints=checkpoints, eval_epsilon=cfg.eval_epsilon, eval_epsilon_episodes=cfg.eval_epsilon_episodes,
        random_low=box.low, random_high=box.high)
    episodes = {"steps": record.steps, "return": record.returns, "success": record.success,
                "path_length": record.path_length, "bumps": record.bumps}
    wins = np.flatnonzero(record.success)
    first_success = int(wins[0]) + 1 if wins.size else None
    evaluations = [
        {"episode": episode, **_checkpoint(record, i, env.optimal_path_length)}
        for i, episode in enumerate(checkpoints)
    ]
    path = None
    if agent_dir is not None:
        agent_dir.mkdir(parents=True, exist_ok=True)
        path = str(agent_dir / f"seed_{seed:03d}.npz")
        agent.save(path)
    return SeedRun(seed, episodes, evaluations, first_success, path)


def _checkpoint(record, i: int, optimal: float) -> dict:
    def stats(e: int) -> EpisodeStats:
        # only steps, success and path length enter the metrics
        return EpisodeStats(int(record.eval_steps[i, e]), 0.0, bool(record.eval_success[i, e]),
                            float(record.eval_path_length[i, e]), 0)

    greedy = {"greedy": stats(0), "greedy_plain": stats(1)}
    return checkpoint_metrics(greedy, [stats(e) for e in range(2, record.eval_steps.shape[1])], optimal)
