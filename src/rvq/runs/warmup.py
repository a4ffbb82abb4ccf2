"""Compiling the fast engine before a run needs it, in processes of their own.

Numba compiles a kernel the first time it is called and caches the machine code on disk
(in rvq.compiled.cache's directory), so only the first run on a machine waits. A run that
needs several tasks (``rvq reproduce``, a bar run with a pretrained master) on more than one
worker compiles them side by side. A process compiles each shared rule once for every task it
compiles, so with fewer cores than tasks, the tasks that share most of their rules
(:data:`GROUPS`) compile in one process (:func:`processes`). ``rvq compile`` does it ahead of time.

The navigation and bar kernels compile for the caller's own run: its config (``samples``) sets
the agents and environments of the smallest run, so the types compiled are the run's. Nothing
here imports the experiments; ``rvq compile`` hands over their defaults.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import gymnasium
import numpy as np

from rvq import compiled
from rvq.agents import make_agent
from rvq.agents.background_compile import STEP_KERNELS
from rvq.agents.compile_steps import compile_steps
from rvq.runs import fast_runs
from rvq.runs.bar import make_team
from rvq.runs.pool import available_cores, exit_with_parent, interrupts_not_inherited, stop_workers
from rvq.runs.signals import terminations_interrupt

KERNELS = {
    "navigation": ("train_run",),
    "bar": ("team_state", "learn_trial", "eval_trial"),
    "agent": STEP_KERNELS["agent"],
    "batch": STEP_KERNELS["batch"],
    "vector": ("navigation_steps", "bar_joint_steps"),
}
"""Each task's entry kernels: compiling these compiles everything they call."""

TASKS = tuple(KERNELS)

GROUPS = (("agent", "batch"), ("navigation", "bar", "vector"))
"""Tasks that share most of their rules: the agent's single and batch steps run the same steps on one
structure; the navigation and bar runs, and the vector envs, the same learners and environment rules."""

FROM_A_RUN = ("navigation", "bar")
"""The tasks whose kernels compile from a run's config: a navigation or bar config for ``navigation``
(a bar config's master alone, as its pretraining runs), a bar config for ``bar``."""


def missing(tasks: Sequence[str] = TASKS) -> list[str]:
    """The tasks among ``tasks`` whose kernels would compile on their first call."""
    k = compiled.kernels()
    from rvq.compiled.cache import is_compiled  # imports numba: after compiled.kernels(), which needs it anyway

    return [task for task in tasks if not all(is_compiled(getattr(k, name)) for name in KERNELS[task])]


def to_stderr(message: str) -> None:
    print(f"rvq: {message}", file=sys.stderr, flush=True)


def ensure_compiled(tasks: Sequence[str] = TASKS, *, samples: Mapping[str, Any] | None = None, workers: int = 0,
                    now: bool = False, note: Callable[[str], None] | None = None) -> dict[str, float]:
    """Compile the kernels of ``tasks`` that are not cached yet; the seconds of each task compiled here.

    ``samples`` maps each task of FROM_A_RUN among ``tasks`` to the config of the run it compiles for.
    Several tasks compile in parallel processes on up to ``workers`` cores (0: all), as :func:`processes`
    shares them out. One task, or one core, compiles in this process: at once with ``now``,
    otherwise on the kernels' first call, by the run that asked. ``note`` hears what is
    compiled, before the wait.
    """
    samples = dict(samples or {})
    absent = [task for task in tasks if task in FROM_A_RUN and task not in samples]
    if absent:
        raise ValueError(f"the {' and '.join(absent)} kernels compile for a run: pass its config in samples")
    todo = missing(tasks)
    if not todo:
        return {}
    if note is not None:
        note(f"compiling the fast engine for {' and '.join(todo)} (the first run on this machine; "
             "cached for the next)")
    cores = available_cores() if workers <= 0 else min(workers, available_cores())
    plan = processes(todo, cores)
    if len(plan) >= 2:
        with terminations_interrupt():
            pool = ProcessPoolExecutor(min(len(plan), cores), mp_context=multiprocessing.get_context("spawn"),
                                       initializer=exit_with_parent)
            try:
                with interrupts_not_inherited():  # map submits every process's tasks, and the workers start, at once
                    calls = pool.map(compile_tasks, [{t: samples.get(t) for t in tasks} for tasks in plan])
                seconds = {task: s for done in calls for task, s in done.items()}
            except BaseException:
                stop_workers(pool)  # an interrupt ends the compiling processes too, not only this one
                raise
            pool.shutdown()
            return seconds
    return {task: compile_task(task, samples.get(task)) for task in todo} if now else {}


def processes(todo: Sequence[str], workers: int) -> list[list[str]]:
    """The tasks of ``todo`` (each once) each of at most ``workers`` processes compiles: one task each
    where there are cores for all, else :data:`GROUPS` together (in their order, each group's tasks in
    ``todo``'s); all in one on one core."""
    todo = list(dict.fromkeys(todo))
    if workers <= 1:
        return [todo] if todo else []
    if workers >= len(todo):
        return [[task] for task in todo]
    grouped = [[task for task in todo if task in group] for group in GROUPS]
    ungrouped = [[task] for task in todo if not any(task in group for group in GROUPS)]
    return [tasks for tasks in grouped + ungrouped if tasks]


def compile_tasks(samples: Mapping[str, Any]) -> dict[str, float]:
    """:func:`compile_task` for each task of ``samples`` (task to sample) in turn, in this process; their seconds."""
    return {task: compile_task(task, sample) for task, sample in samples.items()}


def compile_task(task: str, sample: Any = None) -> float:
    """Compile one task's kernels by running them on the smallest problem; the seconds it took.

    ``sample``: for ``navigation`` and ``bar``, the config of the run to compile for (see FROM_A_RUN).
    """
    started = time.perf_counter()
    if task in FROM_A_RUN and sample is None:
        raise ValueError(f"the {task} kernels compile for a run: pass its config")
    if task == "navigation":
        _smallest_navigation_run(sample)
    elif task == "bar":
        smallest_bar_run(sample)
    elif task in STEP_KERNELS:
        compile_steps(task)
    elif task == "vector":
        _smallest_vector_steps()
    else:
        raise ValueError(f"no fast kernels for task {task!r}; tasks: {', '.join(TASKS)}")
    return time.perf_counter() - started


# numba compiles for argument types, not values: one episode of two steps of the sample's own
# agents and environments compiles what every run of the same kinds then loads.

def _smallest_navigation_run(cfg: Any) -> None:
    if hasattr(cfg, "agent_kind_and_config"):  # a navigation run's config
        env, eval_env = cfg.env.make(), cfg.env.make()
        kind, agent_cfg = cfg.agent_kind_and_config()
        agent = make_agent(kind, env.observation_space, env.action_space, agent_cfg, seed=0)
    else:  # a bar run's: its master alone, as the master's pretraining runs
        env, eval_env = cfg.env.master_alone(), cfg.env.master_alone()
        agent = make_team(cfg, cfg.env.make(), 0, 1)[0]
    env.reset(seed=0)
    eval_env.reset(seed=1)
    fast_runs.run_navigation(agent, env, eval_env, np.random.default_rng(2), episodes=1, max_steps=2,
                             q_first_episodes=0, checkpoints=[1], eval_epsilon=0.05, eval_epsilon_episodes=1)


def _smallest_vector_steps() -> None:
    """The native vector environments' steps (rvq.vector), one call each."""
    for env_id in ("rvq/Navigation-v0", "rvq/BarCarryJoint-v0"):
        envs = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        envs.reset(seed=0)
        envs.step(envs.action_space.sample())
        envs.close()


def smallest_bar_trials(cfg: Any):
    """The compiled trials (rvq.runs.fast_runs.bar_trials) of a bar config's run, cut to trials of two
    cycles, compiled or loaded here."""
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, max_cycles=2))
    env, eval_env = cfg.env.make(), cfg.env.make()
    master, slave = make_team(cfg, env, 0, 1)
    env.reset(seed=2)
    eval_env.reset(seed=3)
    return fast_runs.bar_trials(master, slave, env, eval_env, np.random.default_rng(4), cfg)


def smallest_bar_run(cfg: Any) -> None:
    trials = smallest_bar_trials(cfg)
    trials.learn()
    trials.evaluate(-1.0, -1)
