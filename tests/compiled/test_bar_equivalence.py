"""The compiled engine trains bar teams exactly as the reference does.

Each case is a short bar run on both engines; the trial columns, the checkpoint metrics
(NaN where a policy failed), the first success and every array of both saved agents
must be equal to the last bit. The cases cover each agent kind and every option of
train_team: pretraining, a frozen master, both credit remedies, both slave
observations, heading noise, bar scales, agent options that take other code paths,
and (below the grid) given agents with environment overrides, the transfer and the
output folder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.agents import load_agent  # noqa: E402
from rvq.errors import NumericError  # noqa: E402
from rvq.experiments import bar, transfer  # noqa: E402
from rvq.experiments.bar import BarConfig, BarEnvConfig  # noqa: E402
from rvq.runs import engines as bar_engine  # noqa: E402
from test_fast_equivalence import assert_every_metric_is_compared, assert_same_agent_files, assert_same_run  # noqa: E402
from tests.same_bits import assert_same_bits, compiled_rule  # noqa: E402

# near_gate.toml: a wide gate a few steps ahead and the goal behind it, so that short
# runs both pass and miss; one case runs on the paper's field.
NEAR_GATE = str(Path(__file__).with_name("near_gate.toml"))
SHORT = dict(trials=8, eval_every=4, eval_epsilon_episodes=2)
SHORT_ENV = dict(layout=NEAR_GATE, max_cycles=60)
SEED = 2


def _robot(agents, kind: str, changes: dict | None):
    return dataclasses.replace(agents, **{kind: dataclasses.replace(agents.for_kind(kind), **(changes or {}))})


def config(agent: str, *, env: dict | None = None, master: dict | None = None, slave: dict | None = None,
           **run) -> BarConfig:
    """A short run of ``agent``: the bar defaults with the given fields replaced."""
    defaults = BarConfig()
    return BarConfig(agent=agent, **{**SHORT, **run}, env=BarEnvConfig(**{**SHORT_ENV, **(env or {})}),
                     master=_robot(defaults.master, agent, master), slave=_robot(defaults.slave, agent, slave))


FULL = dict(slave_observation="full")
FULL_GRID = dict(grid=(9, 5, 5, 5, 5))  # the slave's grid over its five inputs
NOISE = dict(heading_noise=0.3)

CASES = {
    # each agent with the master pretrained first (rvq's schedule), and from scratch
    "rvq": config("rvq", pretrain_master=3),
    "srv": config("srv", pretrain_master=3),
    "q": config("q", pretrain_master=3),
    "rvq-scratch": config("rvq"),
    # the credit remedies: the paper's simultaneous learning, shared violations, a frozen master
    "rvq-no-skip": config("rvq", master_skips_team_undo=False),
    "srv-no-skip-shares": config("srv", master_skips_team_undo=False, master_shares_violations=True),
    "q-shares": config("q", master_shares_violations=True, pretrain_master=2),
    "rvq-shares": config("rvq", master_shares_violations=True),
    "rvq-frozen": config("rvq", pretrain_master=4, freeze_master=True),
    "srv-frozen-shares-no-skip": config("srv", pretrain_master=4, freeze_master=True, master_shares_violations=True,
                                        master_skips_team_undo=False),
    # the environment: the slave's bar-length input, heading noise, longer bars, the paper's field
    "rvq-full-slave": config("rvq", env=FULL, slave=FULL_GRID),
    "srv-full-slave-noise": config("srv", env={**FULL, **NOISE}, slave=FULL_GRID),
    "q-noise": config("q", env=NOISE, pretrain_master=2),
    "rvq-noise-frozen": config("rvq", env=NOISE, pretrain_master=3, freeze_master=True),
    "rvq-long-bar": config("rvq", env=dict(bar_scale=1.5)),
    "q-long-bar-full-slave": config("q", env=dict(FULL, bar_scale=1.25), slave=FULL_GRID),
    "rvq-gate": config("rvq", env=dict(layout="bar_gate", max_cycles=150), pretrain_master=5, trials=4, eval_every=2),
    # agent options with code paths of their own
    "srv-ml-cell": config("srv", master=dict(critic="ml"), slave=dict(q_features="cell")),
    "q-cell-unstick": config("q", master=dict(q_features="cell", greedy_unstick=True),
                             slave=dict(greedy_unstick=True)),
    "rvq-stuck-repeat-mean-offset": config("rvq", master=dict(stuck_target="repeat", mean_offset_rate=0.5),
                                           slave=dict(stuck_target="switch")),
    "rvq-boltzmann-tilings2": config("rvq", master=dict(exploration="boltzmann", tilings=2),
                                     slave=dict(tilings=2, target="behaviour")),
    "rvq-moved-paper": config("rvq", master=dict(q_update="moved"), slave=dict(reinforcement="paper")),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each case on both engines, once: {name: (reference, fast)} with the agents saved."""
    root = tmp_path_factory.mktemp("bar_agents")
    cache: dict = {}

    def run(name: str):
        if name not in cache:
            cfg = CASES[name]
            cache[name] = tuple(bar_engine.train_bar_seed(cfg, SEED, root / name / engine, engine=engine)
                                for engine in ("reference", "fast"))
        return cache[name]

    return run


def assert_same_team_files(reference, fast) -> None:
    for role in ("master", "slave"):
        assert_same_agent_files(reference.agent_path.replace("_master", f"_{role}"),
                                fast.agent_path.replace("_master", f"_{role}"))


def assert_same_agents(reference: tuple, fast: tuple) -> None:
    for ref_agent, fast_agent in zip(reference, fast):
        ref_arrays = ref_agent.arrays()
        fast_arrays = fast_agent.arrays()
        assert ref_arrays.keys() == fast_arrays.keys()
        for name, array in ref_arrays.items():
            assert_same_bits(fast_arrays[name], array, name)


@pytest.mark.parametrize("name", list(CASES))
def test_fast_engine_trains_exactly_the_reference_team(name, runs):
    reference, fast = runs(name)
    assert_same_run(reference, fast)
    assert_same_team_files(reference, fast)


def test_cases_pass_the_gate_and_miss_it_so_every_metric_is_compared(runs):
    assert_every_metric_is_compared([runs(name)[1] for name in CASES])


def test_comparison_sees_a_one_seed_difference(runs):
    reference = runs("rvq")[0]
    other_seed = bar_engine.train_bar_seed(CASES["rvq"], SEED + 1, engine="fast")
    with pytest.raises(AssertionError):
        assert_same_run(reference, dataclasses.replace(other_seed, seed=SEED))


def test_given_agents_with_env_overrides_evaluate_and_fine_tune_alike(runs):
    # the transfer's path: loaded agents, evaluated as they are, then trained on an overridden
    # environment whose own truncation (25) comes before the config's (60) and whose
    # violation_reward differs from the one the master's shared charge takes (cfg.env's)
    cfg = dataclasses.replace(CASES["rvq-shares"], trials=5, eval_every=5)
    source = runs("rvq-shares")[1].agent_path
    overrides = {"bar_scale": 1.5, "max_cycles": 25, "violation_reward": -0.25, "slave_observation": "full",
                 "start_noise": 10.0}
    results = {}
    for engine in ("reference", "fast"):
        master = load_agent(source, seed=np.random.default_rng(5))
        slave = load_agent(source.replace("_master", "_slave"), seed=np.random.default_rng(6))
        env = cfg.env.make(**overrides)
        env.reset(seed=11)
        zero_shot = bar_engine.evaluate_team(cfg, env, master, slave, 5, np.random.default_rng(7), engine=engine)
        run, master, slave = bar_engine.train_team(cfg, SEED, master, slave, env_overrides=overrides, engine=engine)
        results[engine] = (zero_shot, run, (master, slave))
    (ref_zero, ref_run, ref_team), (fast_zero, fast_run, fast_team) = results["reference"], results["fast"]
    assert_same_bits(fast_zero, ref_zero, "zero-shot evaluation")
    assert_same_run(ref_run, fast_run)
    assert ref_run.episodes["steps"].max() <= 25
    assert_same_agents(ref_team, fast_team)


def test_output_folder_and_transfer_are_the_same_on_both_engines(tmp_path):
    cfg = dataclasses.replace(CASES["rvq"], seeds=2)
    for engine in ("reference", "fast"):
        bar.run(cfg, tmp_path / engine, workers=1, engine=engine, progress=False)
        transfer.run(tmp_path / engine, 1.5, 3, tmp_path / engine / "long", workers=1, engine=engine, progress=False)
    for name in ("summary.json", "episodes.csv", "checkpoints.csv", "config.toml", "long/transfer.json"):
        reference = (tmp_path / "reference" / name).read_text().replace(str(tmp_path / "reference"), "OUT")
        assert reference == (tmp_path / "fast" / name).read_text().replace(str(tmp_path / "fast"), "OUT"), name
    for path in sorted((tmp_path / "reference" / "agents").iterdir()):
        assert_same_agent_files(str(path), str(tmp_path / "fast" / "agents" / path.name))


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_a_team_whose_tables_overflow_is_refused_on_either_engine(engine):
    with pytest.raises(NumericError, match="table is no longer finite after this"):
        bar_engine.train_bar_seeds(config("rvq", slave=dict(srrv_beta=1e308)), [SEED], engine=engine, workers=1)


def test_seeds_do_not_depend_on_the_number_of_threads():
    cfg = CASES["srv-full-slave-noise"]
    one = bar_engine.train_bar_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=1)
    two = bar_engine.train_bar_seeds(cfg, [0, 1, 2, 3], engine="fast", workers=2)
    for a, b in zip(one, two):
        assert_same_run(a, b)


def test_start_noise_override_on_a_fresh_team():
    # start_noise is a BarCarryEnv argument that only env_overrides reaches
    cfg = CASES["srv-frozen-shares-no-skip"]
    overrides = {"start_noise": 30.0, "heading_noise": 0.1}
    reference, ref_master, ref_slave = bar_engine.train_team(cfg, SEED, env_overrides=overrides, engine="reference")
    fast, fast_master, fast_slave = bar_engine.train_team(cfg, SEED, env_overrides=overrides, engine="fast")
    assert_same_run(reference, fast)
    assert_same_agents((ref_master, ref_slave), (fast_master, fast_slave))
    plain, _, _ = bar_engine.train_team(cfg, SEED, env_overrides={"heading_noise": 0.1}, engine="fast")
    assert not np.array_equal(plain.episodes["slave_return"], fast.episodes["slave_return"])


def test_transition_is_bar_transition_for_every_violation():
    # random teams around the gate of the paper's field, so that every flag comes up
    from rvq.envs.bar_carry import bar_transition

    transition = compiled_rule(bar_transition)

    env = BarEnvConfig().make()
    obstacles, (fx0, fy0, fx1, fy1) = env.obstacle_array, env.world().field.tolist()
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(3000):
        mx, my = rng.uniform(300.0, 600.0), rng.uniform(-20.0, 520.0)
        angle, length = rng.uniform(-np.pi, np.pi), rng.uniform(180.0, 300.0)
        sx, sy = mx + length * np.cos(angle), my + length * np.sin(angle)
        args = (float(mx), float(my), float(sx), float(sy), float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4)),
                20.0, 24.0, env.bar_min, env.bar_max, fx0, fy0, fx1, fy1)
        expected = bar_transition(*args, obstacles.tolist())
        assert_same_bits(transition(*args, obstacles), expected, str(args))
        seen |= expected[4]
    assert seen == 511  # all nine flags


@pytest.mark.full_equivalence
@pytest.mark.parametrize("agent", ["rvq", "srv", "q"])
def test_fast_engine_matches_the_paper_task_on_several_seeds(agent, tmp_path):
    # the paper's field at full length: long trials, values far from their start
    cfg = BarConfig(agent=agent, trials=100, eval_every=50, eval_epsilon_episodes=5, pretrain_master=100)
    for seed in range(2):
        reference = bar_engine.train_bar_seed(cfg, seed, tmp_path / f"r{seed}", engine="reference")
        fast = bar_engine.train_bar_seed(cfg, seed, tmp_path / f"f{seed}", engine="fast")
        assert_same_run(reference, fast)
        assert_same_team_files(reference, fast)
