"""RVQ's record_step: a trial better than the record moves it part of the way (rvq.units.srrv.srrv_learn)."""

import math

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent
from rvq.errors import ConfigError
from rvq.units import SRRVState, srrv_update

START = SRRVState(mu=0.2, r_max=0.5, v=1.0)


def test_a_better_trial_moves_the_record_by_the_step_and_the_paper_s_step_jumps():
    # r = 0.9 > 0.5 at action 0.6, step 0.25: mu <- 0.2 + 0.25 * 0.4 = 0.3, r_max <- 0.5 + 0.25 * 0.4 = 0.6
    new = srrv_update(START, action=0.6, r=0.9, alpha=0.5, beta=0.25, record_step=0.25)
    assert new.mu == pytest.approx(0.3) and new.r_max == pytest.approx(0.6)
    assert new.v == pytest.approx(1.1)  # eq. (22)'s v, as with the paper's step
    assert srrv_update(START, action=0.6, r=0.9, alpha=0.5, beta=0.25) == SRRVState(0.6, 0.9, pytest.approx(1.1))
    # a worse trial and the first trial are as in the paper
    assert srrv_update(START, 0.6, 0.1, 0.5, 0.25, record_step=0.25) == srrv_update(START, 0.6, 0.1, 0.5, 0.25)
    first = SRRVState(0.0, -math.inf, 0.3)
    assert srrv_update(first, 0.7, -5.0, 0.5, 0.25, record_step=0.25) == SRRVState(0.7, -5.0, 0.3)


def test_under_a_noisy_reinforcement_a_partial_step_lands_nearer_the_best_action():
    # r = 1 - (a - 0.5)^2 plus noise as large as the differences across actions: the paper's record
    # keeps the luckiest trial, a step of 0.1 averages the trials that beat the record
    rng = np.random.default_rng(0)
    errors = {1.0: [], 0.1: []}
    for _ in range(200):
        actions = rng.uniform(-1, 1, 300)
        noise = 0.3 * rng.standard_normal(300)
        for step in errors:
            state = SRRVState(0.0, -math.inf, 0.0)
            for a, e in zip(actions, noise):
                state = srrv_update(state, a, 1.0 - (a - 0.5) ** 2 + e, 0.0, 0.0, r_max_refresh=0.1, record_step=step)
            errors[step].append(abs(state.mu - 0.5))
    assert np.median(errors[0.1]) < 0.6 * np.median(errors[1.0])


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_the_agent_s_units_take_the_step(engine):
    cfg = {"commands": 4, "epsilon": 0.0, "record_step": 0.5, "greedy_unstick": False}
    a = make_agent("rvq", Box(-1.0, 1.0, (2,)), Box(-1.0, 1.0, (1,)), cfg, seed=1, engine=engine)
    x = np.array([0.3, -0.2])
    home = int(a.fcmac.encode(x)[0])
    a.srrv_r_max[home] = -1.0  # every record at mu = 0 with r_max -1; Q is 0, so a terminal reward 0 gives r_s = 0
    action = a.act(x)
    c, offset = a.commands.locate(np.asarray(action, dtype=np.float64))
    assert abs(offset[0]) > 0.01
    a.update(x, action, 0.0, x, True, False)
    assert a.srrv_mu[home, c, 0] == pytest.approx(0.5 * offset[0])
    assert a.srrv_r_max[home, c] == pytest.approx(-0.5)


def test_a_step_outside_zero_to_one_is_refused():
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ConfigError, match="record_step"):
            make_agent("rvq", Box(-1.0, 1.0, (2,)), Box(-1.0, 1.0, (1,)), {"record_step": bad}, seed=0)
