"""``rvq config show``, the pointer to it from key errors, and tables where a value goes."""

import dataclasses

import pytest

from rvq.cli.config_show import lines
from rvq.cli.main import build_parser, main
from rvq.config import describe, field_docs, from_mapping, merge, parse_overrides, toml_value
from rvq.errors import ConfigError, UnknownKeyError
from rvq.experiments.bar import BarConfig, BarEnvConfig
from rvq.experiments.navigation import NavigationConfig


def keys(shown):
    return {line.split(" = ")[0] for line in shown if " = " in line and not line.startswith(" ")}


def test_every_settable_key_is_shown_and_each_one_round_trips_through_set():
    listed = keys(lines("navigation"))
    assert {"agent", "seeds", "env.layout", "rvq.alpha", "srv.alpha", "q.commands"} <= listed
    docs = [d for d in describe(NavigationConfig()) if d.kind != "table"]
    assert {d.key for d in docs} == listed
    for doc in docs:
        if doc.default is None:
            continue
        # the printed key and value are what --set takes back
        cfg = from_mapping(NavigationConfig, parse_overrides([f"{doc.key}={toml_value(doc.default)}"]))
        for part in doc.key.split("."):
            cfg = getattr(cfg, part)
        assert cfg == doc.default, doc.key


def test_defaults_and_docstrings_come_from_the_dataclass():
    shown = lines("navigation")
    at = shown.index('eval_every = 50  (int)')
    assert shown[at + 1].strip() == field_docs(NavigationConfig)["eval_every"]
    assert "Episodes between evaluations" in shown[at + 1]
    # an inherited field keeps its base class's docstring
    assert field_docs(BarEnvConfig).keys() >= {"slave_observation"} and len(field_docs(BarEnvConfig)) > 3


def test_agent_shows_that_agents_tables_only():
    nav = keys(lines("navigation", "q8"))
    assert "q.commands" in nav and not any(k.startswith(("rvq.", "srv.")) for k in nav)
    bar = keys(lines("bar", "srv"))
    assert {"master.srv.alpha", "slave.srv.alpha"} <= bar
    assert not any(".rvq." in k or k.startswith(("master.q.", "slave.q.")) for k in bar)
    assert 'agent = "srv"  (one of \'rvq\', \'srv\', \'q\')' in lines("bar", "srv")


def test_gym_and_baseline_tasks_show_their_own_configs():
    assert 'env_id = "Pendulum-v1"  (str)' in lines("gym:Pendulum-v1")
    assert "ppo.n_steps" in keys(lines("baseline:navigation", "ppo"))
    assert "sac.batch_size" not in keys(lines("baseline:navigation", "ppo"))


def test_config_show_from_the_command_line(capsys):
    assert main(["config", "show", "bar", "--agent", "q"]) == 0
    out = capsys.readouterr().out
    # one integer, or a list of parts per action dimension (the grid and product layouts)
    assert "master.q.commands = 4  (int | tuple[int, ...])" in out and "slave.q.commands = 8  (int | tuple[int, ...])" in out
    assert main(["config", "show", "nowhere"]) == 2
    assert "unknown task 'nowhere'" in capsys.readouterr().err
    assert main(["config", "show", "navigation", "--agent", "dqn"]) == 2
    assert "agent must be one of" in capsys.readouterr().err


def test_unknown_keys_point_at_config_show_for_their_task():
    with pytest.raises(UnknownKeyError, match=r"'rvq.alfa'.*'rvq config show navigation' lists every key"):
        from_mapping(NavigationConfig, {"rvq": {"alfa": 0.3}})
    with pytest.raises(UnknownKeyError, match=r"'trails'.*'rvq config show bar'"):
        from_mapping(BarConfig, {"trails": 3})


def test_help_points_at_config_show_and_its_set_example_is_a_real_key():
    parser = build_parser()
    train = parser._subparsers._group_actions[0].choices["train"]
    text = train.format_help()
    assert "rvq config show TASK" in text and "--set rvq.alpha=0.3" in text and "agent.alpha" not in text
    assert from_mapping(NavigationConfig, parse_overrides(["rvq.alpha=0.3"])).rvq.alpha == 0.3
    assert "gym tasks 5" in text


def test_a_table_where_the_agent_name_goes_is_an_error_naming_the_key():
    with pytest.raises(ConfigError, match=r"agent takes one of 'rvq'.*not a table.*\[rvq\] or --set rvq.alpha=0.3"):
        from_mapping(NavigationConfig, {"agent": {"alpha": 0.3}})


def test_a_file_table_is_not_silently_replaced_by_a_flag(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text("[agent]\nalpha = 0.3\n")
    code = main(["train", "navigation", "--agent", "rvq", "--config", str(config), "--seeds", "1",
                 "--episodes", "1", "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "agent is given both as a table ({'alpha': 0.3}) and as a value ('rvq')" in err
    assert not (tmp_path / "out").exists()


def test_merge_keeps_tables_merging_and_refuses_table_against_value():
    assert merge({"a": {"x": 1}, "b": 2}, {"a": {"y": 3}, "b": 4}) == {"a": {"x": 1, "y": 3}, "b": 4}
    with pytest.raises(ConfigError, match=r"a.b is given both as a table"):
        merge({"a": {"b": 1}}, {"a": {"b": {"c": 2}}})
    assert merge({"a": None}, {"a": {"c": 2}}) == {"a": {"c": 2}}


def test_describe_skips_a_table_with_everything_under_it():
    docs = describe(BarConfig(), skip=lambda key: key == "master")
    assert not any(d.key.startswith("master.") for d in docs) and any(d.key.startswith("slave.") for d in docs)
    assert dataclasses.is_dataclass(BarConfig)
