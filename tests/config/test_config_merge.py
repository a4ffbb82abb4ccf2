"""A table in user config overlays the field's own default, not the class's defaults."""

import pytest

from rvq.config import from_mapping, parse_overrides
from rvq.errors import ConfigError
from rvq.experiments.bar import BarConfig
from rvq.experiments.gym_task import GymTaskConfig


def test_override_of_one_slave_key_keeps_the_slaves_own_grid_and_commands():
    cfg = from_mapping(BarConfig, parse_overrides(["slave.rvq.srrv_alpha=0.1"]))
    assert cfg.slave.rvq.srrv_alpha == 0.1
    assert cfg.slave.rvq.grid == (9, 5, 5, 5, 5)
    assert cfg.slave.rvq.commands == 8 and cfg.slave.rvq.stuck_target == "repeat"
    assert cfg.master.rvq.grid == (9, 5) and (cfg.master.rvq.v_init, cfg.master.rvq.srrv_beta) == (4.0, 0.0)


def test_gym_agent_table_keeps_grid_command_layout():
    cfg = from_mapping(GymTaskConfig, {"q": {"grid": [15, 15], "commands": 2}})
    assert cfg.q.command_layout == "grid"
    assert cfg.q.grid == (15, 15)
    assert cfg.q.commands == 2


def test_a_nested_tables_error_is_named_by_its_key_only_where_it_opens_with_a_field():
    from rvq.experiments.navigation import NavigationConfig

    with pytest.raises(ConfigError) as opened_with_a_field:
        from_mapping(NavigationConfig, {"agent": "srv", "srv": {"sigma_min": 0.0}})
    assert str(opened_with_a_field.value).startswith("srv.sigma_min must lie in (0, 1]")
    with pytest.raises(ConfigError) as a_sentence:
        from_mapping(NavigationConfig, {"env": {"goal_motion": "jump"}})
    assert str(a_sentence.value).startswith("a moving goal must be observed")
