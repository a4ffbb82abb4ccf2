"""Bar training on either engine: the readable reference or the compiled one.

``engine="reference"`` is rvq.experiments.bar.train_team itself. ``engine="fast"`` builds
the same agents and environments from the same seeds and hands them to the numba
kernels of rvq.fast (rvq.fast.bar_run), which train the agents' own arrays with the same
random draws, so the SeedRun and the saved agents are the reference's, bit for bit.

Seeds run on threads for the fast engine and on processes for the reference; each seed
is a pure function of (config, seed), so the results do not depend on the number of workers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import TypeVar

import numpy as np

from rvq import fast
from rvq.errors import ConfigError
from rvq.experiments import bar
from rvq.experiments.bar import BarConfig
from rvq.experiments.engines import Engine, resolve_engine
from rvq.experiments.navigation import SeedRun
from rvq.experiments.runs import available_cores, map_seeds
from rvq.experiments.seeding import run_seeds
from rvq.experiments.warmup import ensure_compiled, to_stderr
from rvq.progress import ProgressBar

T = TypeVar("T")


def train_team(cfg: BarConfig, seed: int, master=None, slave=None, env_overrides: dict | None = None,
               engine: Engine = "auto"):
    """bar.train_team on the chosen engine: the same (SeedRun, master, slave) either way."""
    if resolve_engine(engine) == "reference":
        return bar.train_team(cfg, seed, master, slave, env_overrides)
    return _train_team_fast(cfg, seed, master, slave, env_overrides)


def evaluate_team(cfg: BarConfig, env, master, slave, min_steps: int, rng: np.random.Generator,
                  engine: Engine = "auto") -> dict:
    """bar.evaluate_team on the chosen engine (``env`` after its seeding reset)."""
    if resolve_engine(engine) == "reference":
        return bar.evaluate_team(cfg, env, master, slave, min_steps, rng)
    k = fast.kernels()
    _check_learning(master, slave)
    record = k.evaluate_bar_team(master.learner(), slave.learner(), master.rng, slave.rng, k.bar_world(env),
                                 env.np_random, rng, bar_plan(k, cfg, 0, [], 0))
    return _checkpoint(record, 0, min_steps)


def train_bar_seed(cfg: BarConfig, seed: int, agent_dir: Path | None = None, engine: Engine = "auto") -> SeedRun:
    """One seed of ``rvq train bar`` (bar.train_seed) on the chosen engine."""
    if resolve_engine(engine) == "reference":
        return bar.train_seed(cfg, agent_dir, seed)
    return _fast_seed(cfg, agent_dir, seed)


def train_bar_seeds(cfg: BarConfig, seeds: Sequence[int], engine: Engine = "auto", workers: int = 0,
                    agent_dir: Path | None = None, progress: bool = False) -> list[SeedRun]:
    """``[train_bar_seed(cfg, s, agent_dir, engine) for s in seeds]`` on ``workers`` cores (0: all)."""
    fn = bar.train_seed if resolve_engine(engine) == "reference" else _fast_seed
    kernels = ("bar", "navigation") if cfg.pretrain_master else ("bar",)
    return map_team_seeds(fn, seeds, cfg, agent_dir, engine=engine, workers=workers, label=f"bar {cfg.agent}",
                          progress=progress, kernels=kernels)


def map_team_seeds(fn: Callable[..., T], seeds: Sequence[int], *args, engine: Engine = "auto", workers: int = 0,
                   label: str = "seeds", progress: bool = False, kernels: Sequence[str] = ("bar",)) -> list[T]:
    """``[fn(*args, seed) for seed in seeds]``: on processes for the reference, on threads for the fast engine.

    ``kernels``: the tasks whose fast kernels ``fn`` runs (rvq.experiments.warmup).
    """
    seeds = list(seeds)
    if resolve_engine(engine) == "reference":
        return map_seeds(fn, seeds, *args, workers=workers, label=label, progress=progress)
    workers = min(available_cores() if workers <= 0 else workers, max(len(seeds), 1))
    ensure_compiled(kernels, workers=workers, note=to_stderr if progress else None)
    progress_bar = ProgressBar(len(seeds), enabled=progress, label=label)
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(fn, *args, seed) for seed in seeds]
        for _ in as_completed(futures):
            progress_bar.advance()
    progress_bar.close()
    return [future.result() for future in futures]


def _fast_seed(cfg: BarConfig, agent_dir: Path | None, seed: int) -> SeedRun:
    run, master, slave = _train_team_fast(cfg, seed)
    if agent_dir is not None:  # as bar.train_seed saves them
        agent_dir.mkdir(parents=True, exist_ok=True)
        master.save(agent_dir / f"seed_{seed:03d}_master.npz")
        slave.save(agent_dir / f"seed_{seed:03d}_slave.npz")
        run.agent_path = str(agent_dir / f"seed_{seed:03d}_master.npz")
    return run


def _train_team_fast(cfg: BarConfig, seed: int, master=None, slave=None, env_overrides: dict | None = None):
    # the same objects, seeds and resets as bar.train_team, so the kernels draw the same numbers
    from rvq.envs.bar_layouts import load_bar_layout, master_min_steps

    env_seed, agent_seed, slave_seed, eval_seed, eval_policy_seed, pre_seed = run_seeds(cfg.base_seed, seed, 6)
    env, eval_env = cfg.env.make(**(env_overrides or {})), cfg.env.make(**(env_overrides or {}))
    pretrain = 0
    if master is None:
        master, slave = bar.make_team(cfg, env, agent_seed, slave_seed)
        pretrain = cfg.pretrain_master
    pretrain_env = None
    if pretrain:  # bar.pretrain's environment and seeding
        pretrain_env = cfg.env.master_alone()
        pretrain_env.reset(seed=pre_seed)
    min_steps = master_min_steps(load_bar_layout(cfg.env.layout), cfg.env.master_step)
    eval_rng = np.random.default_rng(eval_policy_seed)
    env.reset(seed=env_seed)
    eval_env.reset(seed=eval_seed)
    k = fast.kernels()
    checkpoints = cfg.checkpoints
    _check_learning(master, slave)
    record = k.run_bar_team(
        master.learner(), slave.learner(), master.rng, slave.rng, k.bar_world(env), k.bar_world(eval_env),
        env.np_random, eval_env.np_random, eval_rng, bar_plan(k, cfg, cfg.trials, checkpoints, pretrain),
        k.world_of(pretrain_env) if pretrain else None, pretrain_env.np_random if pretrain else None)
    cols = {"steps": record.steps, "return": record.master_return, "slave_return": record.slave_return,
            "success": record.success, "violations": record.violations}
    wins = np.flatnonzero(record.success)
    first_success = int(wins[0]) + 1 if wins.size else None
    evaluations = [{"episode": episode, **_checkpoint(record, i, min_steps)} for i, episode in enumerate(checkpoints)]
    return SeedRun(seed, cols, evaluations, first_success), master, slave


def bar_plan(k, cfg: BarConfig, trials: int, checkpoints: Sequence[int], pretrain: int):
    """The compiled engine's plan (rvq.fast.bar_run.BarPlan) of a BarConfig's run."""
    return k.BarPlan(int(trials), int(pretrain), int(cfg.env.max_cycles), np.asarray(checkpoints, dtype=np.int64),
                     float(cfg.eval_epsilon), int(cfg.eval_epsilon_episodes), bool(cfg.master_shares_violations),
                     float(cfg.env.violation_reward), bool(cfg.freeze_master), bool(cfg.master_skips_team_undo))


def _check_learning(master, slave) -> None:
    for agent in (master, slave):
        if not agent.learn_q:
            raise ConfigError("the fast engine trains bar teams with Q-learning on; use --engine reference")


def _checkpoint(record, i: int, min_steps: int) -> dict:
    # bar.evaluate_team's metrics, from the same Python values
    out: dict = {}
    for e, label in enumerate(("greedy", "greedy_plain")):
        steps, success = int(record.eval_steps[i, e]), bool(record.eval_success[i, e])
        out[f"{label}_success"] = float(success)
        out[f"{label}_steps"] = float(steps) if success else math.nan
        out[f"{label}_step_ratio"] = steps / min_steps if success else math.nan
    eps = [(int(s), bool(ok)) for s, ok in zip(record.eval_steps[i, 2:], record.eval_success[i, 2:])]
    out["epsilon_success"] = float(np.mean([ok for _, ok in eps]))
    wins = [s for s, ok in eps if ok]
    out["epsilon_steps"] = float(np.median(wins)) if wins else math.nan
    return out
