"""Agent-steps per second, learning included, on each engine (``rvq bench``, ``make bench``).

An agent-step is one agent's act and update on one environment step of a training
episode: navigation has one agent, so one per step; the bar has two robots, so two per
step. Evaluation episodes are not counted (the timed runs evaluate once, at their end).
Rows, for each task:

- ``user loop``: what a user writes: ``gymnasium.make("rvq/Navigation-v0")`` (or the bar's
  PettingZoo ``parallel_env()``) with ``agent.act`` / ``agent.update`` called from Python
  every step (rvq agents as ``make_agent`` gives them: compiled steps when numba is importable,
  compiled before the timing, so that no row times the readable steps an agent runs while a
  background process compiles, rvq.agents.background_compile);
- ``reference``: the experiment's own ``train_seed`` on one core;
- ``fast``: the compiled engine, on one thread (seeds one after another) and on one
  thread per core;
- ``vector env``: the native vector environment (``gymnasium.make_vec(...,
  vectorization_mode="vector_entry_point")``, rvq.vector) of ``VECTOR_ENVS`` sub-envs,
  stepped from a Python loop with uniformly random actions, no agent: its ``steps`` are
  sub-environment steps (for the bar, team steps), on whichever engine is importable;
- ``vector env + agent``: the same navigation vector environment driven by one batched rvq
  agent (``agent.act`` / ``agent.update`` on all sub-envs at once, rvq.units.batch), skipping
  the autoreset steps as Gymnasium's next-step autoreset asks, with the env's ``infos=False``: agent-steps.

Then an estimate of ``rvq train navigation --seeds 100 --episodes 1000`` on the fast
engine (its evaluations every 50 episodes included) from a few seeds of that very run on
all cores; ``full=True`` runs all 100 seeds instead.

The machine is timed as it is: other processes running at the same time slow every row
down, which the load average (taken before the run) hints at. Each row also reports the
CPU time this process used: steps per CPU-second is what one core does when the run has
it, and CPU-seconds over wall-seconds shows how many cores it was given.

JSON (``--json``): an object with
    ``machine``: {``cores``: usable cores, ``load_average``: 1-minute load before the run,
                  ``python``, ``numpy``, ``numba``: versions (numba null when missing)};
    ``rows``: a list of {``task``: "navigation" | "bar", ``agent``: "rvq" | "srv" | "q4" |
              "q" | "random", ``engine``: "user loop" | "reference" | "fast" | "vector env" | "vector env + agent", ``workers``: threads or
              processes used, ``steps``: agent-steps timed, ``seconds``: wall-clock seconds,
              ``cpu_seconds``: CPU time of this process (all threads), ``steps_per_second``:
              steps / seconds, ``steps_per_cpu_second``: steps / cpu_seconds,
              ``vs_user_loop``: steps_per_second over the same task's rvq user loop};
    ``train_100_seeds``: a list of {``agent``, ``seeds_run``: seeds actually run,
              ``seconds``: their wall-clock time, ``cpu_seconds``, ``estimated_seconds``: the
              wall-clock time for 100 seeds (measured when seeds_run is 100),
              ``estimated_seconds_all_cores_free``: 100 seeds' CPU time over the cores, the
              time on an otherwise idle machine, ``workers``}.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rvq import compiled
from rvq.agents import make_agent
from rvq.envs import bar_carry_v0
from rvq.envs.bar_carry import MASTER, SLAVE
from rvq.experiments.bar import BarConfig
from rvq.experiments.navigation import NavigationConfig
from rvq.runs import bar, navigation
from rvq.runs.engines import train_bar_seeds, train_navigation_seeds
from rvq.runs.pool import available_cores
from rvq.runs.warmup import ensure_compiled

NAVIGATION_AGENTS = ("rvq", "srv", "q4")
VECTOR_ENVS = 256
BAR_AGENTS = ("rvq", "srv", "q")


@dataclass(frozen=True)
class Budgets:
    """How much each row runs: larger budgets give steadier numbers. The defaults time each row for half a
    second or more on a 2-core machine: shorter windows let the machine's own swings decide a ratio of two rows."""

    user_steps: int = 100_000
    navigation_reference_episodes: int = 60
    navigation_fast_episodes: int = 16_000
    bar_reference_trials: int = 4
    bar_fast_trials: int = 300
    fast_seeds_per_core: int = 4
    estimate_seeds_per_core: int = 8
    vector_steps: int = 12_000
    """Steps of the whole vector environment (each VECTOR_ENVS sub-environment steps)."""


QUICK = Budgets(user_steps=3_000, navigation_reference_episodes=10, navigation_fast_episodes=200,
                bar_reference_trials=1, bar_fast_trials=20, fast_seeds_per_core=1, estimate_seeds_per_core=2,
                vector_steps=200)


class Timer:
    """Wall-clock and process CPU time of a block."""

    def __enter__(self) -> Timer:
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


# --- navigation ----------------------------------------------------------------------------

def steps_compiled(task: str) -> None:
    """Compile (or find cached) the agent's steps of ``task`` (rvq.runs.warmup's ``agent`` or ``batch``)."""
    if compiled.available():
        ensure_compiled((task,), now=True)


def navigation_user_loop(steps: int) -> tuple[int, Timer]:
    import gymnasium

    steps_compiled("agent")
    env = gymnasium.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, seed=0)
    obs, _ = env.reset(seed=0)
    agent.greedy(obs)  # loads the agent's steps, untimed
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


def _navigation_config(agent: str, episodes: int):
    return NavigationConfig(agent=agent, episodes=episodes, eval_every=episodes)


def navigation_reference(agent: str, episodes: int) -> tuple[int, Timer]:
    with Timer() as timer:
        run = navigation.train_seed(_navigation_config(agent, episodes), 0)
    return int(run.episodes["steps"].sum()), timer


def navigation_fast(agent: str, episodes: int, seeds: int, workers: int) -> tuple[int, Timer]:
    cfg = _navigation_config(agent, episodes)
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


# --- the bar ---------------------------------------------------------------------------------

def bar_user_loop(steps: int) -> tuple[int, Timer]:
    """Two rvq agents on ``bar_carry_v0.parallel_env(...)``; ``steps`` environment steps."""
    steps_compiled("agent")
    cfg = BarConfig()
    env = bar_carry_v0.parallel_env(**dataclasses.asdict(cfg.env))  # the experiment's env: the paper's slave state
    master, slave = (make_agent(cfg.agent, env.observation_space(name), env.action_space(name), agents.for_kind(cfg.agent),
                                seed=seed) for name, agents, seed in ((MASTER, cfg.master, 0), (SLAVE, cfg.slave, 1)))
    team = ((MASTER, master), (SLAVE, slave))
    obs, _ = env.reset(seed=0)
    for name, agent in team:
        agent.greedy(obs[name])  # loads the agent's steps, untimed
    with Timer() as timer:
        for _ in range(steps):
            actions = {name: agent.act(obs[name]) for name, agent in team}
            next_obs, rewards, terms, truncs, _ = env.step(actions)
            for name, agent in team:
                agent.update(obs[name], actions[name], rewards[name], next_obs[name], terms[name], truncs[name])
            obs = next_obs
            if terms[MASTER] or truncs[MASTER]:
                obs, _ = env.reset()
                master.reset()
                slave.reset()
    return 2 * steps, timer


def _bar_config(agent: str, trials: int):
    return BarConfig(agent=agent, trials=trials, eval_every=trials, eval_epsilon_episodes=1)


def bar_reference(agent: str, trials: int) -> tuple[int, Timer]:
    with Timer() as timer:
        run = bar.train_seed(_bar_config(agent, trials), None, 0)
    return 2 * int(run.episodes["steps"].sum()), timer


def bar_fast(agent: str, trials: int, seeds: int, workers: int) -> tuple[int, Timer]:
    cfg = _bar_config(agent, trials)
    train_bar_seeds(cfg, [0], engine="fast", workers=1)
    with Timer() as timer:
        runs = train_bar_seeds(cfg, range(seeds), engine="fast", workers=workers)
    return 2 * sum(int(r.episodes["steps"].sum()) for r in runs), timer


# --- native vector environments ------------------------------------------------------------

def vector_env_steps(env_id: str, num_envs: int, steps: int) -> tuple[int, Timer]:
    """Sub-environment steps of the native vector env under random actions, from a Python loop."""
    import gymnasium

    env = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    env.reset(seed=0)
    env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))  # compiles or loads the kernel, untimed
    with Timer() as timer:
        for _ in range(steps):
            env.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))
    env.close()
    return steps * num_envs, timer


def vector_agent_start(num_envs: int):
    """The batched row's native navigation vector env and batched rvq agent, their steps compiled or loaded
    (one untimed update): ``(env, agent, obs, learn)``, ready for the loop of :func:`navigation_vector_agent`."""
    import gymnasium

    steps_compiled("batch")
    # without infos, which an agent does not read (rvq.vector.navigation.NavigationVectorEnv)
    env = gymnasium.make_vec("rvq/Navigation-v0", num_envs=num_envs, vectorization_mode="vector_entry_point",
                             infos=False)
    agent = make_agent("rvq", env.single_observation_space, env.single_action_space, NavigationConfig().rvq, seed=0)
    obs, _ = env.reset(seed=0)
    learn = np.ones(num_envs, dtype=bool)
    agent.update(obs, agent.act(obs), np.zeros(num_envs), obs, ~learn, ~learn)
    return env, agent, obs, learn


def navigation_vector_agent(num_envs: int, steps: int) -> tuple[int, Timer]:
    """One batched rvq agent learning on the native navigation vector env, from a Python loop."""
    env, agent, obs, learn = vector_agent_start(num_envs)
    learnt = 0
    with Timer() as timer:
        for _ in range(steps):
            action = agent.act(obs)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated, learn=learn)
            learnt += int(learn.sum())
            learn = ~(terminated | truncated)
            obs = next_obs
    env.close()
    return learnt, timer


# --- the table ---------------------------------------------------------------------------------

def run(budgets: Budgets = Budgets(), *, full: bool = False, tasks: tuple[str, ...] = ("navigation", "bar"),
        report: Callable[[str], None] | None = None) -> dict:
    """Time every row; ``report`` is told each row's name before it runs (a progress line)."""
    cores = available_cores()
    machine = {"cores": cores, "load_average": os.getloadavg()[0], "python": platform.python_version(),
               "numpy": np.__version__, "numba": None}
    if compiled.available():
        import numba

        machine["numba"] = numba.__version__
    rows: list[dict] = []

    def add(task: str, agent: str, engine: str, workers: int, measure: Callable[[], tuple[int, Timer]]) -> None:
        if report is not None:
            report(f"{task} {agent} {engine} x{workers}")
        steps, timer = measure()
        rows.append({"task": task, "agent": agent, "engine": engine, "workers": workers, "steps": steps,
                     "seconds": timer.wall, "cpu_seconds": timer.cpu, "steps_per_second": steps / timer.wall,
                     "steps_per_cpu_second": steps / timer.cpu})

    b = budgets
    if "navigation" in tasks:
        add("navigation", "rvq", "user loop", 1, lambda: navigation_user_loop(b.user_steps))
        for agent in NAVIGATION_AGENTS:
            add("navigation", agent, "reference", 1, lambda: navigation_reference(agent, b.navigation_reference_episodes))
            if compiled.available():
                for workers in (1, cores):
                    add("navigation", agent, "fast", workers, lambda: navigation_fast(
                        agent, b.navigation_fast_episodes, b.fast_seeds_per_core * cores, workers))
        add("navigation", "random", "vector env", 1,
            lambda: vector_env_steps("rvq/Navigation-v0", VECTOR_ENVS, b.vector_steps))
        add("navigation", "rvq", "vector env + agent", 1,
            lambda: navigation_vector_agent(VECTOR_ENVS, b.vector_steps))
    if "bar" in tasks:
        add("bar", "rvq", "user loop", 1, lambda: bar_user_loop(b.user_steps // 2))
        for agent in BAR_AGENTS:
            add("bar", agent, "reference", 1, lambda: bar_reference(agent, b.bar_reference_trials))
            if compiled.available():
                for workers in (1, cores):
                    add("bar", agent, "fast", workers, lambda: bar_fast(
                        agent, b.bar_fast_trials, b.fast_seeds_per_core * cores, workers))
        add("bar", "random", "vector env", 1,
            lambda: vector_env_steps("rvq/BarCarryJoint-v0", VECTOR_ENVS, b.vector_steps))
    for row in rows:
        user = next(r for r in rows if r["task"] == row["task"] and r["engine"] == "user loop")
        row["vs_user_loop"] = row["steps_per_second"] / user["steps_per_second"]
    estimates = []
    if compiled.available() and "navigation" in tasks:
        seeds = 100 if full else b.estimate_seeds_per_core * cores
        for agent in ("rvq", "srv", "q4", "q8"):
            if report is not None:
                report(f"train navigation {agent} x{seeds} seeds")
            estimates.append(train_100_seeds(agent, seeds))
    return {"machine": machine, "rows": rows, "train_100_seeds": estimates}


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [f"{m['cores']} cores, load average {m['load_average']:.2f}, python {m['python']}, "
             f"numpy {m['numpy']}, numba {m['numba'] or 'not installed'}",
             f"{'task':10} {'agent':6} {'engine':10} {'workers':>7} {'agent-steps':>12} {'wall s':>7} {'cpu s':>7} "
             f"{'steps/s':>12} {'steps/cpu-s':>12} {'x user':>8}"]
    for r in result["rows"]:
        lines.append(f"{r['task']:10} {r['agent']:6} {r['engine']:10} {r['workers']:>7} {r['steps']:>12,} "
                     f"{r['seconds']:>7.2f} {r['cpu_seconds']:>7.2f} {r['steps_per_second']:>12,.0f} "
                     f"{r['steps_per_cpu_second']:>12,.0f} {r['vs_user_loop']:>8.1f}")
    for e in result["train_100_seeds"]:
        how = "measured" if e["seeds_run"] == 100 else f"from {e['seeds_run']} seeds"
        lines.append(f"rvq train navigation --agent {e['agent']} --seeds 100 --episodes 1000 (fast, {e['workers']} "
                     f"cores): {e['estimated_seconds']:.1f} s ({how}); "
                     f"{e['estimated_seconds_all_cores_free']:.1f} s with the cores to itself")
    return "\n".join(lines)
