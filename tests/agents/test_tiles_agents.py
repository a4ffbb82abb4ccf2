"""Command agents over tile coding (``features = "tiles"``): eq. (20) on tiles, save/load, config, the CLI."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.spaces import Box

from cli_judge import CLEAN, cli, refuse
from rvq.agents import CommandAgentConfig, QConfig, RVQConfig, SRVQConfig, load_agent, make_agent
from rvq.config import from_mapping
from rvq.errors import ConfigError

OBS = Box(-1.0, 1.0, (2,))
ACT = Box(-1.0, 1.0, (1,))
X, NEXT = np.array([0.1, 0.3]), np.array([0.5, -0.2])


def q_of(agent, x, command):
    idx, w = agent.fcmac.features(x)
    return float(w @ agent.q[idx, command])


@pytest.mark.parametrize("q_step, moved", [("normalised", 0.5), ("lms", 0.5 / 8)])
def test_one_update_moves_q_by_alpha_times_the_error_with_the_normalised_step(q_step, moved):
    # 8 tiles of membership 1/8: normalised, each tile moves by alpha * error (= 0.5 * 1), so Q(x, a), their
    # mean, moves by alpha * error, tiles3's alpha / tilings on binary tiles; lms moves Q by alpha * error / 8
    agent = make_agent("q", OBS, ACT, {"features": "tiles", "tilings": 8, "q_step": q_step, "commands": 4}, seed=0)
    assert agent.fcmac.n_active == 8 and agent.fcmac.kind == "tiles"
    action = agent.commands.centres[2].astype(np.float32)
    agent.update(X, action, 1.0, NEXT, True, False)
    assert q_of(agent, X, 2) == pytest.approx(moved, rel=1e-12)
    idx, _ = agent.fcmac.features(X)
    np.testing.assert_allclose(agent.q[idx, 2], moved * 1.0)  # every active tile alike (no tile is shared here)
    assert np.count_nonzero(agent.q) == 8
    # eq. (21)'s V_hat: the membership-weighted mean of the tiles' values, here each tile's max is its command 2
    assert agent.value(X) == pytest.approx(moved, rel=1e-12)


def test_tiles_generalise_to_a_point_sharing_some_tiles():
    agent = make_agent("q", OBS, ACT, {"features": "tiles", "tilings": 8, "q_step": "normalised"}, seed=0)
    agent.update(X, agent.commands.centres[0].astype(np.float32), 1.0, NEXT, True, False)
    near = X + np.array([2 / 9, 0.4]) * 0.2  # a fifth of a tile up each dimension (grid 9 x 5 over [-1, 1]^2)
    shared = len(set(agent.fcmac.features(X)[0]) & set(agent.fcmac.features(near)[0]))
    assert 0 < shared < 8
    assert q_of(agent, near, 0) == pytest.approx(0.5 * shared / 8, rel=1e-12)


@pytest.mark.parametrize("kind", ["q", "srv", "rvq"])
def test_save_load_round_trip_with_hashed_tiles(kind, tmp_path):
    cfg = {"features": "tiles", "tilings": 4, "tile_groups": "single", "memory": 97, "grid": [12, 12]}
    agent = make_agent(kind, OBS, ACT, cfg, seed=1)
    assert agent.fcmac.hashed and agent.q.shape[0] == 97 and agent.fcmac.n_active == 12
    rng = np.random.default_rng(3)
    obs = rng.uniform(-1, 1, 2)
    for _ in range(300):
        action = agent.act(obs)
        next_obs = np.clip(obs + rng.normal(0, 0.2, 2), -1, 1)
        agent.update(obs, action, float(-np.abs(next_obs).sum()), next_obs, False, False)
        obs = next_obs
    path = tmp_path / "tiles.npz"
    agent.save(path)
    loaded = load_agent(path)
    assert loaded.config == agent.config and loaded.fcmac.kind == "tiles" and loaded.fcmac.offsets == "asymmetric"
    for name, array in agent.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], array, err_msg=name)
    for x in rng.uniform(-1, 1, (40, 2)):
        np.testing.assert_array_equal(loaded.greedy(x), agent.greedy(x))


def test_config_checks_say_what_is_wrong():
    with pytest.raises(ConfigError, match=r"memory must be an integer in \[1, 16777216\] table rows \(MAX_MEMORY\), got 0"):
        CommandAgentConfig(memory=0)
    with pytest.raises(ConfigError, match="tile_groups 'pairs' needs features = tiles"):
        RVQConfig(tile_groups="pairs")
    with pytest.raises(ConfigError, match="features must be one of 'fcmac', 'tiles', got 'coarse'"):
        from_mapping(SRVQConfig, {"features": "coarse"})
    with pytest.raises(ConfigError, match="offsets must be one of 'auto', 'diagonal', 'asymmetric'"):
        from_mapping(QConfig, {"offsets": "random"})
    agent = make_agent("q", OBS, ACT, {"features": "tiles"}, seed=0)
    with pytest.raises(ConfigError, match="features shaped the agent when it was built"):
        agent.config = QConfig(features="fcmac")


def test_the_fcmac_takes_asymmetric_offsets_and_keeps_the_diagonal_by_default():
    assert make_agent("q", OBS, ACT, {"tilings": 4}).fcmac.offsets == "diagonal"
    agent = make_agent("q", OBS, ACT, {"tilings": 4, "offsets": "asymmetric"})
    assert agent.fcmac.kind == "fcmac" and agent.fcmac.n_active == 16
    np.testing.assert_array_equal(agent.fcmac.tables().tiling_offsets[1], [0.25, 0.75])


def test_config_show_lists_the_encoding_keys():
    r = cli(["config", "show", "gym:Pendulum-v1"])
    assert r.code == 0, r.err
    for line in ('rvq.features = "tiles"', 'rvq.offsets = "auto"', 'rvq.tile_groups = "joint"',
                 "rvq.memory = 65536", "rvq.trace_lambda = 0.9"):
        assert line in r.out


def test_a_bad_encoding_on_the_command_line_is_one_clean_line(tmp_path):
    verdict = refuse(["train", "gym:Pendulum-v1", "--agent", "q", "--episodes", "2", "--seeds", "1",
                      "--set", "q.features=coarse", "--out", tmp_path / "out"], tmp_path, "features")
    assert verdict.outcome == CLEAN, verdict


@pytest.mark.parametrize("kind", ["q", "srv", "rvq"])
def test_engines_agree_on_hashed_tiles_over_pairs_of_a_four_dimensional_box(kind):
    pytest.importorskip("numba", reason="the compiled agent needs numba (pip install -e '.[fast]')")
    obs_space = Box(-1.0, 1.0, (4,))
    cfg = {"features": "tiles", "tilings": 8, "tile_groups": "pairs", "memory": 4099, "grid": [6, 6, 6, 6],
           "commands": 3, "command_layout": "grid", "q_step": "normalised"}
    agents = [make_agent(kind, obs_space, ACT, cfg, seed=7, engine=e) for e in ("fast", "reference")]
    assert agents[0].fcmac.hashed and agents[0].fcmac.n_active == 8 * (1 + 4 + 6)
    traces = []
    for agent in agents:
        rng, trace = np.random.default_rng(11), []
        obs = rng.uniform(-1, 1, 4)
        for t in range(300):
            action = agent.greedy(obs) if t % 7 == 3 else agent.act(obs)
            next_obs = np.clip(obs + 0.3 * action[0] * np.array([1.0, -0.5, 0.2, 0.0]) + rng.normal(0, 0.05, 4), -1, 1)
            done = t % 50 == 49
            agent.update(obs, action, float(-np.abs(next_obs).sum()), next_obs, done, False)
            trace.append(action)
            obs = rng.uniform(-1, 1, 4) if done else next_obs
        traces.append(np.array(trace))
    np.testing.assert_array_equal(traces[0], traces[1])
    for name, array in agents[0].arrays().items():
        np.testing.assert_array_equal(array, agents[1].arrays()[name], err_msg=name)
    assert np.any(agents[0].q != 0.0)
