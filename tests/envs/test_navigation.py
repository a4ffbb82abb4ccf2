import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rvq  # noqa: F401  (registers rvq/Navigation-v0)
from rvq.envs.geometry import Rect, shortest_path
from rvq.envs.layouts import BUILTIN_LAYOUTS, NavigationLayout, load_layout
from rvq.envs.navigation import NavigationEnv, move
from rvq.errors import ActionError, ConfigError

RIGHT, LEFT, UP = (np.array([a], dtype=np.float32) for a in (0.0, 1.0, 0.5))


def _env(**kwargs) -> NavigationEnv:
    return NavigationEnv(**kwargs)


# --- the Gymnasium contract --------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"observation": "polar", "heading_noise": 0.2, "distance_noise": 0.1}, {"render_mode": "rgb_array"}],
)
def test_check_env_passes_without_warnings(kwargs):
    env = gym.make("rvq/Navigation-v0", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_make_with_module_prefix_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'rvq' not in sys.modules\n"
        "env = gym.make('rvq:rvq/Navigation-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(type(env.unwrapped).__name__, env.spec.max_episode_steps, info['position'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["NavigationEnv", "500", "(60.0,", "250.0)"]


def test_time_limit_truncates_at_500_steps():
    env = gym.make("rvq/Navigation-v0")
    env.reset(seed=0)
    for step in range(1, 501):
        # Down and up alternately: never reaches the goal, never bumps.
        _, _, terminated, truncated, _ = env.step(-UP if step % 2 else UP)
        assert not terminated
        assert truncated is (step == 500)


def test_pickle_round_trip_continues_identically():
    env = _env(heading_noise=0.3, distance_noise=0.2)
    env.reset(seed=7)
    for _ in range(5):
        env.step(UP)
    twin = pickle.loads(pickle.dumps(env))
    for action in np.linspace(-1, 1, 20, dtype=np.float32):
        a = np.array([action], dtype=np.float32)
        obs, reward, *_ = env.step(a)
        obs_twin, reward_twin, *_ = twin.step(a)
        assert np.array_equal(obs, obs_twin) and reward == reward_twin


def _rollout(seed: int, steps: int = 1000) -> list[tuple[bytes, float, bool, bool]]:
    env = gym.make("rvq/Navigation-v0", layout="cluttered", heading_noise=0.3, distance_noise=0.2)
    env.action_space.seed(seed)
    record = [(env.reset(seed=seed)[0].tobytes(), 0.0, False, False)]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        record.append((obs.tobytes(), reward, terminated, truncated))
        if terminated or truncated:
            record.append((env.reset()[0].tobytes(), 0.0, False, False))
    return record


def test_same_seed_gives_identical_noisy_rollouts():
    first, again, other = _rollout(3), _rollout(3), _rollout(4)
    assert first == again
    assert len({obs for obs, *_ in first}) > 100  # the robot really moved about
    assert first[1:50] != other[1:50]


# --- transitions and rewards -------------------------------------------------------------


def test_a_free_move_goes_step_length_along_the_heading():
    env = _env()
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(UP)
    assert info["position"] == pytest.approx((60.0, 270.0))
    assert reward == -0.01 and not terminated and not info["bumped"]
    _, _, _, _, info = env.step(np.array([0.25], dtype=np.float32))
    assert info["position"] == pytest.approx((60.0 + 20 / math.sqrt(2), 270.0 + 20 / math.sqrt(2)))
    assert info["steps"] == 2 and info["distance_travelled"] == pytest.approx(40.0)


def test_out_of_range_actions_are_clipped():
    env = _env()
    env.reset(seed=0, options={"start": (300.0, 250.0)})
    assert env.step(np.array([3.0], dtype=np.float32))[4]["position"] == pytest.approx((280.0, 250.0))
    assert env.step(np.array([-7.5], dtype=np.float32))[4]["position"] == pytest.approx((260.0, 250.0))


@pytest.mark.parametrize(
    ("start", "action"),
    [((390.0, 250.0), RIGHT), ((380.0, 250.0), RIGHT), ((10.0, 250.0), LEFT), ((60.0, 490.0), UP)],
    ids=["into-obstacle", "just-touching-obstacle", "out-left", "out-top"],
)
def test_a_bump_leaves_the_robot_in_place(start, action):
    env = _env()
    obs_before, _ = env.reset(seed=0, options={"start": start})
    obs, reward, terminated, truncated, info = env.step(action)
    assert info["position"] == start and np.array_equal(obs, obs_before)
    assert reward == -0.1 and info["bumped"] and not terminated and not truncated
    assert info["distance_travelled"] == 0.0 and info["steps"] == 1


def test_bump_can_terminate():
    env = _env(bump_terminates=True, bump_reward=-5.0)
    env.reset(seed=0, options={"start": (390.0, 250.0)})
    _, reward, terminated, _, info = env.step(RIGHT)
    assert reward == -5.0 and terminated and not info["is_success"]


def test_reaching_the_goal_terminates_with_the_goal_reward():
    env = _env(goal_reward=2.5)
    env.reset(seed=0, options={"start": (790.0, 250.0)})
    _, reward, terminated, truncated, info = env.step(RIGHT)
    assert info["position"] == pytest.approx((810.0, 250.0))
    assert reward == 2.5 and terminated and not truncated and info["is_success"]


def test_being_level_with_the_goal_is_not_reaching_it():
    env = _env()
    env.reset(seed=0, options={"start": (820.0, 100.0)})  # the goal's x range, below it
    _, reward, terminated, _, info = env.step(RIGHT)
    assert info["position"] == pytest.approx((840.0, 100.0))
    assert not terminated and reward == -0.01 and not info["is_success"]
    env.reset(seed=0, options={"start": (700.0, 250.0)})  # level with it, to its left
    assert not env.step(RIGHT)[2]


def test_passing_through_the_goal_without_stopping_there_does_not_count():
    env = _env(step_length=200.0)
    env.reset(seed=0, options={"start": (640.0, 250.0)})  # lands at 840, inside the goal
    assert env.step(RIGHT)[2]
    env.reset(seed=0, options={"start": (680.0, 250.0)})  # crosses 800..870, lands at 880
    _, reward, terminated, _, info = env.step(RIGHT)
    assert not terminated and reward == -0.01 and info["position"] == pytest.approx((880.0, 250.0))


def test_noise_perturbs_the_move_as_documented():
    heading_only = _env(heading_noise=0.5)
    heading_only.reset(seed=1)
    x, y = heading_only.step(RIGHT)[4]["position"]
    assert math.hypot(x - 60.0, y - 250.0) == pytest.approx(20.0) and abs(y - 250.0) > 1e-6
    distance_only = _env(distance_noise=0.5)
    distance_only.reset(seed=1)
    x, y = distance_only.step(RIGHT)[4]["position"]
    assert y == 250.0 and x != pytest.approx(80.0)


def test_move_is_the_same_on_an_array_or_plain_rows():
    field = (0.0, 0.0, 900.0, 500.0)
    boxes = np.array([[400.0, 80.0, 480.0, 380.0]])
    assert move(390.0, 250.0, 0.0, 20.0, boxes, field) == (390.0, 250.0, True)
    assert move(390.0, 250.0, 0.0, 20.0, boxes.tolist(), field) == (390.0, 250.0, True)
    nx, ny, bumped = move(390.0, 250.0, math.pi, 20.0, boxes, field)
    assert (nx, ny, bumped) == (pytest.approx(370.0), pytest.approx(250.0), False)
    assert type(nx) is float


# --- actions that are errors ---------------------------------------------------------------


@pytest.mark.parametrize(
    "action",
    [np.array([np.nan], np.float32), np.array([np.inf]), [-np.inf], np.zeros(2), np.zeros((1, 1)), 0.5, "left"],
    ids=["nan", "inf", "-inf-list", "two", "matrix", "scalar", "text"],
)
def test_malformed_actions_raise_action_error(action):
    env = _env()
    env.reset(seed=0)
    with pytest.raises(ActionError) as excinfo:
        env.step(action)
    assert "\n" not in str(excinfo.value) and "action" in str(excinfo.value)


# --- observations ----------------------------------------------------------------------------


def test_cartesian_observation_scales_the_field():
    env = _env()
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32
    assert obs.tolist() == pytest.approx([60 / 450 - 1, 0.0])
    env.reset(options={"start": (900.0, 0.0)})
    assert env._observe().tolist() == [1.0, -1.0]


def test_polar_observation_has_distance_and_bearing_and_stays_in_bounds():
    env = _env(observation="polar", heading_noise=0.5)
    obs, _ = env.reset(seed=0)
    diagonal = math.hypot(900.0, 500.0)
    assert obs.tolist() == pytest.approx([775.0 / diagonal * 2 - 1, 0.0], abs=1e-6)
    env.reset(options={"start": (835.0, 100.0)})  # straight below the goal centre
    assert env._observe()[1] == pytest.approx(0.5)
    env.action_space.seed(0)
    for _ in range(300):
        obs = env.step(env.action_space.sample())[0]
        assert env.observation_space.contains(obs)


# --- layouts ---------------------------------------------------------------------------------


def test_default_optimal_path_goes_round_the_obstacle():
    env = _env()
    layout = env.layout
    straight = math.dist(layout.start, (800.0, 250.0))  # to the nearest point of the goal
    assert env.optimal_path_length > straight
    expected, _ = shortest_path(layout.start, (800.0, 300.0), layout.obstacles, layout.field)
    assert env.optimal_path_length == pytest.approx(expected)
    assert env.optimal_path_length == pytest.approx(773.8539445, abs=1e-6)
    assert env.optimal_steps == 39 == math.ceil(env.optimal_path_length / 20.0)
    assert _env(step_length=10.0).optimal_steps == 78


def test_every_builtin_layout_loads_and_is_solvable():
    for name in BUILTIN_LAYOUTS:
        layout = load_layout(name)
        assert layout.name == name and math.isfinite(layout.shortest_path()[0])
    assert load_layout("empty").shortest_path()[0] == 740.0
    assert len(load_layout("cluttered").obstacles) >= 4


def _layout(**overrides) -> NavigationLayout:
    base = dict(name="test", obstacles=(Rect(400, 80, 480, 380),), start=(60, 250), goal=Rect(800, 200, 870, 300))
    return NavigationLayout(**{**base, **overrides})


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"start": (450, 250)}, ["start", "obstacle 0"]),
        ({"start": (400, 250)}, ["start", "obstacle 0"]),
        ({"start": (-5, 250)}, ["start", "outside the field"]),
        ({"start": (820, 250)}, ["start", "goal"]),
        ({"goal": Rect(850, 200, 950, 300)}, ["goal", "not inside the field"]),
        ({"goal": Rect(450, 200, 600, 300)}, ["goal", "overlaps obstacle 0"]),
        ({"obstacles": (Rect(400, 0, 480, 250), Rect(480, 250, 560, 500))}, ["obstacles 0 and 1", "touch"]),
        ({"obstacles": (Rect(400, 0, 480, 500),)}, ["cannot be reached"]),
        ({"start": (math.inf, 250)}, ["start", "non-finite"]),
    ],
)
def test_bad_layouts_raise_config_error_naming_the_problem(overrides, words):
    with pytest.raises(ConfigError) as excinfo:
        NavigationEnv(layout=_layout(**overrides))
    message = str(excinfo.value)
    assert "'test'" in message and "\n" not in message
    for word in words:
        assert word in message


def test_unknown_layout_name_lists_the_builtins():
    with pytest.raises(ConfigError, match="unknown layout 'mazey'.*default, empty, cluttered"):
        load_layout("mazey")


def _write(tmp_path, text: str):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    return path


def test_layout_from_a_toml_file(tmp_path):
    path = _write(tmp_path, "start = [50, 50]\ngoal = [700, 400, 800, 480]\nobstacles = [[300, 0, 350, 300]]\n")
    env = NavigationEnv(layout=path)
    assert env.layout.name == "mine" and env.layout.obstacles == (Rect(300, 0, 350, 300),)
    assert env.reset(seed=0)[1]["position"] == (50.0, 50.0)
    assert NavigationEnv(layout=str(path)).layout == env.layout


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("start = [50, 50\n", ["mine.toml", "malformed TOML"]),
        ("goal = [700, 400, 800, 480]\n", ["mine.toml", "missing key 'start'"]),
        ("start = [50, 50]\ngoal = [700, 400, 800, 480]\nwalls = []\n", ["mine.toml", "unknown key 'walls'"]),
        ("start = [50]\ngoal = [700, 400, 800, 480]\n", ["mine.toml", "start"]),
        ("start = [50, 50]\ngoal = [800, 400, 700, 480]\n", ["mine.toml", "goal", "empty"]),
        ("start = [50, 50]\ngoal = [700, 400, 800, 480]\nobstacles = [[1, 2, 3]]\n", ["obstacles[0]"]),
    ],
    ids=["malformed", "missing", "extra", "short-point", "empty-rect", "short-rect"],
)
def test_bad_layout_files_raise_config_error_naming_file_and_key(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as excinfo:
        load_layout(path)
    for word in words:
        assert word in str(excinfo.value)


def test_missing_layout_file():
    with pytest.raises(ConfigError, match="not found"):
        load_layout("no/such/layout.toml")


# --- arguments and reset options -------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"step_length": 0.0}, "step_length"),
        ({"heading_noise": -0.1}, "heading_noise"),
        ({"goal_reward": math.nan}, "goal_reward"),
        ({"observation": "pixels"}, "observation"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"bump_terminates": 1}, "bump_terminates"),
    ],
)
def test_bad_arguments_raise_config_error(kwargs, word):
    with pytest.raises(ConfigError, match=word):
        NavigationEnv(**kwargs)


def test_reset_start_option_is_validated():
    env = _env()
    assert env.reset(seed=0, options={"start": [100, 100]})[1]["position"] == (100.0, 100.0)
    with pytest.raises(ConfigError, match=r"options\['start'\].*obstacle"):
        env.reset(options={"start": (450.0, 250.0)})
    with pytest.raises(ConfigError, match="start"):
        env.reset(options={"start": (1.0, 2.0, 3.0)})
    with pytest.raises(ConfigError, match="unknown reset option 'goal'"):
        env.reset(options={"goal": (1.0, 2.0)})
    assert env.reset()[1]["position"] == (60.0, 250.0)


def test_reset_clears_the_counters():
    env = _env()
    env.reset(seed=0)
    env.step(UP)
    assert env.reset()[1] == {
        "position": (60.0, 250.0), "bumped": False, "steps": 0, "distance_travelled": 0.0, "is_success": False,
    }


# --- rendering -------------------------------------------------------------------------------


def test_rgb_array_frame_shows_the_robot_moving():
    env = _env(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.shape == (400, 720, 3)
    env.step(UP)
    second = env.render()
    changed = np.any(first != second, axis=-1)
    assert changed.any()
    rows, cols = np.nonzero(changed)
    # The change is around the robot's old and new places, x 60, y 250..270 (column 48, rows 184..200).
    assert 30 <= cols.min() and cols.max() <= 66 and 170 <= rows.min() and rows.max() <= 215
    assert np.array_equal(env.render(), second)


def test_render_without_a_mode_returns_none():
    env = _env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render mode"):
        assert env.render() is None


def test_human_mode_draws_into_one_window_and_close_shuts_it():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    env = _env(render_mode="human")
    env.reset(seed=0)
    figure = env._human_state["figure"]
    env.step(UP)
    assert env._human_state["figure"] is figure
    assert pickle.loads(pickle.dumps(env))._human_state == {}
    env.close()
    assert not plt.fignum_exists(figure.number)
