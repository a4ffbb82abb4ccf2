"""Compiling the fast engine ahead of a run: what is cached is known, and compiling fills the cache."""

from __future__ import annotations

import dataclasses
import inspect
import re

import pytest

numba = pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq import compiled  # noqa: E402
from rvq.cli.main import main  # noqa: E402
from rvq.runs import warmup  # noqa: E402
from rvq.compiled.cache import is_compiled  # noqa: E402


@pytest.fixture(scope="module")
def all_compiled():
    for task in warmup.TASKS:
        warmup.compile_task(task)


def test_every_entry_kernel_is_a_kernel_of_the_engine():
    k = compiled.kernels()
    for names in warmup.KERNELS.values():
        for name in names:
            assert callable(getattr(k, name))


def test_after_compiling_nothing_is_missing(all_compiled):
    assert warmup.missing() == []
    assert all(is_compiled(getattr(compiled.kernels(), n)) for names in warmup.KERNELS.values() for n in names)


def test_a_kernel_never_called_is_not_compiled():
    @numba.njit(cache=False)
    def never_called(x):
        return x

    assert not is_compiled(never_called)
    never_called(1)
    assert is_compiled(never_called)


def test_nothing_to_compile_is_said_and_done_quietly(all_compiled):
    heard = []
    assert warmup.ensure_compiled(note=heard.append) == {}
    assert heard == []


def test_several_tasks_compile_in_processes_of_their_own(all_compiled, monkeypatch):
    # the kernels are cached, so each process only loads them: this checks the processes' plumbing
    monkeypatch.setattr(warmup, "missing", lambda tasks: list(tasks))
    monkeypatch.setattr(warmup, "available_cores", lambda: 2)
    heard = []
    seconds = warmup.ensure_compiled(note=heard.append)
    assert sorted(seconds) == sorted(warmup.TASKS)
    assert all(s > 0 for s in seconds.values())
    assert len(heard) == 1 and "navigation and bar" in heard[0]


def test_one_task_compiles_on_first_call_unless_asked_now(all_compiled, monkeypatch):
    monkeypatch.setattr(warmup, "missing", lambda tasks: list(tasks))
    assert warmup.ensure_compiled(("bar",)) == {}
    assert list(warmup.ensure_compiled(("bar",), now=True)) == ["bar"]


def test_an_unknown_task_is_refused():
    with pytest.raises(ValueError, match="no fast kernels for task 'gym'"):
        warmup.compile_task("gym")


def test_rvq_compile_says_what_it_did(all_compiled, capsys):
    assert main(["compile"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:-1] == ["navigation: already compiled", "bar: already compiled", "agent: already compiled",
                          "batch: already compiled", "vector: already compiled"]
    assert re.fullmatch(r"total: \d+ s wall, \d+ s of CPU \(this process and its compiling processes\)", lines[-1])


def test_rvq_compile_counts_the_cpu_of_its_compiling_processes():
    import os

    from rvq.cli.compile_kernels import cpu_seconds

    before = cpu_seconds()
    pid = os.fork()
    if pid == 0:
        sum(i * i for i in range(2_000_000))  # CPU spent in the child only
        os._exit(0)
    os.waitpid(pid, 0)
    assert cpu_seconds() > before
    own = os.times()
    assert cpu_seconds() - (own.user + own.system) > 0  # the child's share


def test_the_smallest_runs_are_the_experiments_defaults():
    # the engine cannot import the experiments, so it spells their defaults out: keep them in step
    from rvq.experiments.bar import BarConfig, BarEnvConfig
    from rvq.envs.navigation import NavigationEnv
    from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig

    assert warmup.NAVIGATION_AGENT == NavigationConfig().rvq and NavigationConfig().agent == "rvq"
    env_defaults = dataclasses.asdict(NavigationEnvConfig())
    del env_defaults["max_episode_steps"]
    # the moving goal's keys are MovingGoalEnv's (rvq.envs.moving_goal), which goal_motion = "none" does not build
    moving = {name: env_defaults.pop(name) for name in ("goal_motion", "goal_path", "goal_speed",
                                                          "goal_jump_probability", "goal_start")}
    signature = inspect.signature(NavigationEnv).parameters
    assert env_defaults == {name: signature[name].default for name in env_defaults}  # so NavigationEnv() is it
    from rvq.envs.moving_goal import MovingGoalEnv
    assert moving.pop("goal_motion") == "none"
    moving_signature = inspect.signature(MovingGoalEnv).parameters
    assert moving == {name: moving_signature[name].default for name in moving}
    bar = BarConfig()
    assert (warmup.MASTER_AGENT, warmup.SLAVE_AGENT) == (bar.master.rvq, bar.slave.rvq) and bar.agent == "rvq"
    smallest = warmup.SmallestBar()
    assert dataclasses.asdict(smallest.env) == dataclasses.asdict(BarEnvConfig(max_cycles=2))
    for name in ("eval_epsilon", "master_shares_violations", "freeze_master", "master_skips_team_undo"):
        assert getattr(smallest, name) == getattr(bar, name)
