"""Compiling the fast engine ahead of a run: what is cached is known, and compiling fills the cache."""

from __future__ import annotations

import dataclasses
import re

import pytest

numba = pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq import compiled  # noqa: E402
from rvq.cli.main import main  # noqa: E402
from rvq.compiled.cache import is_compiled  # noqa: E402
from rvq.experiments.bar import BarConfig  # noqa: E402
from rvq.experiments.navigation import NavigationConfig  # noqa: E402
from rvq.runs import warmup  # noqa: E402


SAMPLES = {"navigation": NavigationConfig(), "bar": BarConfig()}


@pytest.fixture(scope="module")
def all_compiled():
    for task in warmup.TASKS:
        warmup.compile_task(task, SAMPLES.get(task))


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
    assert warmup.ensure_compiled(samples=SAMPLES, note=heard.append) == {}
    assert heard == []


def test_several_tasks_compile_in_processes_of_their_own(all_compiled, monkeypatch):
    # the kernels are cached, so each process only loads them: this checks the processes' plumbing
    monkeypatch.setattr(warmup, "missing", lambda tasks: list(tasks))
    monkeypatch.setattr(warmup, "available_cores", lambda: 2)
    heard = []
    seconds = warmup.ensure_compiled(samples=SAMPLES, note=heard.append)
    assert sorted(seconds) == sorted(warmup.TASKS)
    assert all(s > 0 for s in seconds.values())
    assert len(heard) == 1 and "navigation and bar" in heard[0]


def test_tasks_that_share_rules_share_a_process_when_cores_are_fewer_than_tasks():
    every = list(warmup.TASKS)
    assert warmup.processes(every, 2) == [["agent", "batch"], ["navigation", "bar", "vector"]]
    assert warmup.processes(every, 5) == [[task] for task in every]
    assert warmup.processes(every, 1) == [every]
    assert warmup.processes(["bar", "agent"], 2) == [["bar"], ["agent"]]
    assert warmup.processes(["bar", "agent", "navigation"], 2) == [["agent"], ["bar", "navigation"]]
    assert sorted(t for group in warmup.GROUPS for t in group) == sorted(warmup.TASKS)
    assert warmup.processes(["agent", "agent"], 2) == [["agent"]]  # a task asked twice compiles once
    assert warmup.processes([], 1) == warmup.processes([], 2) == []


def test_one_task_compiles_on_first_call_unless_asked_now(all_compiled, monkeypatch):
    monkeypatch.setattr(warmup, "missing", lambda tasks: list(tasks))
    assert warmup.ensure_compiled(("bar",), samples=SAMPLES) == {}
    assert list(warmup.ensure_compiled(("bar",), samples=SAMPLES, now=True)) == ["bar"]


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


def test_the_run_kernels_compile_for_a_run_given():
    with pytest.raises(ValueError, match="the navigation and bar kernels compile for a run: pass its config"):
        warmup.ensure_compiled(("navigation", "bar", "agent"), samples={})
    with pytest.raises(ValueError, match="the bar kernels compile for a run"):
        warmup.compile_task("bar")


def test_a_bar_run_compiles_its_masters_navigation_kernels_from_its_own_config(all_compiled, monkeypatch):
    # the master's pretraining runs the navigation kernels on the master alone: built from the bar's config
    built = []
    monkeypatch.setattr(warmup.fast_runs, "run_navigation", lambda agent, env, *a, **kw: built.append((agent, env)))
    warmup.compile_task("navigation", BarConfig())
    (agent, env), = built
    assert agent.config == BarConfig().master.rvq and type(env).__name__ == "NavigationEnv"
    warmup.compile_task("navigation", NavigationConfig(rvq=dataclasses.replace(NavigationConfig().rvq, commands=6)))
    assert built[1][0].config.commands == 6
