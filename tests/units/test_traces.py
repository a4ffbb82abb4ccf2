"""Watkins's Q(lambda) with replacing traces (rvq.units.traces), by hand and on both engines."""

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent
from rvq.errors import ConfigError
from rvq.units.traces import trace_capacity

OBS, ACT = Box(0.0, 1.0, (1,)), Box(-1.0, 1.0, (1,))
# three cells with centres 0, 0.5 and 1: an observation at a centre has one membership of 1
X0, X1, X2 = (np.array([x], dtype=np.float32) for x in (0.0, 0.5, 1.0))
LEFT, RIGHT = np.array([-0.5], np.float32), np.array([0.5], np.float32)  # commands 0 and 1
CFG = {"grid": [3], "commands": 2, "command_layout": "grid", "epsilon": 0.0, "alpha": 0.5, "gamma": 0.9,
       "trace_lambda": 0.5}


def traces(agent):
    ws = agent._ws
    n = int(ws.traces[0, 0])
    return {(int(r), int(c)): float(v) for r, c, v in ws.traces[1:n + 1]}


def hand_episode(engine):
    agent = make_agent("q", OBS, ACT, CFG, seed=0, engine=engine)
    seen = []
    for obs, action, reward, nxt, done in ((X0, RIGHT, 0.0, X1, False), (X1, RIGHT, 0.0, X2, False),
                                           (X2, RIGHT, 1.0, X2, True)):
        agent.update(obs, action, reward, nxt, done, False)
        seen.append((traces(agent), agent.q.copy()))
    agent.reset()
    # a second episode: an exploratory command cuts the traces before it (Watkins)
    for obs, action, reward, nxt in ((X0, LEFT, 0.0, X1), (X1, RIGHT, 0.0, X2), (X1, LEFT, 0.0, X0)):
        agent.update(obs, action, reward, nxt, False, False)
        seen.append((traces(agent), agent.q.copy()))
    return seen


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_a_three_step_episode_by_hand(engine):
    seen = hand_episode(engine)
    # 1: Q = 0, delta = 0; e(cell 0, right) = 1, then decays by gamma lambda = 0.45
    assert seen[0][0] == pytest.approx({(0, 1): 0.45}) and not seen[0][1].any()
    # 2: delta = 0 again; e(1, right) = 1 joins, both decay
    assert seen[1][0] == pytest.approx({(0, 1): 0.2025, (1, 1): 0.45}) and not seen[1][1].any()
    # 3: the goal, reward 1, terminal: delta = 1, each live entry moves by alpha * delta * e, then all drop
    q = seen[2][1]
    assert seen[2][0] == {}
    assert q[:, 1] == pytest.approx([0.5 * 0.2025, 0.5 * 0.45, 0.5]) and not q[:, 0].any()
    # second episode, 1: left at cell 0 is exploratory (Q 0 < 0.10125): the cut leaves only e(0, left) = 1;
    # delta = 0.9 * V(x1) - 0 = 0.9 * 0.225
    q0_left = 0.5 * 0.9 * 0.225
    assert seen[3][0] == pytest.approx({(0, 0): 0.45}) and seen[3][1][0, 0] == pytest.approx(q0_left)
    # 2: right at cell 1 is greedy: delta = 0.9 * V(x2) - Q(1, right) = 0.9 * 0.5 - 0.225 reaches cell 0 through e = 0.45
    delta = 0.9 * 0.5 - 0.225
    q = seen[4][1]
    assert q[0, 0] == pytest.approx(q0_left + 0.5 * delta * 0.45)
    assert q[1, 1] == pytest.approx(0.225 + 0.5 * delta)
    assert seen[4][0] == pytest.approx({(0, 0): 0.2025, (1, 1): 0.45})
    # 3: left at cell 1 is exploratory: cut, so only Q(1, left) moves, by alpha * (0.9 * V(x0))
    q_before, q = seen[4][1], seen[5][1]
    assert q[1, 0] == pytest.approx(0.5 * 0.9 * max(q_before[0]))
    assert np.array_equal(np.delete(q.ravel(), 2), np.delete(q_before.ravel(), 2))
    assert seen[5][0] == pytest.approx({(1, 0): 0.45})


def test_both_engines_give_the_same_bits():
    reference, fast = hand_episode("reference"), hand_episode("fast")
    for (t_ref, q_ref), (t_fast, q_fast) in zip(reference, fast):
        assert t_ref == t_fast and np.array_equal(q_ref.view(np.int64), q_fast.view(np.int64))


def test_lambda_zero_is_the_one_step_update():
    agent = make_agent("q", OBS, ACT, {**CFG, "trace_lambda": 0.0}, seed=0, engine="reference")
    assert agent._ws.traces.shape == (1, 3)  # the count alone
    agent.update(X2, RIGHT, 1.0, X2, True, False)
    agent.update(X1, RIGHT, 0.0, X2, False, False)
    assert agent.q[1, 1] == pytest.approx(0.5 * 0.9 * 0.5)


def test_a_longer_lambda_set_later_gets_room_for_its_traces():
    agent = make_agent("q", OBS, ACT, {**CFG, "trace_lambda": 0.0}, seed=0, engine="reference")
    agent.config = agent.config.__class__(**{**CFG, "trace_lambda": 0.9, "grid": (3,), "commands": 2})
    assert len(agent._ws.traces) - 1 == trace_capacity(0.9, 0.9, 0.01, agent.fcmac.n_active) > 0


def test_capacity_bounds_the_live_entries():
    # gamma lambda = 0.45: an entry of value 1 falls below 0.01 after 6 steps, and each step adds 2 corners
    assert trace_capacity(0.5, 0.9, 0.01, 2) == 2 * (6 + 1)
    assert trace_capacity(0.0, 0.9, 0.01, 2) == 0


@pytest.mark.parametrize("extra, message", [
    ({"trace_lambda": 1.5}, "trace_lambda must lie in [0, 1]"),
    ({"trace_cutoff": 0.0}, "trace_cutoff must be in (0, 1]"),
    ({"q_features": "cell"}, "does not combine with q_features = 'cell'"),
    ({"sojourn": True}, "does not combine with sojourn = true"),
])
def test_bad_trace_settings_say_what_to_set(extra, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        make_agent("q", OBS, ACT, {**CFG, **extra}, seed=0)


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_the_normalised_step_moves_no_state_by_more_than_alpha_times_the_error(engine):
    # centres 1/6, 1/2, 5/6: x = 0.4 has memberships 0.3 (cell 0) and 0.7 (cell 1), and cell 0 still carries
    # 0.45 from the step at 0, so the live traces are e_0 = 0.45 and e_1 = 0.7. The step is divided by the
    # largest trace times x's total membership, 0.7 * 1: a state at cell 1's centre moves by alpha * error
    # exactly, Q(x, right) = 0.3 dQ_0 + 0.7 dQ_1 by alpha * error * (0.3 * 0.45 + 0.7 * 0.7) / 0.7
    agent = make_agent("q", OBS, ACT, {**CFG, "q_step": "normalised"}, seed=0, engine=engine)
    x = np.array([0.4], np.float32)
    agent.update(X0, RIGHT, 0.0, x, False, False)
    agent.update(x, RIGHT, 1.0, x, True, False)
    _, idx, w = agent.fcmac.encode(x)
    assert w.tolist() == pytest.approx([0.3, 0.7])
    assert float(w @ agent.q[idx, 1]) == pytest.approx(0.5 * 0.625 / 0.7)
    assert agent.q[1, 1] == pytest.approx(0.5)  # a state at cell 1's centre: alpha * (1 - 0)
    assert agent.q[0, 1] == pytest.approx(0.5 * 0.45 / 0.7)
