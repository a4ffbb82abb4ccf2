"""One scheme of agent names: rvq, srv and q everywhere; navigation's q4 / q8 are aliases of q."""

import dataclasses

import pytest

from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments import navigation
from rvq.experiments.bar import BarConfig
from rvq.experiments.gym_task import GymTaskConfig
from rvq.experiments.navigation import NavigationConfig

TINY = dict(seeds=1, episodes=4, eval_every=2, eval_epsilon_episodes=1)


@pytest.mark.parametrize("cls", [NavigationConfig, BarConfig, GymTaskConfig])
def test_every_task_takes_the_kinds_rvq_srv_q(cls):
    for kind in ("rvq", "srv", "q"):
        assert from_mapping(cls, {"agent": kind}).agent == kind


def test_q4_and_q8_are_q_with_that_many_commands():
    for alias, count in (("q4", 4), ("q8", 8)):
        kind, cfg = NavigationConfig(agent=alias).agent_kind_and_config()
        canonical = NavigationConfig(agent="q", q=dataclasses.replace(NavigationConfig().q, commands=count))
        assert (kind, cfg) == canonical.agent_kind_and_config() and cfg.commands == count


def test_the_canonical_name_trains_the_very_run_its_alias_trains():
    alias = navigation.run(NavigationConfig(agent="q8", **TINY), workers=1, engine="reference", progress=False)
    q = from_mapping(NavigationConfig, {"agent": "q", "q": {"commands": 8}, **TINY})
    canonical = navigation.run(q, workers=1, engine="reference", progress=False)
    assert (alias["agent"], canonical["agent"]) == ("q8", "q")
    assert alias["final_per_seed"] == canonical["final_per_seed"] and alias["checkpoints"] == canonical["checkpoints"]


def test_an_alias_beside_a_different_command_count_is_an_error_naming_both():
    with pytest.raises(ConfigError, match=r"agent 'q8' is q with q.commands = 8, but q.commands is 6"):
        from_mapping(NavigationConfig, {"agent": "q8", "q": {"commands": 6}})


def test_the_bar_takes_no_count_alias_its_robots_have_one_each():
    with pytest.raises(ConfigError, match=r"agent must be one of 'rvq', 'srv', 'q', got 'q4'"):
        from_mapping(BarConfig, {"agent": "q4"})
    cfg = BarConfig(agent="q")
    assert (cfg.master.for_kind("q").commands, cfg.slave.for_kind("q").commands) == (4, 8)
