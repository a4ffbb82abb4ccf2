"""A table in user config overlays the field's own default, not the class's defaults."""

from rvq.config import from_mapping, parse_overrides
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
