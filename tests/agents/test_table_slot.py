"""An agent's tables are written in place and never rebound: the steps learn into the arrays the agent was built with."""

import pickle

import numpy as np
import pytest
from gymnasium import spaces

from rvq.agents import make_agent
from rvq.agents.base import TABLE_NAMES
from rvq.errors import ConfigError

OBS, ACT = spaces.Box(-1.0, 1.0, (2,), np.float32), spaces.Box(-1.0, 1.0, (1,), np.float32)


@pytest.mark.parametrize("kind", ["q", "srv", "rvq"])
def test_every_table_refuses_rebinding_and_deletion(kind):
    agent = make_agent(kind, OBS, ACT, {"grid": 3}, seed=0, engine="reference")
    for name in agent.arrays():
        before = getattr(agent, name)
        with pytest.raises(ConfigError, match=f"agent.{name} cannot be rebound"):
            setattr(agent, name, np.zeros_like(before))
        with pytest.raises(ConfigError, match="cannot be deleted"):
            delattr(agent, name)
        assert getattr(agent, name) is before


def test_a_write_in_place_is_what_learning_and_save_see(tmp_path):
    agent = make_agent("q", OBS, ACT, {"grid": 3}, seed=0, engine="reference")
    agent.q[...] = 0.25
    assert agent.tables().q is agent.q
    agent.save(tmp_path / "a.npz")
    again = type(agent).load(tmp_path / "a.npz", seed=0, engine="reference")
    np.testing.assert_array_equal(again.q, np.full_like(agent.q, 0.25))


def test_an_agent_pickled_before_the_tables_were_slots_loads():
    agent = make_agent("rvq", OBS, ACT, {"grid": 3}, seed=0, engine="reference")
    agent.srrv_mu[0, 0, 0] = 0.5
    state = agent.__getstate__()
    old = {(k[len("_table_"):] if k.startswith("_table_") else k): v for k, v in state.items()}
    assert "q" in old and "srrv_mu" in old and set(TABLE_NAMES) >= set(agent.arrays())
    restored = type(agent).__new__(type(agent))
    restored.__setstate__(old)
    assert restored.srrv_mu[0, 0, 0] == 0.5 and restored.q.shape == agent.q.shape
    assert pickle.loads(pickle.dumps(restored)).srrv_mu[0, 0, 0] == 0.5
