"""The named agent configs (rvq.experiments.presets) and their table in ``rvq config show presets``."""

import gymnasium as gym
import pytest

from rvq.agents import RVQConfig, make_agent
from rvq.cli.config_show import lines
from rvq.errors import ConfigError
from rvq.experiments.bar import BarConfig
from rvq.experiments.gym_task import GymTaskConfig
from rvq.experiments.navigation import NavigationConfig
from rvq.experiments.presets import PRESETS, preset
from tests.agents.point_mass4 import ENV_ID


def test_each_preset_is_what_its_task_trains():
    assert preset("defaults") == RVQConfig()
    assert preset("navigation") == NavigationConfig().rvq != RVQConfig()
    assert preset("bar.master", "srv") == BarConfig().master.srv
    assert preset("bar.slave", "q") == BarConfig().slave.q
    assert preset("gym") == GymTaskConfig().rvq
    assert preset("gym", "rvq", gym.make(ENV_ID)) == make_agent("rvq", gym.make(ENV_ID), seed=0, engine="reference").config


def test_config_show_presets_lists_every_key_with_each_presets_value():
    shown = lines("presets", "rvq")
    header = shown[1].split()
    assert header == ["key", *PRESETS]
    rows = {line.split()[0]: line.split() for line in shown[2:] if line and line.split()[0] in RVQConfig.__dataclass_fields__}
    assert set(rows) == set(RVQConfig.__dataclass_fields__)
    assert rows["record_step"][1:] == ["*", "1.0", "0.2", "1.0", "1.0", "0.5"]  # navigation's and gym's own, marked as differing
    assert rows["q_step"][-1] == '"normalised"' and rows["gamma"][-1] == "(derived)"
    assert rows["alpha"][1:] == ["0.5"] * 5  # no mark where they agree


def test_an_unknown_preset_or_kind_says_what_is_known():
    with pytest.raises(ConfigError, match="unknown preset 'robot' .known: defaults, navigation, bar.master"):
        preset("robot")
    with pytest.raises(ConfigError, match="only 'gym' is derived from an environment"):
        preset("navigation", "rvq", gym.make(ENV_ID))
