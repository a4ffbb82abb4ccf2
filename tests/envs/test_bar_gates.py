"""The drawn gate : seeded draws within their ranges, the held-out band, the wall, the observation."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils import seeding
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from rvq.envs.bar_carry import MASTER, SLAVE, BarCarryEnv
from rvq.envs.bar_gates import GateDraw, draw_gate, gate_wall
from rvq.envs.bar_layouts import load_bar_layout
from rvq.envs.geometry import segment_touches_any
from rvq.errors import ConfigError

RANGES = {"gate_y": (150.0, 350.0), "gate_y_held_out": (225.0, 275.0), "gate_width": (90.0, 120.0)}


def gates(env: BarCarryEnv, n: int, seed: int = 0) -> np.ndarray:
    out = []
    for i in range(n):
        _, infos = env.reset(seed=seed if i == 0 else None)
        out.append(infos[MASTER]["gate"])
    return np.array(out)


def test_the_default_draws_nothing_and_observes_the_paper_s_state():
    env = BarCarryEnv()
    env.reset(seed=3)
    untouched, _ = seeding.np_random(3)
    assert env.np_random.bit_generator.state == untouched.bit_generator.state
    assert env.observation_space(MASTER).shape == (2,) and env.observation_space(SLAVE).shape == (5,)
    layout = load_bar_layout("bar_gate")
    assert env.obstacle_array.tolist() == [[o.x0, o.y0, o.x1, o.y1] for o in layout.obstacles]
    assert env.config.compiled_loop and not env.config.draws_gate


def test_training_draws_are_seeded_within_range_and_never_held_out():
    env = BarCarryEnv(**RANGES)
    drawn = gates(env, 400)
    np.testing.assert_array_equal(drawn, gates(BarCarryEnv(**RANGES), 400))
    assert not np.array_equal(drawn, gates(BarCarryEnv(**RANGES), 400, seed=1))
    centre, width = drawn[:, 0], drawn[:, 1]
    assert centre.min() >= 150 and centre.max() <= 350 and width.min() >= 90 and width.max() <= 120
    assert not np.any((centre > 225) & (centre < 275)), "a training gate fell in the held-out band"
    # both bands are drawn, in proportion to their length (75 each of the 150 trained on)
    below = np.mean(centre <= 225)
    assert 0.4 < below < 0.6
    assert np.ptp(width) > 20


def test_held_out_draws_take_the_band_alone():
    drawn = gates(BarCarryEnv(**RANGES, gate_draw="held_out"), 200)
    assert drawn[:, 0].min() >= 225 and drawn[:, 0].max() <= 275
    assert np.ptp(drawn[:, 0]) > 30


def test_draw_gate_maps_one_uniform_onto_the_two_bands():
    class Fixed:
        def __init__(self, values):
            self.values = list(values)

        def uniform(self, low, high):
            return self.values.pop(0)

    d = GateDraw(100.0, 400.0, 200.0, 300.0, False, 100.0, 100.0)
    assert draw_gate(d, Fixed([50.0]))[0] == 150.0  # 50 into the lower band
    assert draw_gate(d, Fixed([150.0]))[0] == 350.0  # 50 into the upper band
    assert draw_gate(d, Fixed([150.0]))[1] == 100.0  # a width range of zero length draws nothing


def test_the_wall_is_redrawn_around_the_gate_and_the_gate_lets_the_bar_through():
    env = BarCarryEnv(gate_y=(150.0, 350.0))
    for _ in range(20):
        env.reset()
        c, w = env.gate_centre, env.gate_width
        assert w == 100.0
        assert env.obstacle_array.tolist() == [[420, 0, 480, c - 50], [420, c + 50, 480, 500]]
        # a master stepping east along the gate's centre line meets no wall; one 5 below its edge does
        wall = env.world().obstacles
        assert not segment_touches_any(400, c, 500, c, wall)
        assert segment_touches_any(400, c - 55, 500, c - 55, wall)
    assert gate_wall((), 420, 480, 0, 500, 50, 100) == ((420, 100, 480, 500),)  # no piece of no height


def test_each_robot_observes_the_gate_relative_to_itself():
    env = BarCarryEnv(**RANGES, slave_observation="relative", gate_frame=False)
    assert env.observation_space(MASTER).shape == (4,) and env.observation_space(SLAVE).shape == (6,)
    obs, infos = env.reset(seed=5)
    c, w = infos[MASTER]["gate"]
    (mx, my), (sx, sy) = env.positions
    np.testing.assert_allclose(obs[MASTER][2:], [np.clip((c - my) / 250, -1, 1), 2 * (w - 90) / 30 - 1], atol=1e-6)
    np.testing.assert_allclose(obs[SLAVE][4:], [np.clip((c - sy) / 250, -1, 1), 2 * (w - 90) / 30 - 1], atol=1e-6)
    # a fixed width adds the centre alone
    assert BarCarryEnv(gate_y=(150.0, 350.0), gate_frame=False).observation_space(MASTER).shape == (3,)


def at_gate_offsets(env: BarCarryEnv, seed: int):
    """The gate of ``env.reset(seed=seed)``, and the reset again with the master 120 above its centre
    and the slave 110 below it: ``(centre, width, observations)``."""
    c, w = env.reset(seed=seed)[1][MASTER]["gate"]
    obs, infos = env.reset(seed=seed, options={"master_start": (120.0, c + 120.0), "slave_start": (120.0, c - 110.0)})
    assert infos[MASTER]["gate"] == (c, w)
    return c, w, obs


def test_in_the_gate_s_frame_a_team_the_same_height_from_another_gate_sees_the_same_state():
    env = BarCarryEnv(**RANGES, slave_observation="relative")  # gate_frame=True, the default
    assert env.observation_space(MASTER).shape == (3,) and env.observation_space(SLAVE).shape == (5,)
    seen = []
    for seed in (5, 6):
        c, w, obs = at_gate_offsets(env, seed)
        np.testing.assert_allclose(obs[MASTER][1], np.clip((c - (c + 120.0)) / 250, -1, 1), atol=1e-6)
        np.testing.assert_allclose(obs[SLAVE][4], 2 * (w - 90) / 30 - 1, atol=1e-6)
        seen.append((c, obs[MASTER][:2].copy(), obs[SLAVE][:4].copy()))
    (c0, m0, s0), (c1, m1, s1) = seen
    assert abs(c0 - c1) > 1.0  # two different gates ...
    np.testing.assert_array_equal(m0, m1)  # ... and the same state in their frames
    np.testing.assert_array_equal(s0, s1)
    # appended, the absolute heights tell the two apart
    env = BarCarryEnv(**RANGES, slave_observation="relative", gate_frame=False)
    heights = [at_gate_offsets(env, seed)[2][MASTER][1] for seed in (5, 6)]
    assert heights[0] != heights[1]
    # a fixed width: the frame adds nothing
    assert BarCarryEnv(gate_y=(150.0, 350.0), gate_frame=True).observation_space(MASTER).shape == (2,)


@pytest.mark.parametrize("kwargs, message", [
    ({"gate_y": (300.0, 200.0)}, "low <= high"),
    ({"gate_y_held_out": (200.0, 250.0)}, "inside gate_y"),
    ({"gate_y": (150.0, 350.0), "gate_y_held_out": (100.0, 200.0)}, "inside gate_y"),
    ({"gate_y": (150.0, 350.0), "gate_y_held_out": (150.0, 350.0)}, "leave some"),
    ({"gate_y": (150.0, 350.0), "gate_draw": "held_out"}, "needs gate_y_held_out"),
    ({"gate_width": (0.0, 50.0)}, "positive"),
    ({"gate_y": (40.0, 350.0)}, "do not fit"),
])
def test_bad_gate_ranges_are_one_line_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        BarCarryEnv(**kwargs)


def test_the_api_checkers_pass_with_a_drawn_gate():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # PettingZoo's note on agents of different observation sizes
        parallel_api_test(BarCarryEnv(**RANGES), num_cycles=300)
        check_env(gymnasium.make("rvq/BarCarryJoint-v0", **RANGES).unwrapped)


def test_the_native_vector_env_refuses_a_drawn_gate():
    from rvq.vector.bar import BarJointVectorEnv
    with pytest.raises(ConfigError, match="layout's gate only"):
        BarJointVectorEnv(num_envs=2, engine="reference", gate_y=(150.0, 350.0))


def test_the_frame_draws_the_drawn_wall():
    env = BarCarryEnv(render_mode="rgb_array", gate_y=(150.0, 350.0))
    frames, centres = [], []
    for seed in (0, 1):
        env.reset(seed=seed)
        frames.append(env.render())
        centres.append(env.gate_centre)
    assert abs(centres[0] - centres[1]) > 20
    column = slice(int(frames[0].shape[1] * 430 / 900), int(frames[0].shape[1] * 470 / 900))
    assert not np.array_equal(frames[0][:, column], frames[1][:, column])
