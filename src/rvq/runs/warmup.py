"""Compiling the fast engine before a run needs it, one process per task.

Numba compiles a kernel the first time it is called and caches the machine code on disk
(in rvq.compiled.cache's directory), so only the first run on a machine waits: about 45 s for the
navigation kernels and a minute for the bar's, on one core each. A run that needs both
(``rvq reproduce``, a bar run with a pretrained master) on more than one worker compiles
them side by side, so on two cores it waits for the longer one only. ``rvq compile`` does
it ahead of time.

Nothing here imports the experiments: the smallest runs are built from rvq.envs and rvq.agents.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import gymnasium
import numpy as np

from rvq import compiled
from rvq.agents import RVQConfig, make_agent
from rvq.agents.background_compile import STEP_KERNELS
from rvq.agents.compile_steps import compile_steps
from rvq.runs import fast_runs
from rvq.runs.pool import available_cores, exit_with_parent, interrupts_not_inherited, stop_workers
from rvq.runs.signals import terminations_interrupt
from rvq.envs.bar_carry import MASTER, SLAVE, BarCarryConfig, BarCarryEnv
from rvq.envs.navigation import NavigationEnv

KERNELS = {
    "navigation": ("train_run", "learn_episode", "eval_episode"),
    "bar": ("team_state", "learn_trial", "eval_trial"),
    "agent": STEP_KERNELS["agent"],
    "batch": STEP_KERNELS["batch"],
    "vector": ("navigation_steps", "bar_joint_steps"),
}
"""Each task's entry kernels: compiling these compiles everything they call."""

TASKS = tuple(KERNELS)


def missing(tasks: Sequence[str] = TASKS) -> list[str]:
    """The tasks among ``tasks`` whose kernels would compile on their first call."""
    k = compiled.kernels()
    from rvq.compiled.cache import is_compiled  # imports numba: after compiled.kernels(), which needs it anyway

    return [task for task in tasks if not all(is_compiled(getattr(k, name)) for name in KERNELS[task])]


def to_stderr(message: str) -> None:
    print(f"rvq: {message}", file=sys.stderr, flush=True)


def ensure_compiled(tasks: Sequence[str] = TASKS, *, workers: int = 0, now: bool = False,
                    note: Callable[[str], None] | None = None) -> dict[str, float]:
    """Compile the kernels of ``tasks`` that are not cached yet; the seconds of each task compiled here.

    Several tasks compile in parallel processes, one per task, on up to ``workers`` cores
    (0: all). One task, or one core, compiles in this process: at once with ``now``,
    otherwise on the kernels' first call, by the run that asked. ``note`` hears what is
    compiled, before the wait.
    """
    todo = missing(tasks)
    if not todo:
        return {}
    if note is not None:
        note(f"compiling the fast engine for {' and '.join(todo)} (the first run on this machine; "
             "cached for the next)")
    workers = min(available_cores() if workers <= 0 else workers, len(todo))
    if workers >= 2:
        with terminations_interrupt():
            pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                       initializer=exit_with_parent)
            try:
                with interrupts_not_inherited():  # map submits every task, and the workers start, at once
                    calls = pool.map(compile_task, todo)
                seconds = dict(zip(todo, calls))
            except BaseException:
                stop_workers(pool)  # an interrupt ends the compiling processes too, not only this one
                raise
            pool.shutdown()
            return seconds
    return {task: compile_task(task) for task in todo} if now else {}


def compile_task(task: str) -> float:
    """Compile one task's kernels by running them on the smallest problem; the seconds it took."""
    started = time.perf_counter()
    if task == "navigation":
        _smallest_navigation_run()
    elif task == "bar":
        _smallest_bar_run()
    elif task in STEP_KERNELS:
        compile_steps(task)
    elif task == "vector":
        _smallest_vector_steps()
    else:
        raise ValueError(f"no fast kernels for task {task!r}; tasks: {', '.join(TASKS)}")
    return time.perf_counter() - started


# The smallest runs use the experiments' default environments and agents
# (rvq.experiments.navigation.NavigationConfig(), rvq.experiments.bar.BarConfig()), built here
# from rvq.envs and rvq.agents since the engine sits below the experiments. numba compiles
# for argument types, not values, so any run of the same kinds then loads these kernels.

NAVIGATION_AGENT = RVQConfig(commands=8, grid=(15, 9), record_step=0.2)
MASTER_AGENT = RVQConfig(grid=(9, 5), commands=4, q_features="fcmac", v_init=4.0, srrv_beta=0.0)
SLAVE_AGENT = RVQConfig(grid=(9, 5, 5, 5, 5), commands=8, q_features="fcmac", stuck_target="repeat")


@dataclass(frozen=True)
class SmallestBar:
    """The smallest bar run: the attributes of a BarConfig that rvq.runs.fast_runs.bar_trials reads."""

    env: BarCarryConfig = field(default_factory=lambda: BarCarryConfig(max_cycles=2, slave_observation="full"))
    trials: int = 1
    eval_epsilon: float = 0.05
    eval_epsilon_episodes: int = 1
    master_shares_violations: bool = False
    freeze_master: bool = False
    master_skips_team_undo: bool = True


def _smallest_navigation_run() -> None:
    env, eval_env = NavigationEnv(), NavigationEnv()
    agent = make_agent("rvq", env.observation_space, env.action_space, NAVIGATION_AGENT, seed=0)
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


def smallest_bar_trials():
    """The compiled trials (rvq.runs.fast_runs.bar_trials) of the smallest bar run, compiled or loaded here."""
    cfg = SmallestBar()
    env, eval_env = BarCarryEnv(config=cfg.env), BarCarryEnv(config=cfg.env)
    master = make_agent("rvq", env.observation_space(MASTER), env.action_space(MASTER), MASTER_AGENT, seed=0)
    slave = make_agent("rvq", env.observation_space(SLAVE), env.action_space(SLAVE), SLAVE_AGENT, seed=1)
    env.reset(seed=2)
    eval_env.reset(seed=3)
    return fast_runs.bar_trials(master, slave, env, eval_env, np.random.default_rng(4), cfg)


def _smallest_bar_run() -> None:
    trials = smallest_bar_trials()
    trials.learn()
    trials.evaluate(-1.0, -1)
