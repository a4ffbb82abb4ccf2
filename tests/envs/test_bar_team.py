"""The bar task for N robots: the two-robot task unchanged, bit for bit, and the API checkers for N = 2, 3, 4, 6."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, render_test

from rvq.envs import bar_carry_v0
from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.bar_chain import chain_step, describe_robot
from rvq.envs.bar_joint import BarCarryJointEnv
from rvq.envs.bar_rules import MASTER, SLAVE, bar_step, describe_violation
from rvq.errors import ActionError, ConfigError

TRACE = Path(__file__).with_name("bar_two_robot_trace.json")
TEAMS = [2, 3, 4, 6]
HETEROGENEOUS_AGENT_WARNINGS = ("Agents have different observation space sizes", "Observations are different shapes")


def _trace_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bar_two_robot_trace", TRACE.with_suffix(".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(autouse=True)
def headless_matplotlib():
    import matplotlib.pyplot as plt

    plt.switch_backend("Agg")
    yield
    plt.close("all")


def test_two_robots_replay_the_recorded_trace_bit_for_bit():
    recorded = json.loads(TRACE.read_text(encoding="utf-8"))
    trace = _trace_module()
    assert len(recorded["cases"]) == len(trace.CASES) == 4
    for i, case in enumerate(recorded["cases"]):
        replayed = trace.record(case["kwargs"], i)
        assert replayed["actions"] == case["actions"]
        assert len(replayed["events"]) == len(case["events"]) > trace.STEPS
        for t, (got, expected) in enumerate(zip(replayed["events"], case["events"])):
            assert got == expected, (i, t)
    steps = [e["step"] for c in recorded["cases"] for e in c["events"] if "step" in e]
    # the trace is worth comparing: violations, rewards of both signs and episode ends are in it
    assert any(s[4][SLAVE]["violation"] for s in steps) and any(s[4][MASTER]["violation"] for s in steps)
    assert any(s[1][SLAVE] > 0.5 for s in steps) and any(s[3][MASTER] for s in steps)


def test_two_robots_are_the_default_and_the_paper_agents():
    env = BarCarryEnv()
    assert env.n_robots == 2 and env.possible_agents == [MASTER, SLAVE]


@pytest.mark.parametrize("n", TEAMS)
def test_parallel_api(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(bar_carry_v0.parallel_env(n_robots=n, heading_noise=0.1), num_cycles=200)


@pytest.mark.parametrize("n", TEAMS)
def test_aec_api(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for message in HETEROGENEOUS_AGENT_WARNINGS:
            warnings.filterwarnings("ignore", message=message)
        api_test(bar_carry_v0.env(n_robots=n), num_cycles=200)


@pytest.mark.parametrize("n", TEAMS)
def test_render_test(n):
    render_test(lambda render_mode: bar_carry_v0.env(render_mode=render_mode, n_robots=n))


_TEST_ID = "rvq-test/BarCarryJointTeam-v0"
if _TEST_ID not in gymnasium.registry:
    gymnasium.register(id=_TEST_ID, entry_point="rvq.envs.bar_joint:BarCarryJointEnv")


@pytest.mark.parametrize("n", TEAMS)
def test_joint_env_passes_gymnasium_checker(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(_TEST_ID, n_robots=n, heading_noise=0.1, start_noise=5.0)
        check_env(env.unwrapped)
    assert env.action_space.shape == (n,)
    assert env.observation_space.shape == (2 + 5 * (n - 1),)


@pytest.mark.parametrize("n", TEAMS)
def test_supersuit_wrappers(n):
    ss = pytest.importorskip("supersuit")
    env = ss.pad_observations_v0(bar_carry_v0.parallel_env(n_robots=n, max_cycles=20))
    env = ss.pad_action_space_v0(env)
    observations, _ = env.reset(seed=0)
    assert {o.shape for o in observations.values()} == {(5,)}
    vector = ss.pettingzoo_env_to_vec_env_v1(env)
    vector = ss.concat_vec_envs_v1(vector, 2, num_cpus=0, base_class="gymnasium")
    obs, _ = vector.reset(seed=0)
    assert obs.shape == (2 * n, 5)
    for _ in range(25):
        obs, rewards, terminations, truncations, infos = vector.step(np.zeros((2 * n, 1), np.float32))
    assert obs.shape == (2 * n, 5) and rewards.shape == (2 * n,)
    vector.close()
