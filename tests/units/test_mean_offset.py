"""RVQ's mean_offset_rate: exploring steps taken at the SRRV unit's recorded action (rvq.units.learner.explore_offset)."""

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent

X = np.array([0.3, -0.2])


def agent(rate, engine="reference", seed=4):
    cfg = {"commands": 4, "epsilon": 0.0, "mean_offset_rate": rate, "greedy_unstick": False}
    a = make_agent("rvq", Box(-1.0, 1.0, (2,)), Box(-1.0, 1.0, (1,)), cfg, seed=seed, engine=engine)
    home = int(a.fcmac.encode(X)[0])
    a.q[:, 1] = 1.0  # command 1 is the greedy one everywhere
    a.srrv_mu[home, 1, 0] = 0.6  # its recorded action, off the command's centre
    a.srrv_v[home, 1, 0] = -3.0  # sigma 0.95: a draw lands far from it
    return a


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_every_exploring_step_at_the_recorded_action_when_the_rate_is_one(engine):
    a = agent(1.0, engine)
    greedy = a.greedy(X)
    for _ in range(20):
        assert a.act(X)[0] == greedy[0]


def test_at_rate_zero_the_steps_draw_around_the_record_and_at_a_half_about_half_do_not():
    drawn = agent(0.0)
    greedy = float(drawn.greedy(X)[0])
    assert all(float(drawn.act(X)[0]) != greedy for _ in range(50))
    half = agent(0.5)
    at_record = sum(float(half.act(X)[0]) == greedy for _ in range(400))
    assert 160 < at_record < 240
