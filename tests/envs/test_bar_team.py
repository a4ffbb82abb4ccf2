"""The bar task for N robots: the two-robot task unchanged, bit for bit, and the API checkers for N = 2, 3, 4, 6."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, render_test

from rvq.envs import bar_carry_v0
from rvq.envs.bar_carry import BarCarryEnv
from rvq.envs.bar_chain import chain_step, describe_robot
from rvq.envs.bar_joint import BarCarryJointEnv
from rvq.envs.bar_layouts import team_may_start
from rvq.envs.bar_rules import MASTER, SLAVE, bar_step, describe_violation
from rvq.envs.geometry import segment_intersects_rect
from rvq.errors import ActionError, ConfigError

TRACE = Path(__file__).with_name("bar_two_robot_trace.json")
TEAMS = [2, 3, 4, 6]
HETEROGENEOUS_AGENT_WARNINGS = ("Agents have different observation space sizes", "Observations are different shapes")


def _trace_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bar_two_robot_trace", TRACE.with_suffix(".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(autouse=True)
def headless_matplotlib():
    import matplotlib.pyplot as plt

    plt.switch_backend("Agg")
    yield
    plt.close("all")


def _without_undone(event: dict) -> dict:
    """``event`` with its infos' ``undone_by_bar`` taken out (added after the trace was recorded), each
    checked against the rule the reference loop once read from the violation's names."""
    infos = next(iter(event.values()))[-1]
    for info in infos.values():
        violation = info["violation"]
        expected = violation is not None and all(v.startswith("bar_") for v in violation.split("+"))
        assert info.pop("undone_by_bar") is expected, info
    return event


def test_two_robots_replay_the_recorded_trace_bit_for_bit():
    recorded = json.loads(TRACE.read_text(encoding="utf-8"))
    trace = _trace_module()
    assert len(recorded["cases"]) == len(trace.CASES) == 4
    for i, case in enumerate(recorded["cases"]):
        replayed = trace.record(case["kwargs"], i)
        assert replayed["actions"] == case["actions"]
        assert len(replayed["events"]) == len(case["events"]) > trace.STEPS
        for t, (got, expected) in enumerate(zip(replayed["events"], case["events"])):
            assert _without_undone(got) == expected, (i, t)
    steps = [e["step"] for c in recorded["cases"] for e in c["events"] if "step" in e]
    # the trace is worth comparing: violations, rewards of both signs and episode ends are in it
    assert any(s[4][SLAVE]["violation"] for s in steps) and any(s[4][MASTER]["violation"] for s in steps)
    assert any(s[1][SLAVE] > 0.5 for s in steps) and any(s[3][MASTER] for s in steps)


def test_two_robots_are_the_default_and_the_paper_agents():
    env = BarCarryEnv()
    assert env.n_robots == 2 and env.possible_agents == [MASTER, SLAVE]


def test_the_far_side_for_a_chain_fits_a_straight_chain_and_leaves_two_robots_the_paper_field():
    from rvq.envs.bar_config import BarCarryConfig
    from rvq.envs.bar_layouts import load_bar_layout, master_min_steps

    paper = load_bar_layout("bar_gate")
    assert BarCarryConfig(n_robots=2, far_side="chain").team_layout() == paper
    mid = 0.5 * (200.0 + 282.8427)
    for n in (3, 4, 6):
        layout = BarCarryConfig(n_robots=n, far_side="chain").team_layout()
        assert layout.obstacles == paper.obstacles and layout.gate == paper.gate
        assert layout.master_start == paper.master_start and layout.slave_start == paper.slave_start
        assert layout.field.x1 == pytest.approx(900.0 + (n - 2) * mid)
        assert layout.goal.x0 == pytest.approx(760.0 + (n - 2) * mid)
        # a straight chain at mid length, master at the goal's near edge: its tail is past the wall
        assert layout.goal.x0 - (n - 1) * mid > paper.finish_x
        assert BarCarryConfig(n_robots=n).team_layout() == paper
    # 33 master steps on the paper's field; 45 and 57 with the far side of three and four robots
    assert [master_min_steps(BarCarryConfig(n_robots=n, far_side="chain").team_layout(), 20.0)
            for n in (2, 3, 4)] == [33, 45, 57]
    # a chain's master stands in front of its zigzag: its minimum and its pretraining start from there
    for n, far_side, start, steps in ((2, "chain", (120.0, 400.0), 33), (3, "layout", (200.0, 400.0), 30),
                                      (3, "chain", (200.0, 400.0), 42), (6, "layout", (320.0, 400.0), 25)):
        cfg = BarCarryConfig(n_robots=n, far_side=far_side)
        assert cfg.master_layout().master_start == start == BarCarryEnv(config=cfg).starts[0]
        assert master_min_steps(cfg.master_layout(), 20.0) == steps
    env = BarCarryEnv(n_robots=3, far_side="chain")
    assert env.layout.field.x1 == pytest.approx(900.0 + mid)
    with pytest.raises(ConfigError, match="far_side must be"):
        BarCarryEnv(n_robots=3, far_side="wide")


@pytest.mark.parametrize("n", TEAMS)
def test_parallel_api(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(bar_carry_v0.parallel_env(n_robots=n, heading_noise=0.1), num_cycles=200)


@pytest.mark.parametrize("n", TEAMS)
def test_aec_api(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for message in HETEROGENEOUS_AGENT_WARNINGS:
            warnings.filterwarnings("ignore", message=message)
        api_test(bar_carry_v0.env(n_robots=n), num_cycles=200)


@pytest.mark.parametrize("n", TEAMS)
def test_render_test(n):
    render_test(lambda render_mode: bar_carry_v0.env(render_mode=render_mode, n_robots=n))
    if n >= 3:  # the lengthened field draws too
        parallel_api_test(bar_carry_v0.parallel_env(n_robots=n, far_side="chain"), num_cycles=50)
        render_test(lambda render_mode: bar_carry_v0.env(render_mode=render_mode, n_robots=n, far_side="chain"))


_TEST_ID = "rvq-test/BarCarryJointTeam-v0"
if _TEST_ID not in gymnasium.registry:
    gymnasium.register(id=_TEST_ID, entry_point="rvq.envs.bar_joint:BarCarryJointEnv")


@pytest.mark.parametrize("n", TEAMS)
def test_joint_env_passes_gymnasium_checker(n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(_TEST_ID, n_robots=n, heading_noise=0.1, start_noise=5.0)
        check_env(env.unwrapped)
    assert env.action_space.shape == (n,)
    assert env.observation_space.shape == (2 + 5 * (n - 1),)


@pytest.mark.parametrize("n", TEAMS)
def test_supersuit_wrappers(n):
    ss = pytest.importorskip("supersuit")
    env = ss.pad_observations_v0(bar_carry_v0.parallel_env(n_robots=n, max_cycles=20))
    env = ss.pad_action_space_v0(env)
    observations, _ = env.reset(seed=0)
    assert {o.shape for o in observations.values()} == {(5,)}
    vector = ss.pettingzoo_env_to_vec_env_v1(env)
    vector = ss.concat_vec_envs_v1(vector, 2, num_cpus=0, base_class="gymnasium")
    obs, _ = vector.reset(seed=0)
    assert obs.shape == (2 * n, 5)
    for _ in range(25):
        obs, rewards, terminations, truncations, infos = vector.step(np.zeros((2 * n, 1), np.float32))
    assert obs.shape == (2 * n, 5) and rewards.shape == (2 * n,)
    vector.close()


# --- the chain's rules ------------------------------------------------------------------


def _acts(*values: float) -> dict[str, np.ndarray]:
    return {f"robot_{k}": np.array([v], np.float32) for k, v in enumerate(values)}


def test_a_chain_of_two_steps_as_the_paper_bar():
    """chain_step at N = 2 moves, flags and rewards as bar_step, from random valid states and actions."""
    env = BarCarryEnv(heading_noise=0.3, max_cycles=3)
    env.reset(seed=0)
    world = env.world().plain()
    rng = np.random.default_rng(4)
    pos, prev, headings = np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2)
    flags, faults, rewards = np.zeros(2, np.int64), np.zeros(2, np.int64), np.zeros(2)
    violations, compared = set(), 0
    for _ in range(4000):
        mx, my = float(rng.uniform(0.0, 900.0)), float(rng.uniform(0.0, 500.0))
        angle, length = rng.uniform(-np.pi, np.pi), rng.uniform(env.bar_min, env.bar_max)
        sx, sy = float(mx + length * np.cos(angle)), float(my + length * np.sin(angle))
        if not team_may_start(world.field, world.obstacles, mx, my, sx, sy, env.bar_min, env.bar_max):
            continue  # a state no step reaches
        compared += 1
        steps = int(rng.integers(0, 3))
        fractions = rng.uniform(-1.5, 1.5, size=2)
        seed = int(rng.integers(1 << 30))
        noise, twin = np.random.default_rng(seed), np.random.default_rng(seed)
        pos[:] = ((mx, my), (sx, sy))
        done = chain_step(world, noise, pos, prev, steps, fractions, headings, flags, faults, rewards)
        *moved, f, master_reward, slave_reward, terminated, truncated = bar_step(
            world, twin, mx, my, sx, sy, steps, fractions[0], fractions[1])
        assert pos.ravel().tolist() == moved
        assert rewards.tolist() == [master_reward, slave_reward]
        assert done == (terminated, truncated)
        names = [describe_robot(int(x)) for x in flags]
        assert names == [describe_violation(f, MASTER), describe_violation(f, SLAVE)]
        violations.update(names)
    assert compared > 1000
    assert {"bar_too_long", "bar_too_short", "bar_obstacle", "obstacle", "out_of_field"} <= {
        part for name in violations if name for part in name.split("+")}


def test_the_chain_gives_way_at_its_tail_then_at_its_leader():
    env = BarCarryEnv(n_robots=3)
    # link 1 at 277.8 of 282.8: the master east and robot_1 west make it too long
    env.reset(seed=0, options={"starts": [(300.0, 400.0), (160.0, 160.0), (120.0, 400.0)]})
    _, rewards, _, _, infos = env.step(_acts(0.0, 1.0, 0.5))
    assert env.positions[:2] == ((300.0, 400.0), (160.0, 160.0))  # robot_1 undone, still too long: the master too
    assert env.positions[2] == pytest.approx((120.0, 424.0))
    assert [infos[a]["violation"] for a in env.possible_agents] == ["bar_too_long", "bar_too_long", None]
    mid = 0.5 * (200.0 + 282.8427)
    assert rewards["robot_0"] == pytest.approx(-0.11) and rewards["robot_1"] == 0.0
    assert rewards["robot_2"] == pytest.approx(1.0 - abs(math.hypot(40.0, 24.0 + 240.0) - mid) / (282.8427 - mid))
    # robot_2's move alone shortens link 2 below 200: only robot_2 gives way
    env.reset(seed=0, options={"starts": [(300.0, 400.0), (250.0, 160.0), (220.0, 360.0)]})
    _, rewards, _, _, infos = env.step(_acts(0.0, 0.0, -0.5))
    assert env.positions[2] == (220.0, 360.0) and env.positions[1] == pytest.approx((274.0, 160.0))
    assert [infos[a]["violation"] for a in env.possible_agents] == [None, None, "bar_too_short"]
    assert rewards["robot_1"] > 0.0 and rewards["robot_2"] == 0.0


def test_a_robot_that_cannot_give_way_has_its_leader_give_way():
    env = BarCarryEnv(n_robots=3)
    # robot_2 at the field's edge stays (out of field); robot_1 north shortens link 2 below 200: robot_1 is
    # undone, for link 2, and answers for it although its own link is fine
    env.reset(seed=0, options={"starts": [(240.0, 400.0), (200.0, 160.0), (0.0, 140.0)]})
    _, rewards, _, _, infos = env.step(_acts(0.0, 0.9, 1.0))
    assert env.positions[1:] == ((200.0, 160.0), (0.0, 140.0)) and env.positions[0] == pytest.approx((260.0, 400.0))
    assert [infos[a]["violation"] for a in env.possible_agents] == [None, "bar_too_short", "out_of_field+bar_too_short"]
    assert rewards["robot_1"] == rewards["robot_2"] == 0.0


@pytest.mark.parametrize("n", [4, 6])
def test_random_walk_keeps_every_link_valid(n):
    env = BarCarryEnv(n_robots=n, heading_noise=0.5, start_noise=10.0, max_cycles=10_000)
    env.reset(seed=n)
    layout, seen = env.layout, set()
    for row in np.random.default_rng(n).uniform(-1, 1, size=(800, n)):
        _, rewards, _, _, infos = env.step(_acts(*row))
        points = env.positions
        assert all(env.bar_min <= length <= env.bar_max for length in env.link_lengths)
        assert all(layout.field.contains(p) for p in points)
        for a, b in zip(points[:-1], points[1:]):
            assert not any(segment_intersects_rect(a, b, o) for o in layout.obstacles)
        for k, agent in enumerate(env.possible_agents[1:], start=1):
            assert 0.0 <= rewards[agent] <= 1.0
            assert infos[agent]["bar_length"] == env.link_lengths[k - 1]
        seen.update(infos[a]["violation"] for a in env.possible_agents)
    assert len(seen) >= 4  # the walk met walls, edges and links at their limits


def test_the_drawn_gate_for_a_team():
    env = BarCarryEnv(n_robots=4, gate_y=(180.0, 320.0), gate_width=(90.0, 120.0))
    observations, infos = env.reset(seed=1)
    assert [o.shape for o in observations.values()] == [(3,), (6,), (6,), (6,)]
    centre, width = infos["robot_3"]["gate"]
    assert 180.0 <= centre <= 320.0 and 90.0 <= width <= 120.0 and env.gate.y1 - env.gate.y0 == pytest.approx(width)
    # in the gate's frame each robot sees the gate's height from its own
    for k, agent in enumerate(env.possible_agents):
        y = env.positions[k][1]
        assert observations[agent][1] == np.float32(max(-1.0, min(1.0, (centre - y) * 2 / 500)))


def test_render_draws_every_robot_and_every_link():
    from rvq.envs.bar_drawing import robot_colours

    env = BarCarryEnv(n_robots=6, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        env.step(_acts(*([0.5] * 6)))
    frame = env.render()
    for k in range(6):
        colour, trail = robot_colours(k)
        assert np.all(frame == colour, axis=-1).sum() > 100, k  # a disc of radius 9 at 0.8 px a unit
        assert np.all(frame == trail, axis=-1).any(), k
    assert len({robot_colours(k)[0] for k in range(6)}) == 6
    # each link is drawn: the link colour at the midpoint of every link
    scale = 720 / 900
    for a, b in zip(env.positions[:-1], env.positions[1:]):
        x, y = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
        assert tuple(frame[round((500 - y) * scale), round(x * scale)]) == (30, 30, 30)


def test_a_straight_chain_threads_the_gate_and_ends_only_with_every_robot_past(tmp_path):
    """On a long field, a chain held along x passes the paper's 100-wide gate: the gate fits any N."""
    layout = tmp_path / "long.toml"
    layout.write_text("field = [0, 0, 2000, 500]\nobstacles = [[1220, 0, 1280, 200], [1220, 300, 1280, 500]]\n"
                      "gate = [1220, 200, 1280, 300]\ngoal = [1860, 170, 2000, 330]\n"
                      "master_start = [1000, 400]\nslave_start = [1000, 160]\n", encoding="utf-8")
    env = BarCarryEnv(n_robots=4, layout=str(layout), max_cycles=200)
    env.reset(seed=0, options={"starts": [(1200.0 - 205.0 * k, 250.0 + (k % 2)) for k in range(4)]})
    zig = math.acos(20 / 24) / math.pi  # a follower zigzagging at this heading keeps the master's pace in x
    for t in range(60):
        _, _, terminations, _, infos = env.step(_acts(0.0, *[zig if (t + k) % 2 else -zig for k in range(1, 4)]))
        assert all(infos[a]["violation"] is None for a in env.possible_agents), t
        if terminations["robot_0"]:
            break
        assert not all(infos[a]["past_wall"] for a in env.possible_agents) or infos["robot_0"]["position"][0] < 1860
    assert terminations["robot_0"] and all(x > 1280 for x, _ in env.positions)
    assert env.positions[0][0] >= 1860


def test_bad_team_arguments_are_config_errors():
    for bad in (1, 0, 2.5, True, "3"):
        with pytest.raises(ConfigError, match="n_robots must be an integer"):
            BarCarryEnv(n_robots=bad)
    assert BarCarryEnv(n_robots=8).starts[0] == (400.0, 400.0)  # the most that start before the gate
    with pytest.raises(ConfigError, match="inside obstacle"):
        BarCarryEnv(n_robots=9)
    with pytest.raises(ConfigError, match="chain_stagger"):
        BarCarryEnv(n_robots=3, chain_stagger=-1.0)
    with pytest.raises(ConfigError, match="link 1 at the start"):
        BarCarryEnv(n_robots=3, chain_stagger=149.8)  # sqrt(149.8^2 + 240^2) > 282.8427
    env = BarCarryEnv(n_robots=3)
    with pytest.raises(ConfigError, match="3 pairs of numbers"):
        env.reset(options={"starts": [1, 2, 3]})
    with pytest.raises(ConfigError, match="link 2 at the start"):
        env.reset(options={"starts": [(300.0, 400.0), (160.0, 160.0), (150.0, 170.0)]})
    env.reset(seed=0)
    with pytest.raises(ActionError, match="no action given for robot_2"):
        env.step(_acts(0.0, 0.0))
    with pytest.raises(ActionError, match="unknown agent 'robot_3'"):
        env.step(_acts(0.0, 0.0, 0.0, 0.0))
    joint = BarCarryJointEnv(n_robots=3)
    joint.reset(seed=0)
    with pytest.raises(ActionError, match=r"shape \(3,\)"):
        joint.step(np.zeros(2))


def _to_go(x: float, y: float) -> float:
    """A robot's distance to the goal's centre through the gate's centre (the bar_gate layout)."""
    if x < 420.0:
        return math.dist((x, y), (400.0, 250.0)) + 100.0 + 300.0
    if x <= 480.0:
        return 3.0 * abs(y - 250.0) + (500.0 - x) + 300.0
    return math.dist((x, y), (800.0, 250.0))


@pytest.mark.parametrize("n, within", [(2, 60), (3, 60), (4, 70), (6, 90)])
def test_every_team_can_pass_the_paper_gate_from_its_start(n, within):
    """The layout's gate is sized for any chain: a one-step lookahead over sampled joint actions, scored by
    the robots' distance to go and their violations, takes the team from its start to the goal."""
    env = BarCarryEnv(n_robots=n)
    env.reset(seed=0)
    world, rng = env.world().plain(), np.random.default_rng(0)
    prev, headings = np.zeros((n, 2)), np.zeros(n)
    flags, faults, rewards = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n)
    for step in range(1, within + 1):
        best, best_score = None, math.inf
        for fractions in rng.uniform(-1.0, 1.0, size=(200, n)):
            pos = np.array(env.positions)
            ends, _ = chain_step(world, rng, pos, prev, 0, fractions, headings, flags, faults, rewards)
            score = -math.inf if ends else (sum(_to_go(*p) * (1.0 if k == 0 else 0.6) for k, p in enumerate(pos))
                                            + 30.0 * np.count_nonzero(flags))
            if score < best_score:
                best, best_score = fractions, score
        _, _, terminations, _, infos = env.step(_acts(*best))
        if terminations["robot_0"]:
            break
    assert terminations["robot_0"], env.positions
    assert all(info["past_wall"] for info in infos.values())
