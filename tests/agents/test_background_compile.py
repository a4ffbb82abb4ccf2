"""engine auto on a cold cache: the agent runs its readable steps while one process compiles, then switches.

The compiling process is stubbed (:class:`Processes`): each holds its lock file as a started
process would, through a duplicate of the open lock, until the test ends it. The compiled steps the
agent switches to are the real ones (loaded from numba's cache, as tests/agents/test_compiled_agent.py's).
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq import compiled
from rvq.agents import RVQConfig, SRVQConfig, load_agent, make_agent
from rvq.agents import background_compile as bc
from rvq.agents.compile_steps import smallest_agent
from rvq.agents.inputs import F32
from tests.agents.point_mass4 import ENV_ID
from tests.agents.test_compiled_agent import assert_same_tables
from tests.same_bits import assert_jit_on, assert_same_bits

numba = pytest.importorskip("numba", reason="the compiled agent needs numba (pip install -e '.[fast]')")
fcntl = pytest.importorskip("fcntl", reason="the background compile's lock is an flock (POSIX)")


class Process:
    """What Compile reads of a started process."""

    returncode = None

    def poll(self):
        return self.returncode


class Processes:
    """The compiling processes, stubbed: each holds its lock until :meth:`end`; ``compiled``: what the cache has."""

    def __init__(self) -> None:
        self.started: list[str] = []
        self.held: dict[str, int] = {}
        self.compiled: set[str] = set()

    def cached(self, k, task: str) -> bool:
        return task in self.compiled

    def start(self, task: str, lock_fd: int, log: Path) -> Process:
        self.started.append(task)
        self.held[task] = os.dup(lock_fd)  # as the process inherits it: the lock stays taken while it lives
        return Process()

    def end(self, task: str, *, cached: bool = True) -> None:
        os.close(self.held.pop(task))
        if cached:
            self.compiled.add(task)


@pytest.fixture
def processes(monkeypatch, tmp_path):
    assert_jit_on()
    monkeypatch.setenv(bc.SWITCH, "1")
    monkeypatch.setattr(bc, "_COMPILES", {})
    monkeypatch.setattr(bc, "CHECK_SECONDS", 0.0)  # look at every act
    monkeypatch.setattr(bc, "lock_path", lambda task: tmp_path / f"compiling-{task}.lock")
    stub = Processes()
    monkeypatch.setattr(bc, "cached", stub.cached)
    monkeypatch.setattr(bc, "start_process", stub.start)
    yield stub
    for fd in stub.held.values():
        os.close(fd)


def test_every_agent_has_the_numba_type_of_the_agent_the_background_compiles():
    """One compile serves all: the compiled steps are compiled for the agent structure's type."""
    typeof = numba.typeof
    smallest = typeof(smallest_agent()[0]._state)
    env = gym.make("rvq/Navigation-v0")
    navigation = (env.observation_space, env.action_space)
    box5, box2 = (gym.spaces.Box(-np.ones(d, np.float32), np.ones(d, np.float32)) for d in (5, 2))
    product = dict(grid=5, commands=3, command_layout="product")
    for kind, cfg, spaces in [("q", None, navigation), ("srv", SRVQConfig(critic="ml", q_features="cell"), navigation),
                              ("rvq", RVQConfig(features="tiles", tilings=8, **product), (box5, box2)),
                              ("rvq", RVQConfig(memory=1000, trace_lambda=0.9, **product), (box5, box2))]:
        agent = make_agent(kind, *spaces, cfg, seed=np.random.default_rng(1))
        assert typeof(agent._state) == smallest, (kind, cfg)


def test_an_agent_switches_to_its_compiled_steps_mid_episode_with_the_same_bits(processes, capsys):
    env = gym.make("rvq/Navigation-v0", heading_noise=0.05)
    traces, agents = [], []
    for engine in ("auto", "reference"):
        agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(commands=8), seed=4,
                           engine=engine)
        trace, (obs, _), since_reset = [], env.reset(seed=5), 0
        for t in range(500):
            if engine == "auto" and t == 150:
                assert agent.compiling and processes.started == ["agent"]
                assert since_reset > 0  # mid-episode
                processes.end("agent")
            action = agent.greedy(obs) if t % 7 == 3 else agent.act(obs)
            if engine == "auto":
                assert agent.compiling == (t < 150)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated)
            trace.append(action.copy())
            obs, since_reset = next_obs, since_reset + 1
            if terminated or truncated:
                (obs, _), since_reset = env.reset(), 0
                agent.reset()
        traces.append(np.array(trace))
        agents.append(agent)
    assert F32 in agents[0]._single.act  # the compiled steps (the readable ones take float64 alone)
    assert processes.started == ["agent"]
    assert_same_bits(traces[0], traces[1], "actions")
    assert_same_tables(*agents)
    assert "runs its readable steps while the agent's steps compile in a background process" in capsys.readouterr().err


def test_a_batched_agent_pickled_while_it_waits_switches_with_the_same_bits(processes, tmp_path):
    n, traces, agents = 4, [], []
    for engine in ("auto", "reference"):
        envs = gym.make_vec("rvq/Navigation-v0", num_envs=n, vectorization_mode="vector_entry_point",
                            max_episode_steps=80)
        agent = make_agent("srv", envs.single_observation_space, envs.single_action_space, SRVQConfig(commands=4),
                           seed=2, engine=engine)
        obs, _ = envs.reset(seed=4)
        autoreset, trace = np.zeros(n, dtype=bool), []
        for t in range(200):
            if engine == "auto" and t == 60:
                assert agent.compiling
                agent.save(tmp_path / "agent.npz")
                assert_same_tables(load_agent(tmp_path / "agent.npz"), agent)
                agent = pickle.loads(pickle.dumps(agent))  # the copy waits for the same compile
            if engine == "auto" and t == 130:
                processes.end("batch")
            action = agent.greedy(obs) if t % 9 == 4 else agent.act(obs)
            next_obs, reward, terminated, truncated, _ = envs.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated, learn=~autoreset)
            autoreset = terminated | truncated
            trace.append(action)
            obs = next_obs
        traces.append(np.array(trace))
        agents.append(agent)
    assert processes.started == ["batch"]
    assert not agents[0].compiling and F32 in agents[0]._batch.act
    assert agents[0]._single is None
    assert_same_bits(traces[0], traces[1], "actions")
    assert_same_tables(*agents)


def test_learn_switches_inside_its_loop_with_the_same_bits(processes):
    agents = [make_agent("rvq", gym.make(ENV_ID), seed=3, engine=engine) for engine in ("auto", "reference")]

    def end_at_step_100(step):
        if step["timestep"] == 100:
            assert step["agent"].compiling
            processes.end("agent")

    agents[0].learn(300, callback=end_at_step_100)
    agents[1].learn(300)
    assert processes.started == ["agent"] and not agents[0].compiling
    assert_same_tables(*agents)


def test_agents_and_processes_share_one_compile_and_a_failed_one_blocks_no_other(processes, capsys):
    k = compiled.kernels()
    first = bc.aside(k, "agent")
    assert bc.aside(k, "agent") is first and processes.started == ["agent"]  # another agent of this process
    bc._COMPILES.clear()  # another process: it finds the lock taken and waits for that compile
    other = bc.aside(k, "agent")
    assert other is not first and processes.started == ["agent"]
    assert not other.ready(k)
    processes.end("agent", cached=False)  # the compile died: its lock went with it
    assert not other.ready(k) and processes.started == ["agent", "agent"]  # so this one compiles, once
    processes.end("agent", cached=False)
    assert not other.ready(k) and other.state == "failed"
    assert "ended without them" in capsys.readouterr().err
    assert bc.aside(k, "agent") is other  # an agent built later keeps its readable steps too, without waiting


def test_a_finished_compile_is_bound_at_once(processes):
    k = compiled.kernels()
    processes.compiled.add("agent")
    assert bc.aside(k, "agent") is None and processes.started == []


def test_the_switch_off_and_engine_fast_compile_in_the_process(processes, monkeypatch, capsys):
    k = compiled.kernels()
    monkeypatch.setenv(bc.SWITCH, "0")
    assert not bc.enabled() and bc.aside(k, "agent") is None
    monkeypatch.setenv(bc.SWITCH, "1")
    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, seed=0, engine="fast")
    agent.act(env.reset(seed=0)[0])
    assert processes.started == [] and not agent.compiling and F32 in agent._single.act
    assert "compiling the agent's steps for this machine" in capsys.readouterr().err


def test_engine_reference_never_touches_the_compiled_engine(processes, monkeypatch):
    monkeypatch.setattr(compiled, "kernels", lambda: pytest.fail("the reference agent asked for the kernels"))
    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, seed=0, engine="reference")
    obs = env.reset(seed=0)[0]
    agent.act(obs)
    agent.act(np.stack([obs, obs]))
    assert processes.started == [] and not agent.compiling


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="reads the process's files in /proc")
def test_the_process_holds_its_lock_and_none_of_the_parents_files(tmp_path, monkeypatch):
    """A started process, its command replaced by a sleep: its stdio, its lock, and the lock after it is killed."""
    real = subprocess.Popen
    monkeypatch.setattr(bc.subprocess, "Popen",
                        lambda args, **kw: real([sys.executable, "-c", "import time; time.sleep(600)"], **kw))
    lock = tmp_path / "compiling-agent.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as Compile.start takes it
    process = bc.start_process("agent", fd, lock.with_suffix(".log"))
    os.close(fd)
    try:
        files = {n: Path(os.readlink(f"/proc/{process.pid}/fd/{n}")) for n in (0, 1, 2)}
        log = lock.with_suffix(".log").resolve()
        assert files == {0: Path(os.devnull).resolve(), 1: log, 2: log}
        assert bc.taken(lock)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert not bc.taken(lock)  # a killed compile leaves no lock behind


def test_the_process_runs_this_rvq_with_the_background_compile_off(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(bc.subprocess, "Popen", lambda args, **kw: seen.update(args=args, **kw))
    bc.start_process("batch", 7, tmp_path / "log")
    assert seen["args"][1:] == ["-m", "rvq.agents.compile_steps", "batch"] and seen["pass_fds"] == (7,)
    assert seen["env"][bc.SWITCH] == "0" and seen["stdin"] == subprocess.DEVNULL
    assert seen["env"]["PYTHONPATH"].split(os.pathsep)[0] == str(Path(rvq.__file__).resolve().parent.parent)
