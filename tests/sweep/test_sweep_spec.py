import numpy as np
import pytest

import sweep_toyjobs
from rvq.errors import ConfigError
from rvq.sweep import SweepSpec, job_seed


def spec(**fields):
    arguments = {"experiment": "toy", "seeds": 2, "grid": {"a": [1, 2]}, "validate": sweep_toyjobs.validate} | fields
    return SweepSpec(**arguments)


def test_grid_product_then_list_each_over_base():
    s = spec(base={"b": 5}, grid={"a": [1, 2], "sleep": [0, 1]}, configs=[{"a": 9, "b": 6}])
    assert s.configurations == (
        {"b": 5, "a": 1, "sleep": 0},
        {"b": 5, "a": 1, "sleep": 1},
        {"b": 5, "a": 2, "sleep": 0},
        {"b": 5, "a": 2, "sleep": 1},
        {"b": 6, "a": 9},
    )
    jobs = s.jobs()
    assert len(jobs) == 5 * 2
    assert len({job.id for job in jobs}) == len(jobs)


def test_a_list_alone_is_a_sweep():
    s = spec(grid={}, configs=[{"a": 1}, {"a": 2}])
    assert [c["a"] for c in s.configurations] == [1, 2]


def test_from_toml(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        'experiment = "toy"\nseeds = 3\nbase_seed = 7\n[base]\nb = 1\n[grid]\na = [1, 2]\n[[list]]\na = 5\nb = 2\n'
    )
    s = SweepSpec.from_toml(path, validate=sweep_toyjobs.validate)
    assert (s.experiment, s.seeds, s.base_seed) == ("toy", 3, 7)
    assert s.configurations == ({"b": 1, "a": 1}, {"b": 1, "a": 2}, {"b": 2, "a": 5})


def test_toml_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('experiment = "toy"\nseeds = 2\n[grid]\nalpha = [1]\n')
    with pytest.raises(ConfigError, match=r"bad\.toml: unknown parameter 'alpha'"):
        SweepSpec.from_toml(path, validate=sweep_toyjobs.validate)
    with pytest.raises(ConfigError, match="not found"):
        SweepSpec.from_toml(tmp_path / "missing.toml", validate=sweep_toyjobs.validate)


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"grid": {"alpha": [1]}}, "unknown parameter 'alpha'"),
        ({"base": {"alpha": 1}}, "unknown parameter 'alpha'"),
        ({"configs": [{"alpha": 1}]}, "unknown parameter 'alpha'"),
        ({"experiment": "nope"}, "unknown experiment 'nope'"),
        ({"experiment": ""}, "experiment must be a non-empty name"),
        ({"grid": {}}, "no configurations"),
        ({"grid": {"a": []}}, r"grid\.a is an empty list"),
        ({"grid": {"a": 1}}, r"grid\.a must be a list"),
        ({"grid": {"a": "12"}}, r"grid\.a must be a list"),
        ({"seeds": 0}, "seeds must be a positive integer"),
        ({"seeds": True}, "seeds must be a positive integer"),
        ({"base_seed": -1}, "base_seed must be a non-negative integer"),
        ({"base": {"a": 1}}, "'a' is set in both"),
        ({"configs": [{"a": 1}]}, "appears twice"),
        ({"configs": {"a": 1}}, "list must be a list of tables"),
        ({"configs": [3]}, r"list\[0\] must be a table"),
        ({"base": {"b": object()}}, r"base\.b must be plain data"),
    ],
)
def test_mistakes_are_one_line_config_errors(fields, message):
    with pytest.raises(ConfigError, match=message) as info:
        spec(**fields)
    assert "\n" not in str(info.value)


def test_unknown_and_missing_file_keys():
    with pytest.raises(ConfigError, match="unknown sweep key 'seed'"):
        SweepSpec.from_mapping({"experiment": "toy", "seed": 3, "grid": {"a": [1]}}, validate=sweep_toyjobs.validate)
    with pytest.raises(ConfigError, match="needs 'seeds'"):
        SweepSpec.from_mapping({"experiment": "toy", "grid": {"a": [1]}}, validate=sweep_toyjobs.validate)


def test_seed_index_gives_the_same_seed_in_every_configuration():
    jobs = spec(grid={"a": [1, 2, 3]}, seeds=4).jobs()
    by_index = {}
    for job in jobs:
        by_index.setdefault(job.seed_index, set()).add(job.seed)
    assert all(len(seeds) == 1 for seeds in by_index.values())
    assert len({seeds.pop() for seeds in by_index.values()}) == 4


def test_seeds_are_the_spawned_children_of_the_base_seed():
    children = np.random.SeedSequence(11).spawn(3)
    expected = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
    assert [job_seed(11, i) for i in range(3)] == expected


def test_ids_and_seeds_do_not_depend_on_order_or_on_how_many_jobs_there_are():
    small = spec(grid={"a": [1, 2]}, seeds=2).jobs()
    large = spec(grid={"a": [2, 1, 3]}, seeds=5).jobs()
    identities = {(job.id, job.seed) for job in large}
    assert {(job.id, job.seed) for job in small} <= identities


def test_ids_depend_on_experiment_params_base_seed_and_seed_index():
    first = spec().jobs()[0]
    assert spec(base_seed=1).jobs()[0].id != first.id
    assert spec(base={"b": 1}).jobs()[0].id != first.id
    assert spec(configs=[{"a": 1, "b": 3}], grid={}).jobs()[0].id != first.id
    assert first.id == spec().jobs()[0].id


def test_params_key_order_does_not_change_the_id():
    one = spec(grid={}, configs=[{"a": 1, "b": 2}]).jobs()[0]
    other = spec(grid={}, configs=[{"b": 2, "a": 1}]).jobs()[0]
    assert one.id == other.id
