"""The sojourn-time Q update (rvq.units.sojourn) against a hand-computed sojourn."""

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent


def agent(sojourn, engine="reference", q_features="cell"):
    # a 1-D line cut into 4 cells of width 0.5 and 2 commands; Q over the home cell: one cell per update
    cfg = {"grid": [4], "commands": 2, "command_layout": "grid", "q_features": q_features, "alpha": 0.5,
           "gamma": 0.9, "q_init": 1.0, "sojourn": sojourn}
    return make_agent("q", Box(-1.0, 1.0, (1,)), Box(-1.0, 1.0, (1,)), cfg, seed=0, engine=engine)


RIGHT = np.array([0.5], dtype=np.float32)  # command 1's centre
# three steps in the cell [-0.5, 0) (home cell 1 of the 4 with memberships over 5 vertices: use cell q)
PATH = [(-0.45, 1.0), (-0.30, 2.0), (-0.15, 4.0), (0.05, None)]


def walk(a, terminated_at_end=False):
    for (x, r), (nx, _) in zip(PATH[:-1], PATH[1:]):
        done = terminated_at_end and nx == PATH[-1][0]
        a.update(np.array([x]), RIGHT, r, np.array([nx]), done, False)


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_a_sojourn_learns_once_from_its_discounted_reward(engine):
    a = agent(True, engine)
    home = int(a.fcmac.encode(np.array([-0.45]))[0])
    nxt = int(a.fcmac.encode(np.array([0.05]))[0])
    assert home == int(a.fcmac.encode(np.array([-0.15]))[0]) != nxt
    walk(a)
    # by hand: Q(X, right) = 1 + 0.5 (1 + 0.9 * 2 + 0.81 * 4 + 0.729 * max_a Q(X', a) - 1), max Q(X') = 1
    expected = 1.0 + 0.5 * (1.0 + 0.9 * 2.0 + 0.81 * 4.0 + 0.729 * 1.0 - 1.0)
    assert a.q[home, 1] == pytest.approx(expected, abs=1e-12)
    changed = np.argwhere(a.q != 1.0)
    assert [tuple(c) for c in changed] == [(home, 1)]


def test_a_terminal_sojourn_does_not_bootstrap_and_eq_20_learns_every_step():
    a = agent(True)
    home = int(a.fcmac.encode(np.array([-0.45]))[0])
    walk(a, terminated_at_end=True)
    assert a.q[home, 1] == pytest.approx(1.0 + 0.5 * (1.0 + 0.9 * 2.0 + 0.81 * 4.0 - 1.0), abs=1e-12)
    plain = agent(False)
    walk(plain)
    # eq. (20) at each of the three steps, bootstrapping from the cell itself twice
    q = 1.0
    for r, v_next in ((1.0, None), (2.0, None), (4.0, 1.0)):
        v = max(q, 1.0) if v_next is None else v_next
        q = q + 0.5 * (r + 0.9 * v - q)
    assert plain.q[home, 1] == pytest.approx(q, abs=1e-12)


def test_a_new_command_inside_the_cell_ends_the_sojourn_and_a_reset_drops_it():
    a = agent(True)
    home = int(a.fcmac.encode(np.array([-0.45]))[0])
    left = np.array([-0.5], dtype=np.float32)
    a.update(np.array([-0.45]), RIGHT, 2.0, np.array([-0.30]), False, False)
    a.update(np.array([-0.30]), left, 0.0, np.array([-0.40]), False, False)
    # the right sojourn ended at x = -0.30, inside X: bootstrapped from max Q(X, .) = 1
    assert a.q[home, 1] == pytest.approx(1.0 + 0.5 * (2.0 + 0.9 * 1.0 - 1.0), abs=1e-12)
    assert a.q[home, 0] == 1.0  # the left sojourn is still open
    a.reset()
    a.update(np.array([-0.45]), RIGHT, 0.0, np.array([0.05]), False, False)
    assert a.q[home, 0] == 1.0  # dropped, not learnt from
