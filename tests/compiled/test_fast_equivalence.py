"""The compiled engine trains exactly what the reference trains.

Each case is a short navigation run on both engines; the episode arrays, the checkpoint
metrics (NaN where a policy failed) and every array of the saved agents must be equal to
the last bit. The cases cover each agent and every option that takes a different code
path in the kernels.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.errors import NumericError  # noqa: E402
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig  # noqa: E402
from rvq.runs.engines import train_navigation_seed, train_navigation_seeds  # noqa: E402
from tests.same_bits import assert_same_bits  # noqa: E402

# Short runs on a short task (near_goal.toml: the default goal, a nearer start, one box),
# so that a few episodes both reach the goal and miss it.
NEAR_GOAL = str(Path(__file__).with_name("near_goal.toml"))
SHORT = dict(episodes=12, eval_every=4, eval_epsilon_episodes=2)
SHORT_ENV = dict(max_episode_steps=80, step_length=40.0, layout=NEAR_GOAL)
SEED = 3


def config(agent: str, *, env: dict | None = None, q: dict | None = None, srv: dict | None = None,
           rvq: dict | None = None, **run) -> NavigationConfig:
    """A short run of ``agent``: the navigation defaults with the given fields replaced."""
    defaults = NavigationConfig()
    return NavigationConfig(
        agent=agent, **{**SHORT, **run}, env=NavigationEnvConfig(**{**SHORT_ENV, **(env or {})}),
        q=dataclasses.replace(defaults.q, **(q or {})), srv=dataclasses.replace(defaults.srv, **(srv or {})),
        rvq=dataclasses.replace(defaults.rvq, **(rvq or {})))


CELL = dict(q_features="cell")  # the paper's Q table over home cells (the default is FCMAC memberships)
NOISE = dict(heading_noise=0.2, distance_noise=0.3)

CASES = {
    # each agent as rvq train navigation runs it; long enough to reach the goal greedily
    "q4": config("q4", episodes=24),
    "q8": config("q8", episodes=24),
    "srv": config("srv", episodes=24),
    "rvq": config("rvq", episodes=24),
    # Q on home cells, and the paper's literal RVQ
    "q4-cell": config("q4", q=CELL),
    "srv-cell": config("srv", srv=CELL),
    "rvq-cell": config("rvq", rvq=CELL),
    "rvq-paper-unit": config("rvq", rvq=dict(CELL, commands=4, reinforcement="paper", r_max_refresh=0.0)),
    # tilings: weighted rows summed pairwise from 8 terms on, tiling 0 renormalised on cells
    "q8-tilings3": config("q8", q=dict(tilings=3)),
    "rvq-tilings3": config("rvq", rvq=dict(tilings=3)),
    "rvq-cell-tilings3": config("rvq", rvq=dict(CELL, tilings=3)),
    "rvq-one-command-tilings2": config("rvq", rvq=dict(commands=1, tilings=2)),
    # tile coding (rvq.features.tiles): one tile per tiling, over every dimension or also each alone
    "q8-tiles8": config("q8", q=dict(features="tiles", tilings=8)),
    "rvq-tiles4-single-normalised": config("rvq", rvq=dict(features="tiles", tilings=4, tile_groups="single",
                                                           q_step="normalised")),
    "rvq-fcmac-asymmetric-tilings4": config("rvq", rvq=dict(tilings=4, offsets="asymmetric")),
    # exploration and the target policy of V
    "q8-cell-boltzmann": config("q8", q=dict(CELL, exploration="boltzmann", temperature=0.02)),
    "q8-epsilon-behaviour": config("q8", q=dict(target="behaviour")),
    "q4-cell-tilings3-boltzmann-behaviour": config("q4", q=dict(CELL, tilings=3, exploration="boltzmann",
                                                                 target="behaviour")),
    "rvq-boltzmann-behaviour": config("rvq", rvq=dict(exploration="boltzmann", target="behaviour")),
    "q4-moved-unstick": config("q4", q=dict(q_update="moved", greedy_unstick=True)),
    "rvq-moved": config("rvq", rvq=dict(q_update="moved")),
    # the sojourn-time (semi-Markov) Q update, and the units' reward scale
    "q8-sojourn": config("q8", q=dict(sojourn=True)),
    "rvq-sojourn-cell": config("rvq", rvq=dict(CELL, sojourn=True)),
    "rvq-sojourn-tilings3-reward-scale": config("rvq", rvq=dict(sojourn=True, tilings=3, reward_scale=0.37)),
    "q8-normalised-step": config("q8", q=dict(q_step="normalised")),
    "rvq-normalised-step-sojourn": config("rvq", rvq=dict(q_step="normalised", sojourn=True)),
    "srv-reward-scale": config("srv", srv=dict(reward_scale=2.5)),
    # how a step that left the observation unchanged bootstraps (rvq.units.qlearning.stuck_value)
    "rvq-stuck-repeat": config("rvq", rvq=dict(stuck_target="repeat")),
    "q4-cell-stuck-switch": config("q4", q=dict(CELL, stuck_target="switch")),
    # exploring steps at the recorded action
    "rvq-mean-offset": config("rvq", rvq=dict(mean_offset_rate=0.3)),
    "rvq-centre-gate": config("rvq", rvq=dict(centre_rate=0.3, mean_offset_rate=0.3)),
    # the units' reinforcement and the stale-record remedies
    "rvq-paper": config("rvq", rvq=dict(reinforcement="paper")),
    "rvq-td": config("rvq", rvq=dict(reinforcement="td")),
    "rvq-r-max-decay": config("rvq", rvq=dict(r_max_decay=0.1, r_max_refresh=0.0)),
    "rvq-r-max-refresh-sigma-min": config("rvq", rvq=dict(r_max_refresh=0.3, sigma_min=0.05)),
    "srv-paper": config("srv", srv=dict(reinforcement="paper")),
    "srv-td": config("srv", srv=dict(reinforcement="td")),
    # the SRV critics
    "srv-ml": config("srv", srv=dict(critic="ml")),
    "srv-ml-cell": config("srv", srv=dict(CELL, critic="ml")),
    "srv-ml-tilings3": config("srv", srv=dict(critic="ml", tilings=3)),
    "srv-tilings3-noise": config("srv", srv=dict(tilings=3), env=NOISE),
    "srv-cell-boltzmann-q-first": config("srv", srv=dict(CELL, exploration="boltzmann"), q_first_episodes=10),
    # the environment and the schedule
    "rvq-noise": config("rvq", env=NOISE),
    "rvq-cell-noise": config("rvq", rvq=CELL, env=NOISE),
    "rvq-q-first": config("rvq", q_first_episodes=8),
    "rvq-polar": config("rvq", env=dict(observation="polar")),
    "q4-cluttered-bump-ends": config("q4", env=dict(layout="cluttered", bump_terminates=True)),
    "rvq-default-layout": config("rvq", env=dict(layout="default", step_length=20.0, max_episode_steps=150)),
}


def assert_same_run(reference, fast) -> None:
    assert reference.seed == fast.seed
    assert reference.episodes.keys() == fast.episodes.keys()
    for name, column in reference.episodes.items():
        assert_same_bits(fast.episodes[name], column, name)
    assert_same_bits(fast.first_success, reference.first_success, "first_success")
    assert len(reference.checkpoints) == len(fast.checkpoints)
    for ref_point, fast_point in zip(reference.checkpoints, fast.checkpoints):
        assert_same_bits(fast_point, ref_point, f"checkpoint at episode {ref_point['episode']}")


def assert_same_agent_files(reference_path: str, fast_path: str) -> None:
    with np.load(reference_path) as ref, np.load(fast_path) as fast:
        assert sorted(ref.files) == sorted(fast.files)
        assert json.loads(str(ref["meta"])) == json.loads(str(fast["meta"]))
        for name in ref.files:
            if name != "meta":
                assert_same_bits(fast[name], ref[name], name)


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


def assert_every_metric_is_compared(fast_runs) -> None:
    """The runs both succeed and fail, in training and under every evaluation policy: a case that never
    succeeds compares only NaN with NaN at its checkpoints."""
    successes = np.concatenate([r.episodes["success"] for r in fast_runs])
    assert successes.any() and not successes.all()
    for policy in ("greedy_aided", "greedy", "epsilon"):
        rates = {c[f"{policy}_success"] for r in fast_runs for c in r.checkpoints}
        assert 0.0 in rates and max(rates) > 0.0, policy


def test_cases_reach_the_goal_and_miss_it_so_every_metric_is_compared(runs):
    assert_every_metric_is_compared([runs(name)[1] for name in CASES])


def test_comparison_sees_a_one_seed_difference(runs):
    reference = runs("rvq")[0]
    other_seed = train_navigation_seed(CASES["rvq"], SEED + 1, engine="fast")
    with pytest.raises(AssertionError):
        assert_same_run(reference, dataclasses.replace(other_seed, seed=SEED))


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_a_run_whose_tables_overflow_is_refused_on_either_engine(engine):
    """The reference refuses the overflowing update, the compiled engine the run at its end: neither returns results."""
    with pytest.raises(NumericError, match="table is no longer finite after this"):
        train_navigation_seed(config("rvq", rvq=dict(srrv_beta=1e308)), SEED, engine=engine)


def test_seeds_do_not_depend_on_the_number_of_threads():
    cfg = CASES["srv"]
    one = train_navigation_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=1)
    two = train_navigation_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=2)
    for a, b in zip(one, two):
        assert_same_run(a, b)


@pytest.mark.full_equivalence
@pytest.mark.parametrize("name", ["q4", "q8-tilings3", "srv-ml", "rvq", "rvq-noise", "rvq-paper-unit"])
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
