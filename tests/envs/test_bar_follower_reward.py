"""A chain follower's reward options (env.follower_reward), worked by hand on a chain of three."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.bar_chain import chain_step, follower_reward
from rvq.errors import ConfigError

# bar_gate's limits: L_min 200, L_max 282.8427, so L_mid 241.42135 and L_max - L_mid 41.42135
MID, HALF = 0.5 * (200.0 + 282.8427), 0.5 * (282.8427 - 200.0)


def _world(rule: str):
    return BarCarryEnv(n_robots=3, follower_reward=rule).world().plain()


def test_the_three_rules_by_hand():
    link = 1.0 - (MID - 240.0) / HALF  # a 240 link: 1 - 1.42135 / 41.42135
    assert link == pytest.approx(0.9656856, abs=1e-7)
    # robot 1 straight behind the master: aligned pays the whole link reward
    for rule in ("link", "aligned", "aligned-to-wall"):
        assert follower_reward(_world(rule), 400.0, 250.0, 160.0, 250.0) == pytest.approx(link, abs=1e-12)
    # a 3-4-5 link: dx = 144 of L = 240, so aligned pays 0.6 of it
    assert follower_reward(_world("link"), 160.0, 250.0, 16.0, 58.0) == pytest.approx(link, abs=1e-12)
    assert follower_reward(_world("aligned"), 160.0, 250.0, 16.0, 58.0) == pytest.approx(0.6 * link, abs=1e-12)
    assert follower_reward(_world("aligned-to-wall"), 160.0, 250.0, 16.0, 58.0) == pytest.approx(0.6 * link,
                                                                                                   abs=1e-12)
    # its leader behind it (dx < 0): aligned pays nothing
    assert follower_reward(_world("aligned"), 16.0, 58.0, 160.0, 250.0) == 0.0
    # past the wall (x > 480), aligned-to-wall pays the paper's reward whatever the link's direction
    assert follower_reward(_world("aligned-to-wall"), 600.0, 490.0, 600.0, 250.0) == pytest.approx(link, abs=1e-12)
    assert follower_reward(_world("aligned"), 600.0, 490.0, 600.0, 250.0) == 0.0
    # on the wall's far face the follower is not yet past it
    assert follower_reward(_world("aligned-to-wall"), 480.0, 490.0, 480.0, 250.0) == 0.0


def test_close_pays_most_for_the_shortest_link_by_hand():
    close = (282.8427 - 240.0) / (282.8427 - 200.0)  # a 240 link: 42.8427 / 82.8427
    assert close == pytest.approx(0.5171573, abs=1e-7)
    world = _world("close")
    assert follower_reward(world, 400.0, 250.0, 160.0, 250.0) == pytest.approx(close, abs=1e-12)
    assert follower_reward(world, 400.0, 250.0, 200.0, 250.0) == pytest.approx(1.0, abs=1e-12)  # L = L_min
    assert follower_reward(world, 160.0, 250.0, 16.0, 58.0) == pytest.approx(0.6 * close, abs=1e-12)
    assert follower_reward(world, 600.0, 490.0, 600.0, 250.0) == pytest.approx(close, abs=1e-12)  # past the wall


def test_chain_step_pays_each_follower_its_rule():
    """A step of the chain from a start worked out by hand: every robot moves +x by its step, so robot 1's
    link stays (240, 0) apart plus 4 (24 - 20), robot 2's (144, 192) apart, its x gap unchanged."""
    for rule, factor in (("link", 1.0), ("aligned", 0.6)):
        env = BarCarryEnv(n_robots=3, follower_reward=rule)
        env.reset(seed=0, options={"starts": [(400.0, 250.0), (160.0, 250.0), (16.0, 58.0)]})
        _, rewards, _, _, infos = env.step({a: np.zeros(1, np.float32) for a in env.possible_agents})
        assert [info["violation"] for info in infos.values()] == [None, None, None]
        assert env.positions == ((420.0, 250.0), (184.0, 250.0), (40.0, 58.0))
        assert rewards["robot_0"] == pytest.approx(-0.01)
        assert rewards["robot_1"] == pytest.approx(1.0 - (MID - 236.0) / HALF, abs=1e-12)  # dx / L = 1
        assert rewards["robot_2"] == pytest.approx(factor * (1.0 - (MID - 240.0) / HALF), abs=1e-12)


def test_the_default_is_the_papers_link_reward_bit_for_bit():
    world, rng = _world("link"), np.random.default_rng(0)
    pos = np.array([(400.0, 250.0), (170.0, 170.0), (20.0, 330.0)])
    prev, headings, flags, faults, rewards = np.zeros((3, 2)), np.zeros(3), np.zeros(3, np.int64), \
        np.zeros(3, np.int64), np.zeros(3)
    chain_step(world, rng, pos, prev, 0, np.array([0.1, 0.2, -0.3]), headings, flags, faults, rewards)
    for k in (1, 2):
        if flags[k] == 0:
            length = math.hypot(pos[k - 1, 0] - pos[k, 0], pos[k - 1, 1] - pos[k, 1])
            assert rewards[k] == max(0.0, 1.0 - abs(length - MID) / (world.bar_max - MID))
    assert flags[1] == 0


def test_bad_follower_rewards_are_config_errors():
    with pytest.raises(ConfigError, match="follower_reward must be"):
        BarCarryEnv(n_robots=3, follower_reward="ahead")
    with pytest.raises(ConfigError, match="needs n_robots >= 3"):
        BarCarryEnv(n_robots=2, follower_reward="aligned")
