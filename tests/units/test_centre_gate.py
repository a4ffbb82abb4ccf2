"""RVQ's centre gate: the greedy policy leaves a command's centre only for a record that beat it
(rvq.units.srrv.gate_learn, record_beats_centre; rvq.units.learner.explore_offset, mean_offset)."""

import math

import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import make_agent
from rvq.errors import ConfigError
from rvq.units.srrv import gate_learn, record_beats_centre

X = np.array([0.3, -0.2])
NEVER = -math.inf


def test_the_first_trial_sets_each_mean_and_later_ones_move_it_by_the_step():
    gate, mu = np.array([NEVER, NEVER]), np.array([0.4])
    gate_learn(gate, mu, np.array([0.0]), 2.0, 0.25)  # at the centre: its first trial
    assert gate.tolist() == [2.0, NEVER]
    gate_learn(gate, mu, np.array([0.0]), -2.0, 0.25)  # 2 + 0.25 (-2 - 2)
    assert gate.tolist() == [1.0, NEVER]
    gate_learn(gate, mu, np.array([0.4]), 3.0, 0.25)  # at the record
    gate_learn(gate, mu, np.array([0.4]), -1.0, 0.25)  # 3 + 0.25 (-1 - 3)
    assert gate.tolist() == [1.0, 2.0]
    gate_learn(gate, mu, np.array([0.2]), 50.0, 0.25)  # a draw elsewhere counts for neither
    assert gate.tolist() == [1.0, 2.0]


def test_a_record_on_the_centre_counts_for_both_and_every_dimension_must_match():
    gate = np.array([NEVER, NEVER])
    gate_learn(gate, np.array([0.0, 0.0]), np.array([0.0, 0.0]), 0.5, 0.1)
    assert gate.tolist() == [0.5, 0.5]
    gate_learn(gate, np.array([0.3, 0.0]), np.array([0.0, 0.1]), 9.0, 0.1)  # neither: one coordinate off each
    assert gate.tolist() == [0.5, 0.5]


@pytest.mark.parametrize("gate, beats", [([NEVER, NEVER], False), ([NEVER, 1.0], False), ([1.0, NEVER], False),
                                         ([1.0, 1.0], False), ([1.0, 1.5], True), ([-3.0, -2.0], True)])
def test_the_record_beats_the_centre_only_when_both_were_tried_and_it_is_strictly_higher(gate, beats):
    assert bool(record_beats_centre(np.array(gate))) is beats


def agent(centre_rate, mean_offset_rate=0.0, engine="reference", seed=4, **more):
    cfg = {"commands": 4, "epsilon": 0.0, "centre_rate": centre_rate, "mean_offset_rate": mean_offset_rate,
           "centre_step": 0.5, "greedy_unstick": False, **more}
    a = make_agent("rvq", Box(-1.0, 1.0, (2,)), Box(-1.0, 1.0, (1,)), cfg, seed=seed, engine=engine)
    home = int(a.fcmac.encode(X)[0])
    a.q[:, 1] = 1.0  # command 1 is the greedy one everywhere
    a.srrv_mu[home, 1, 0] = 0.6  # a record off the command's centre
    a.srrv_v[home, 1, 0] = -3.0  # sigma 0.95: a draw lands far from both
    return a, home


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_the_greedy_action_stays_at_the_centre_until_the_record_beats_it(engine):
    a, home = agent(0.5, engine=engine)
    centre, record = float(a.commands.centres[1, 0]), float(a.commands.centres[1, 0] + 0.6 * a.commands.half_widths[1, 0])
    assert a.greedy(X)[0] == np.float32(centre)  # neither was tried
    a.srrv_gate[home, 1] = [0.2, 0.1]
    assert a.greedy(X)[0] == np.float32(centre)  # the record is behind
    a.srrv_gate[home, 1] = [0.2, 0.3]
    assert a.greedy(X)[0] == np.float32(record)


def test_without_the_gate_the_agent_holds_no_gate_table_and_acts_at_the_record():
    a, _ = agent(0.0)
    assert "srrv_gate" not in a.arrays() and a.srrv_gate.size == 0
    assert a.greedy(X)[0] == np.float32(a.commands.centres[1, 0] + 0.6 * a.commands.half_widths[1, 0])


def test_the_shares_of_exploring_steps_at_the_centre_and_at_the_record():
    a, _ = agent(0.25, mean_offset_rate=0.5)
    centre = np.float32(a.commands.centres[1, 0])
    record = np.float32(a.commands.centres[1, 0] + 0.6 * a.commands.half_widths[1, 0])
    actions = [np.float32(a.act(X)[0]) for _ in range(800)]
    at_centre, at_record = sum(x == centre for x in actions), sum(x == record for x in actions)
    assert 160 < at_centre < 240 and 340 < at_record < 460


def test_the_means_hold_the_reinforcement_of_the_trials_at_each_place_and_then_release_the_record():
    a, home = agent(0.5, mean_offset_rate=0.5, reinforcement="td")  # no draws; a terminal step's r_s is its reward
    a.srrv_r_max[home, 1] = 5.0  # a record no trial beats, so mu stays at 0.6
    centre = np.float32(a.commands.centres[1, 0])
    record = np.float32(a.commands.centres[1, 0] + 0.6 * a.commands.half_widths[1, 0])
    seen = set()
    for _ in range(20):
        action = a.act(X)
        seen.add(float(action[0]))
        a.update(X, action, 1.0 if action[0] == centre else 3.0, X, True, False)
        if float(record) not in seen:
            assert a.greedy(X)[0] == centre  # the record not yet tried
    assert seen == {float(centre), float(record)}
    assert a.srrv_gate[home, 1].tolist() == [1.0, 3.0] and a.srrv_mu[home, 1, 0] == 0.6
    assert a.greedy(X)[0] == record


@pytest.mark.parametrize("bad", [{"centre_rate": 0.6, "mean_offset_rate": 0.5}, {"centre_rate": 1.5},
                                 {"centre_rate": 0.5, "centre_step": 0.0}])
def test_shares_above_one_or_a_step_outside_0_1_are_refused(bad):
    with pytest.raises(ConfigError):
        make_agent("rvq", Box(-1.0, 1.0, (2,)), Box(-1.0, 1.0, (1,)), bad, seed=0)


def test_the_gate_table_is_saved_and_loaded_with_its_untried_entries(tmp_path):
    a, home = agent(0.3)
    a.srrv_gate[home, 1] = [0.25, NEVER]
    a.save(tmp_path / "gated.npz")
    loaded = type(a).load(tmp_path / "gated.npz", engine="reference")
    np.testing.assert_array_equal(loaded.srrv_gate, a.srrv_gate)
    assert loaded.srrv_gate[home, 1, 1] == NEVER and np.isneginf(loaded.srrv_gate).sum() == a.srrv_gate.size - 1
