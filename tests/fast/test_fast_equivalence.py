"""The compiled engine trains exactly what the reference trains.

Each case is a short navigation run on both engines; the episode arrays, the checkpoint
metrics (NaN where a policy failed) and every array of the saved agents must be equal to
the last bit. The cases cover each agent and every option that takes a different code
path in the kernels.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.agents import QConfig, RVQConfig, SRVQConfig  # noqa: E402
from rvq.experiments.engines import train_navigation_seed, train_navigation_seeds  # noqa: E402
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig  # noqa: E402

# Short runs on a short task (near_goal.toml: the default goal, a nearer start, one box),
# so that a few episodes both reach the goal and miss it.
NEAR_GOAL = str(Path(__file__).with_name("near_goal.toml"))
SHORT = dict(episodes=12, eval_every=4, eval_epsilon_episodes=2)
SHORT_ENV = dict(max_episode_steps=80, step_length=40.0, layout=NEAR_GOAL)
SEED = 3


def config(agent: str, *, env: dict | None = None, q: dict | None = None, srv: dict | None = None,
           rvq: dict | None = None, **run) -> NavigationConfig:
    return NavigationConfig(
        agent=agent, **{**SHORT, **run}, env=NavigationEnvConfig(**{**SHORT_ENV, **(env or {})}),
        q=QConfig(**(q or {})), srv=SRVQConfig(**(srv or {})), rvq=RVQConfig(**(rvq or {})))


CASES = {
    "q4": config("q4"),
    "q8": config("q8"),
    "srv": config("srv"),
    "rvq": config("rvq"),
    "q4-fcmac": config("q4", q=dict(q_features="fcmac")),
    "q8-fcmac-tilings3": config("q8", q=dict(q_features="fcmac", tilings=3)),
    "q4-cell-tilings3-boltzmann-behaviour": config("q4", q=dict(tilings=3, exploration="boltzmann",
                                                                 target="behaviour")),
    "q8-boltzmann": config("q8", q=dict(exploration="boltzmann", temperature=0.02)),
    "q8-epsilon-behaviour": config("q8", q=dict(target="behaviour")),
    "q4-moved-no-unstick": config("q4", q=dict(q_update="moved", greedy_unstick=False)),
    "rvq-paper": config("rvq", rvq=dict(reinforcement="paper")),
    "rvq-td": config("rvq", rvq=dict(reinforcement="td")),
    "rvq-r-max-decay": config("rvq", rvq=dict(r_max_decay=0.1)),
    "rvq-r-max-refresh": config("rvq", rvq=dict(r_max_refresh=0.3, sigma_min=0.05)),
    "rvq-boltzmann-behaviour": config("rvq", rvq=dict(exploration="boltzmann", target="behaviour")),
    "rvq-fcmac-tilings3": config("rvq", rvq=dict(q_features="fcmac", tilings=3)),
    "rvq-cell-tilings3": config("rvq", rvq=dict(tilings=3)),
    "rvq-one-command-fcmac-tilings2": config("rvq", rvq=dict(commands=1, q_features="fcmac", tilings=2)),
    "rvq-noise": config("rvq", env=dict(heading_noise=0.2, distance_noise=0.3)),
    "rvq-q-first": config("rvq", q_first_episodes=12),
    "rvq-moved": config("rvq", rvq=dict(q_update="moved")),
    "rvq-polar": config("rvq", env=dict(observation="polar")),
    "q4-cluttered-bump-ends": config("q4", env=dict(layout="cluttered", bump_terminates=True)),
    "rvq-default-layout": config("rvq", env=dict(layout="default", step_length=20.0, max_episode_steps=150)),
    "srv-paper": config("srv", srv=dict(reinforcement="paper")),
    "srv-advantage": config("srv", srv=dict(reinforcement="advantage")),
    "srv-ml": config("srv", srv=dict(critic="ml")),
    "srv-ml-fcmac-tilings3": config("srv", srv=dict(critic="ml", q_features="fcmac", tilings=3)),
    "srv-lms-fcmac-tilings3-noise": config("srv", srv=dict(q_features="fcmac", tilings=3),
                                           env=dict(heading_noise=0.1, distance_noise=0.1)),
    "srv-boltzmann-q-first": config("srv", srv=dict(exploration="boltzmann"), q_first_episodes=10),
}


def assert_same_run(reference, fast) -> None:
    assert reference.seed == fast.seed
    assert reference.episodes.keys() == fast.episodes.keys()
    for name, column in reference.episodes.items():
        assert column.dtype == fast.episodes[name].dtype, name
        np.testing.assert_array_equal(fast.episodes[name], column, err_msg=name)
    assert reference.first_success == fast.first_success
    assert len(reference.checkpoints) == len(fast.checkpoints)
    for ref_point, fast_point in zip(reference.checkpoints, fast.checkpoints):
        assert list(ref_point) == list(fast_point)
        for key, value in ref_point.items():
            other = fast_point[key]
            both_nan = isinstance(value, float) and math.isnan(value) and math.isnan(other)
            assert both_nan or value == other, (ref_point["episode"], key, value, other)


def assert_same_agent_files(reference_path: str, fast_path: str) -> None:
    with np.load(reference_path) as ref, np.load(fast_path) as fast:
        assert sorted(ref.files) == sorted(fast.files)
        assert json.loads(str(ref["meta"])) == json.loads(str(fast["meta"]))
        for name in ref.files:
            if name != "meta":
                np.testing.assert_array_equal(fast[name], ref[name], err_msg=name)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each case on both engines, once: {name: (reference, fast)} with the agents saved."""
    root = tmp_path_factory.mktemp("agents")
    cache: dict = {}

    def run(name: str):
        if name not in cache:
            cfg = CASES[name]
            cache[name] = (train_navigation_seed(cfg, SEED, root / name / "reference", engine="reference"),
                           train_navigation_seed(cfg, SEED, root / name / "fast", engine="fast"))
        return cache[name]

    return run


@pytest.mark.parametrize("name", list(CASES))
def test_fast_engine_trains_exactly_the_reference_run(name, runs):
    reference, fast = runs(name)
    assert_same_run(reference, fast)
    assert_same_agent_files(reference.agent_path, fast.agent_path)


def test_cases_reach_the_goal_and_miss_it_so_every_metric_is_compared(runs):
    # a case that never succeeds compares only NaN with NaN at its checkpoints
    fast_runs = [runs(name)[1] for name in CASES]
    successes = np.concatenate([r.episodes["success"] for r in fast_runs])
    assert successes.any() and not successes.all()
    for policy in ("greedy", "greedy_plain", "epsilon"):
        rates = {c[f"{policy}_success"] for r in fast_runs for c in r.checkpoints}
        assert 0.0 in rates and max(rates) > 0.0, policy


def test_comparison_sees_a_one_seed_difference(runs):
    reference = runs("rvq")[0]
    other_seed = train_navigation_seed(CASES["rvq"], SEED + 1, engine="fast")
    with pytest.raises(AssertionError):
        assert_same_run(reference, dataclasses.replace(other_seed, seed=SEED))


def test_seeds_do_not_depend_on_the_number_of_threads():
    cfg = CASES["srv"]
    one = train_navigation_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=1)
    two = train_navigation_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=2)
    for a, b in zip(one, two):
        assert_same_run(a, b)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["q4", "q8-fcmac-tilings3", "srv-ml", "rvq", "rvq-noise", "rvq-r-max-refresh"])
def test_fast_engine_matches_long_runs_on_many_seeds(name, tmp_path):
    # the paper's task at full length: hundreds of steps per episode, values far from their start
    cfg = dataclasses.replace(CASES[name], episodes=150, eval_every=50, eval_epsilon_episodes=10,
                              env=dataclasses.replace(CASES[name].env, layout="default", step_length=20.0,
                                                      max_episode_steps=500))
    for seed in range(3):
        reference = train_navigation_seed(cfg, seed, tmp_path / f"r{seed}", engine="reference")
        fast = train_navigation_seed(cfg, seed, tmp_path / f"f{seed}", engine="fast")
        assert_same_run(reference, fast)
        assert_same_agent_files(reference.agent_path, fast.agent_path)
