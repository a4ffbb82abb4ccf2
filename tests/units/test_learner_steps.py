"""rvq.units.single's agent steps: what they keep between an update and the next act."""

from __future__ import annotations

import importlib.util

import gymnasium as gym
import numpy as np
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq.agents import RVQConfig, make_agent
from rvq.units.single import HOME, NEXT_ENCODED, NEXT_HOME
from tests.same_bits import compiled_rule

# where numba is installed the compiled side runs too, and must be numba's code (not NUMBA_DISABLE_JIT's Python)
NUMBA = importlib.util.find_spec("numba") is not None


@pytest.mark.parametrize("tilings", [1, 3])
def test_an_act_on_the_last_next_observation_reuses_its_encoding_and_gets_the_same_one(tilings):
    env = gym.make("rvq/Navigation-v0", heading_noise=0.05)
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(commands=8, tilings=tilings),
                       seed=0, engine="reference")
    pend = agent._pend
    obs, _ = env.reset(seed=1)
    reused = 0
    for _ in range(300):
        reused += int(pend.memory[NEXT_ENCODED] == 1 and np.array_equal(pend.next_obs, obs))
        action = agent.act(obs)
        home, indices, weights = agent.fcmac.encode(obs)
        # what the act took is the observation's own encoding, copied or computed
        assert pend.memory[HOME] == home
        np.testing.assert_array_equal(pend.indices, indices)
        np.testing.assert_array_equal(pend.weights, weights)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.update(obs, action, reward, next_obs, terminated, truncated)
        assert pend.memory[NEXT_ENCODED] == 1 and pend.memory[NEXT_HOME] == agent.fcmac.encode(next_obs)[0]
        np.testing.assert_array_equal(pend.next_obs, next_obs)
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
            agent.reset()
    assert reused > 250  # the loop's every act but the episodes' first reused the update's encoding


BAD = [  # (table, entry: "cell" = the home cell's, "row k" = the k-th active cell's; value; answer)
    ("q", "row 0", np.nan, "q"), ("q", "row 3", np.inf, "q"), ("q", "row 1", -np.inf, "q"),
    ("srrv_r_max", "cell", np.nan, "unit"), ("srrv_r_max", "cell", np.inf, "unit"),
    ("srrv_r_max", "cell", -np.inf, None),  # a unit that has seen no reward yet
    ("srrv_mu", "cell", np.inf, "unit"), ("srrv_v", "cell", np.nan, "unit"), ("srrv_mu", "cell", 1e308, None),
    ("q", "row 2", -0.0, None),
]


@pytest.mark.parametrize("table, where, value, answer", BAD)
def test_learnt_entries_finite_finds_each_entry_that_is_not(table, where, value, answer):
    """Each entry an update writes, alone not finite, gives its table's answer, on both paths."""
    from rvq.units.single import Q_NOT_FINITE, UNIT_NOT_FINITE, learnt_entries_finite

    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(), seed=0, engine="reference")
    home, indices, _ = agent.fcmac.encode(np.array([0.3, -0.2]))
    command = 3
    arrays = agent.arrays()
    at = (home, command) if where == "cell" else (indices[int(where.split()[1])], command)
    arrays[table][at] = value
    expected = {"q": Q_NOT_FINITE, "unit": UNIT_NOT_FINITE, None: 0}[answer]
    rules = [learnt_entries_finite]
    if NUMBA:
        rules.append(compiled_rule(learnt_entries_finite))
    for check in rules:
        assert check(agent.params(), agent.tables(), home, indices, command) == expected


@pytest.mark.parametrize("where", ["obs", "next_obs", "actions", None])
@pytest.mark.parametrize("learning", [True, False])
def test_a_batch_s_finite_checks_see_every_number_of_a_learning_stream_and_none_of_another(where, learning):
    """units.batch's one-pass checks, readable and compiled: a bad number counts where its stream learns."""
    from rvq.units.batch import learning_inputs_finite, rows_finite

    draw = np.random.default_rng(0)
    inputs = {"obs": draw.normal(size=(5, 3)), "actions": draw.normal(size=(5, 2)).astype(np.float32),
              "next_obs": draw.normal(size=(5, 3))}
    learn = np.array([True, False, True, True, True])
    learn[3] = learning
    if where is not None:
        inputs[where][3, -1] = np.inf if where == "actions" else np.nan
    checks = [(learning_inputs_finite, rows_finite)]
    if NUMBA:
        checks.append((compiled_rule(learning_inputs_finite), compiled_rule(rows_finite)))
    for inputs_finite, all_rows in checks:
        assert inputs_finite(inputs["obs"], inputs["actions"], inputs["next_obs"], learn) == (
            where is None or not learning)
        assert all_rows(inputs["obs"]) == (where != "obs")
