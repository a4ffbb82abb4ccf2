"""The bar-carrying environment: PettingZoo/Gymnasium API conformance, physics, rewards, layouts."""

from __future__ import annotations

import math
import warnings
from importlib import resources

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st
from pettingzoo.test import api_test, parallel_api_test, render_test

from rvq.envs import bar_carry_v0, bar_layouts
from rvq.envs.bar_carry import MASTER, SLAVE, BarCarryEnv, segment_touches_box
from rvq.envs.bar_joint import BarCarryJointEnv
from rvq.envs.bar_layouts import load_bar_layout, master_min_steps
from rvq.envs.geometry import Rect, segment_intersects_rect
from rvq.errors import ActionError, ConfigError, RvqError

# Headings as actions (action * pi): the paper's basic directions.
E, W, SE, NE = 0.0, 1.0, -0.25, 0.25
# The slave steps 24 and the master 20: zigzagging at +-33.6 degrees the slave keeps pace in x.
ZIG = math.acos(20 / 24) / math.pi


def zigzag(count: int) -> list[tuple[int, float, float]]:
    return [(1, E, ZIG if k % 2 == 0 else -ZIG) for k in range(count)]


# (steps, master action, slave action): swing the upright bar round in alternating
# "master east, slave west" (turns it) and "master south-east, slave north-east" (shortens
# its vertical extent) moves, then carry it level through the gate.
SCRIPT_BAR_1 = [(3, E, W), (2, SE, NE), (2, E, W), (2, SE, NE), (1, E, W), (2, SE, NE), (3, SE, E)] + zigzag(20)
SCRIPT_BAR_15 = [(4, E, W), (3, SE, NE), (3, E, W), (3, SE, NE), (1, E, W), (3, SE, NE), (1, E, W), (2, SE, NE)] + zigzag(20)

# The heterogeneous agents (2-D master, 5-D slave) are what PettingZoo's API test warns
# about; every other warning fails the test.
HETEROGENEOUS_AGENT_WARNINGS = ("Agents have different observation space sizes", "Observations are different shapes")


@pytest.fixture(autouse=True)
def headless_matplotlib():
    import matplotlib.pyplot as plt

    plt.switch_backend("Agg")
    yield
    plt.close("all")


def act(master: float, slave: float) -> dict[str, np.ndarray]:
    return {MASTER: np.array([master], np.float32), SLAVE: np.array([slave], np.float32)}


def run_script(env: BarCarryEnv, script) -> list[tuple]:
    results = []
    for count, master, slave in script:
        for _ in range(count):
            results.append(env.step(act(master, slave)))
    return results


# --- API conformance ------------------------------------------------------------------


def test_parallel_api():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(bar_carry_v0.parallel_env(), num_cycles=200)


def test_aec_api():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for message in HETEROGENEOUS_AGENT_WARNINGS:
            warnings.filterwarnings("ignore", message=message)
        api_test(bar_carry_v0.env(), num_cycles=200)


def test_render_modes_through_aec():
    render_test(lambda render_mode: bar_carry_v0.env(render_mode=render_mode))


def test_rgb_frame_shows_wall_and_both_robots():
    env = BarCarryEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        env.step(act(E, W))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (400, 720, 3)
    scale = 720 / 900
    wall_pixel = frame[round((500 - 100) * scale), round(450 * scale)]
    gate_pixel = frame[round((500 - 250) * scale), round(450 * scale)]
    assert tuple(wall_pixel) == (90, 90, 90)
    assert tuple(gate_pixel) == (255, 255, 255)
    robots_and_trails = ((31, 119, 180), (230, 120, 20), (150, 190, 225), (245, 195, 150))
    for colour in robots_and_trails:
        assert np.all(frame == colour, axis=-1).any(), colour


def test_raw_env_is_unwrapped_aec_view():
    raw = bar_carry_v0.raw_env()
    assert raw.unwrapped.__class__ is BarCarryEnv
    assert raw.possible_agents == [MASTER, SLAVE]


# --- determinism ----------------------------------------------------------------------


def _trajectory(seed: int, steps: int = 300):
    env = BarCarryEnv(start_noise=15.0, heading_noise=0.3, max_cycles=120)
    actions = np.random.default_rng(1).uniform(-1, 1, size=(steps, 2)).astype(np.float32)
    records = [env.reset(seed=seed)]
    for master, slave in actions:
        if not env.agents:
            records.append(env.reset())
        records.append(env.step(act(master, slave)))
    return records


def _assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _assert_same(a[key], b[key])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    else:
        assert a == b


def test_same_seed_same_300_steps_with_noise():
    first, second = _trajectory(seed=5), _trajectory(seed=5)
    _assert_same(first, second)
    assert sum(1 for r in first if len(r) == 2) > 1, "the trajectory should cross an episode boundary"


@pytest.mark.parametrize("noise", [{"start_noise": 15.0}, {"heading_noise": 0.3}])
def test_each_noise_source_depends_on_the_seed(noise):
    def positions_after_steps(seed):
        env = BarCarryEnv(**noise)
        env.reset(seed=seed)
        for _ in range(5):
            env.step(act(E, E))
        return env.positions

    assert positions_after_steps(5) == positions_after_steps(5)
    assert positions_after_steps(5) != positions_after_steps(6)


# --- physics and rewards --------------------------------------------------------------


def test_heading_convention():
    env = BarCarryEnv()
    env.reset(seed=0)
    env.step(act(0.0, 0.5))
    (mx, my), (sx, sy) = env.positions
    assert (mx, my) == pytest.approx((140.0, 400.0))
    assert (sx, sy) == pytest.approx((120.0, 184.0))


def test_bar_crossing_wall_is_undone():
    env = BarCarryEnv()
    # The bar runs through the gate; lifting the master's end would drag it into the wall's top half.
    env.reset(seed=0, options={"master_start": (490.0, 290.0), "slave_start": (270.0, 210.0)})
    _, rewards, _, _, infos = env.step(act(0.5, E))
    assert env.positions == ((490.0, 290.0), (270.0, 210.0))
    assert infos[MASTER]["violation"] == "bar_obstacle"
    assert infos[SLAVE]["violation"] == "bar_obstacle"
    assert rewards[MASTER] == pytest.approx(-0.01 - 0.1)
    assert rewards[SLAVE] == 0.0


def test_too_long_bar_undoes_only_the_slave_when_that_suffices():
    env = BarCarryEnv()
    env.reset(seed=0, options={"master_start": (285.0, 250.0), "slave_start": (30.0, 250.0)})
    _, rewards, _, _, infos = env.step(act(E, W))
    assert env.positions == ((305.0, 250.0), (30.0, 250.0))
    assert infos[MASTER]["violation"] is None
    assert infos[SLAVE]["violation"] == "bar_too_long"
    assert rewards[MASTER] == pytest.approx(-0.01)
    assert rewards[SLAVE] == 0.0


def test_too_short_bar_undoes_both_moves():
    env = BarCarryEnv()
    env.reset(seed=0, options={"master_start": (230.0, 250.0), "slave_start": (30.0, 250.0)})
    _, _, _, _, infos = env.step(act(W, E))
    assert env.positions == ((230.0, 250.0), (30.0, 250.0))
    assert infos[MASTER]["violation"] == infos[SLAVE]["violation"] == "bar_too_short"


def test_robot_leaving_field_stays_and_the_other_moves():
    env = BarCarryEnv()
    env.reset(seed=0, options={"master_start": (250.0, 250.0), "slave_start": (10.0, 250.0)})
    _, rewards, _, _, infos = env.step(act(0.5, W))
    assert env.positions == (pytest.approx((250.0, 270.0)), (10.0, 250.0))
    assert infos[SLAVE]["violation"] == "out_of_field"
    assert infos[MASTER]["violation"] is None
    assert rewards[SLAVE] == 0.0


def test_random_walk_never_leaves_a_valid_configuration():
    env = BarCarryEnv(heading_noise=0.5, max_cycles=10_000)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    layout = env.layout
    for master, slave in rng.uniform(-1, 1, size=(1500, 2)):
        env.step(act(master, slave))
        m, s = env.positions
        assert env.bar_min <= env.bar_length <= env.bar_max
        assert layout.field.contains(m) and layout.field.contains(s)
        for o in layout.obstacles:
            assert not segment_intersects_rect(m, s, o)


def test_slave_reward_is_one_at_mid_length_and_zero_at_the_limits():
    env = BarCarryEnv(slave_step=20.0)  # equal steps in one direction keep the bar's length
    mid = 0.5 * (200.0 + 282.8427)
    env.reset(seed=0, options={"master_start": (100.0 + mid, 250.0), "slave_start": (100.0, 250.0)})
    _, rewards, _, _, infos = env.step(act(E, E))
    assert infos[SLAVE]["violation"] is None
    assert rewards[SLAVE] == pytest.approx(1.0)
    env.reset(seed=0, options={"master_start": (300.0, 250.0), "slave_start": (100.0, 250.0)})
    assert env.step(act(E, E))[1][SLAVE] == pytest.approx(0.0, abs=1e-9)
    quarter = 200.0 + 0.25 * 82.8427
    env.reset(seed=0, options={"master_start": (100.0 + quarter, 250.0), "slave_start": (100.0, 250.0)})
    assert env.step(act(E, E))[1][SLAVE] == pytest.approx(0.5)


def test_observations_are_normalised_as_documented():
    env = BarCarryEnv()
    observations, _ = env.reset(seed=0)
    np.testing.assert_allclose(observations[MASTER], [120 / 450 - 1, 400 / 250 - 1], rtol=1e-6)
    length_norm = 2 * (240 - 200) / 82.8427 - 1
    np.testing.assert_allclose(
        observations[SLAVE], [120 / 450 - 1, 160 / 250 - 1, 0.0, 240 / 282.8427, length_norm], rtol=1e-6
    )
    long_bar = BarCarryEnv(bar_scale=1.5)
    observations, _ = long_bar.reset(seed=0, options={"master_start": (400.0, 300.0), "slave_start": (100.0, 150.0)})
    longest, length = 1.5 * 282.8427, math.hypot(300, 150)
    expected = [300 / longest, 150 / longest, 2 * (length - 300) / (1.5 * 82.8427) - 1]
    np.testing.assert_allclose(observations[SLAVE][2:], expected, rtol=1e-6)
    paper_view = BarCarryEnv(slave_observation="relative")
    assert paper_view.reset(seed=0)[0][SLAVE].shape == (4,)


def test_scripted_team_passes_the_gate_and_terminates():
    env = BarCarryEnv()
    env.reset(seed=0)
    results = run_script(env, SCRIPT_BAR_1)
    assert all(info[a]["violation"] is None for *_, info in results for a in (MASTER, SLAVE))
    assert not any(term[MASTER] for _, _, term, _, _ in results[:-1])
    _, rewards, terminations, truncations, infos = results[-1]
    assert terminations == {MASTER: True, SLAVE: True} and not any(truncations.values())
    assert infos[SLAVE]["past_wall"] and env.layout.goal.contains(infos[MASTER]["position"])
    assert rewards[MASTER] == pytest.approx(1.0 - 0.01)
    assert env.agents == []
    assert len(results) >= master_min_steps(env.layout, 20.0)


def test_bar_one_and_a_half_times_longer_still_passes():
    env = BarCarryEnv(bar_scale=1.5)
    env.reset(seed=0)
    assert env.positions[1] == (120.0, 40.0)
    assert env.layout.gate.y1 - env.layout.gate.y0 < env.bar_min, "the gate must need the bar turned"
    results = run_script(env, SCRIPT_BAR_15)
    assert all(info[a]["violation"] is None for *_, info in results for a in (MASTER, SLAVE))
    assert results[-1][2] == {MASTER: True, SLAVE: True}


def test_upright_bar_cannot_pass_the_gate():
    env = BarCarryEnv(slave_step=20.0, max_cycles=30)
    env.reset(seed=0, options={"master_start": (380.0, 350.0), "slave_start": (380.0, 130.0)})
    for _ in range(30):
        *_, infos = env.step(act(E, E))
    (mx, _), (sx, _) = env.positions
    assert mx < 420 and sx < 420
    assert infos[MASTER]["violation"] == "obstacle"


def test_truncation_at_max_cycles():
    env = BarCarryEnv(max_cycles=30)
    env.max_cycles = 3  # PettingZoo's parallel API test sets the attribute, so it must count
    env.reset(seed=0)
    for step in range(3):
        _, _, terminations, truncations, _ = env.step(act(0.5, 0.5) if step % 2 else act(-0.5, -0.5))
    assert truncations == {MASTER: True, SLAVE: True} and not any(terminations.values())
    assert env.agents == []
    with pytest.raises(RvqError, match="reset"):
        env.step(act(E, E))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_action_raises_naming_the_agent(bad):
    env = BarCarryEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError, match="robot_1"):
        env.step(act(E, bad))


@pytest.mark.parametrize("make", [bar_carry_v0.env, bar_carry_v0.raw_env])
@pytest.mark.parametrize("bad, why", [(np.array([np.nan], np.float32), "not finite"), (np.zeros(3), "shape")])
def test_a_bad_action_through_aec_is_refused_at_its_own_turn_and_the_env_goes_on(make, bad, why):
    aec = make()
    aec.reset(seed=0)
    with pytest.raises(ActionError, match=f"robot_0.*{why}"):
        aec.step(bad)
    assert aec.agent_selection == MASTER
    aec.step(np.array([0.0], np.float32))
    with pytest.raises(ActionError, match=f"robot_1.*{why}"):
        aec.step(bad)
    aec.step(np.array([0.0], np.float32))  # the move happens: the next turn is the master's again
    assert aec.agent_selection == MASTER and aec.unwrapped.num_steps == 1


def test_malformed_actions_raise():
    env = BarCarryEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError, match="shape"):
        env.step({MASTER: np.zeros(2), SLAVE: np.zeros(1)})
    with pytest.raises(ActionError, match="no action given for robot_1"):
        env.step({MASTER: np.zeros(1)})


# --- the transition's geometry twin ---------------------------------------------------

coordinate = st.integers(-3, 12).map(float)


@given(coordinate, coordinate, coordinate, coordinate, coordinate, coordinate, st.integers(1, 6), st.integers(1, 6))
def test_segment_twin_matches_geometry(px, py, qx, qy, x0, y0, w, h):
    box = Rect(x0, y0, x0 + w, y0 + h)
    expected = segment_intersects_rect((px, py), (qx, qy), box)
    assert segment_touches_box(px, py, qx, qy, box.x0, box.y0, box.x1, box.y1) == expected


# --- layouts --------------------------------------------------------------------------


def test_default_layout_minimum_steps_match_its_documentation():
    layout = load_bar_layout()
    assert master_min_steps(layout, 20.0) == 33
    assert bar_layouts.master_shortest_distance(layout) == pytest.approx(656.2278, abs=1e-3)
    toml_text = resources.files("rvq.envs").joinpath("layouts", "bar_gate.toml").read_text()
    assert "= 33 steps" in toml_text and "33 master steps" in bar_layouts.__doc__


GOOD_LAYOUT = """
field = [0, 0, 900, 500]
obstacles = [[420, 0, 480, 200], [420, 300, 480, 500]]
gate = [420, 200, 480, 300]
goal = [760, 170, 900, 330]
master_start = [120, 400]
slave_start = [120, 160]
"""


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("master_start = [120, 400]", "master_start = [450, 400]"), "master_start .* inside obstacle 1"),
        (("slave_start = [120, 160]", "slave_start = [120, 600]"), "slave_start .* outside the field"),
        (("gate = [420, 200, 480, 300]", "gate = [420, 200, 480]"), "gate must be 4 finite numbers"),
        (("goal = [760, 170, 900, 330]", "goal = [300, 170, 400, 330]"), "goal must lie beyond the gate"),
        (("field = [0, 0, 900, 500]", "field = [0, 0, 900, 500]\nwalls = 3"), "unknown key 'walls'"),
        (("obstacles = [[420, 0, 480, 200]", "obstacles = [[480, 0, 420, 200]"), r"obstacles\[0\].*x0 < x1"),
        (("goal = [760, 170, 900, 330]", "goal = [760, 170, 900, 330"), "malformed TOML"),
    ],
)
def test_bad_layout_is_a_one_line_config_error(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD_LAYOUT.replace(*edit))
    with pytest.raises(ConfigError, match=message) as caught:
        load_bar_layout(path)
    assert "\n" not in str(caught.value)


def test_good_custom_layout_loads_from_a_path(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(GOOD_LAYOUT)
    assert BarCarryEnv(layout=str(path)).layout.name == "mine"


def test_unknown_layout_name():
    with pytest.raises(ConfigError, match="unknown bar layout 'bar_nowhere' .*known: bar_gate"):
        BarCarryEnv(layout="bar_nowhere")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"bar_min": 250.0}, r"bar length at the start is 240.00, outside \[250, 282.843\]"),
        ({"bar_scale": 2.0}, r"slave start \(120, -80\) is outside the field"),
        ({"bar_max": 150.0}, "bar_max must exceed bar_min"),
        ({"master_stride": 3.0}, "unknown config key 'master_stride'"),
    ],
)
def test_bad_parameters_are_config_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        BarCarryEnv(**kwargs)


# --- the joint single-agent wrapper ---------------------------------------------------

_TEST_ID = "rvq-test/BarCarryJoint-v0"
if _TEST_ID not in gymnasium.registry:
    # A private id gives the checker a spec, so it also tries every render mode.
    gymnasium.register(id=_TEST_ID, entry_point="rvq.envs.bar_joint:BarCarryJointEnv")


def test_joint_env_passes_gymnasium_checker_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(_TEST_ID, heading_noise=0.1)
        check_env(env.unwrapped)


def test_joint_env_episode_matches_the_parallel_env():
    kwargs = {"heading_noise": 0.2, "start_noise": 10.0, "max_cycles": 60}
    joint, team = BarCarryJointEnv(**kwargs), BarCarryEnv(**kwargs)
    joint_obs, _ = joint.reset(seed=11)
    team_obs, _ = team.reset(seed=11)
    actions = np.random.default_rng(2).uniform(-1, 1, size=(60, 2)).astype(np.float32)
    for action in actions:
        np.testing.assert_array_equal(joint_obs, np.concatenate([team_obs[MASTER], team_obs[SLAVE]]))
        joint_obs, reward, terminated, truncated, info = joint.step(action)
        team_obs, rewards, terminations, truncations, infos = team.step(act(*action))
        assert reward == rewards[MASTER] + rewards[SLAVE]
        assert (terminated, truncated) == (terminations[MASTER], truncations[MASTER])
        assert info[MASTER] == infos[MASTER] and info[SLAVE] == infos[SLAVE]
    assert truncated


def test_joint_env_registered_by_rvq():
    # importing rvq registers it (rvq/__init__.py): a registration that broke fails here
    assert "rvq/BarCarryJoint-v0" in gymnasium.registry
    env = gymnasium.make("rvq/BarCarryJoint-v0")
    assert isinstance(env.unwrapped, BarCarryJointEnv)
