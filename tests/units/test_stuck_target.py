"""The stuck target (rvq.units.qlearning.stuck_value): how eq. (20) values a step that left the state as it was."""

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent
from rvq.errors import ConfigError


def agent(stuck_target, engine="reference", q_features="cell"):
    # a 1-D line of 4 cells and 2 commands; Q over the home cell: one entry per update
    cfg = {"grid": [4], "commands": 2, "command_layout": "grid", "q_features": q_features, "alpha": 0.5,
           "gamma": 0.9, "stuck_target": stuck_target, "greedy_unstick": False}
    a = make_agent("q", Box(-1.0, 1.0, (1,)), Box(-1.0, 1.0, (1,)), cfg, seed=0, engine=engine)
    home = int(a.fcmac.encode(X)[0])
    a.q[home] = [1.0, 0.9]  # command 0 is the greedy one
    return a, home


X = np.array([-0.3])
LEFT = np.array([-0.5], dtype=np.float32)  # command 0's centre


def bump(a, times, reward=0.0):
    for _ in range(times):
        a.update(X, LEFT, reward, X, False, False)


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_a_bump_bootstraps_from_repeating_it_or_from_the_best_other_command(engine):
    a, home = agent("repeat", engine)
    bump(a, 1, reward=-0.1)
    # repeat: target -0.1 / (1 - 0.9) = -1
    assert a.q[home, 0] == pytest.approx(1.0 + 0.5 * (-1.0 - 1.0), abs=1e-12)
    a, home = agent("switch", engine)
    bump(a, 1, reward=-0.1)
    # switch: target -0.1 + 0.9 max(Q(x, 1), -1) = -0.1 + 0.81
    assert a.q[home, 0] == pytest.approx(1.0 + 0.5 * (-0.1 + 0.81 - 1.0), abs=1e-12)
    a, home = agent("bellman", engine)
    bump(a, 1, reward=-0.1)
    # eq. (20) as for any step: target -0.1 + 0.9 max Q(x, .) = -0.1 + 0.9
    assert a.q[home, 0] == pytest.approx(1.0 + 0.5 * (-0.1 + 0.9 - 1.0), abs=1e-12)
    assert a.q[home, 1] == 0.9


@pytest.mark.parametrize("q_features", ["cell", "fcmac"])
def test_one_bump_ends_the_greedy_deadlock_with_repeat_and_not_with_eq_20(q_features):
    stuck = {}
    for target in ("bellman", "repeat"):
        a, home = agent(target, q_features=q_features)
        a.q[:] = [1.0, 0.9]  # every cell the same: Q(x, .) is [1, 0.9] on memberships too
        bump(a, 1)
        stuck[target] = float(a.greedy(X)[0]) == float(LEFT[0])
    assert stuck == {"bellman": True, "repeat": False}


def test_a_moved_step_and_a_terminal_step_learn_by_eq_20():
    a, home = agent("repeat")
    a.update(X, LEFT, 0.0, np.array([-0.35]), False, False)  # same cell, another observation: it moved
    assert a.q[home, 0] == pytest.approx(1.0 + 0.5 * (0.9 * 1.0 - 1.0), abs=1e-12)
    a, home = agent("repeat")
    a.update(X, LEFT, 2.0, X, True, False)
    assert a.q[home, 0] == pytest.approx(1.0 + 0.5 * (2.0 - 1.0), abs=1e-12)


def test_a_stuck_target_needs_a_discount_below_one():
    with pytest.raises(ConfigError, match="gamma < 1"):
        make_agent("q", Box(-1.0, 1.0, (1,)), Box(-1.0, 1.0, (1,)), {"stuck_target": "repeat", "gamma": 1.0})
