"""The environments' rules compiled (rvq.compiled.rules) against the environments that call them, over random states.

Each environment is put in a random state through its public reset options, stepped, and
the compiled rule, given the same state and a copy of its Generator, must give the same
bits and draw as many numbers.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.compiled import kernels  # noqa: E402
from rvq.envs import bar_rules, navigation  # noqa: E402
from rvq.envs.bar_carry import MASTER, SLAVE, BarCarryEnv  # noqa: E402
from rvq.envs.navigation import NavigationEnv  # noqa: E402
from rvq.errors import ConfigError  # noqa: E402
from rvq.units import numerics  # noqa: E402
from numba import njit  # noqa: E402, I001
from tests.same_bits import assert_jit_on, assert_jitted, assert_same_bits  # noqa: E402

assert_jit_on()  # the compiled side must be numba's code: fail, not compare Python with itself
K = kernels()
from rvq.compiled.rules import compiled  # noqa: E402  (after kernels(): it needs numba)

generator_at = compiled(numerics.generator_at)
step_robot, observe = compiled(navigation.step_robot), compiled(navigation.observe)
bar_step, team_start = compiled(bar_rules.bar_step), compiled(bar_rules.team_start)
observe_master, observe_slave = compiled(bar_rules.observe_master), compiled(bar_rules.observe_slave)


@pytest.mark.parametrize("kwargs", [
    {"layout": "cluttered", "heading_noise": 0.3, "distance_noise": 0.4},
    {"layout": "cluttered", "observation": "polar", "bump_terminates": True, "step_length": 35.0},
])
def test_navigation_step_from_random_states(kwargs):
    assert_jitted(step_robot, observe)
    env = NavigationEnv(**kwargs)
    env.reset(seed=1)
    world, obs = env.world(), np.zeros(2, dtype=np.float32)
    rng = np.random.default_rng(7)
    moved = 0
    for _ in range(2000):
        start = (float(rng.uniform(0.0, 900.0)), float(rng.uniform(0.0, 500.0)))
        try:
            env.reset(options={"start": start})
        except ConfigError:  # inside an obstacle or the goal: the reset refuses the start
            continue
        action = rng.uniform(-1.3, 1.3, size=1).astype(np.float32)
        draws = copy.deepcopy(env.np_random)
        ref_obs, reward, terminated, _, info = env.step(action)
        x, y, got_reward, got_terminated, bumped, distance = step_robot(world, draws, *start, action[0])
        observe(world, x, y, obs)
        assert_same_bits((x, y, bumped), (*info["position"], info["bumped"]), "position")
        assert_same_bits((got_reward, got_terminated, distance), (reward, terminated, info["distance_travelled"]))
        assert_same_bits(obs, ref_obs, "observation")
        assert draws.random() == env.np_random.random()
        moved += not bumped
    assert moved > 100


@pytest.mark.parametrize("kwargs", [
    {"heading_noise": 0.3},
    {"slave_observation": "relative", "bar_scale": 1.5, "max_cycles": 3},
])
def test_bar_step_and_observations_from_random_states(kwargs):
    assert_jitted(bar_step, observe_master, observe_slave)
    env = BarCarryEnv(**kwargs)
    env.reset(seed=2)
    world = env.world()
    master_obs, slave_obs = np.zeros(2, dtype=np.float32), np.zeros(env.observation_space(SLAVE).shape, np.float32)
    rng = np.random.default_rng(8)
    flags_seen = 0
    for _ in range(3000):
        mx, my = float(rng.uniform(0.0, 900.0)), float(rng.uniform(0.0, 500.0))
        angle, length = rng.uniform(-np.pi, np.pi), rng.uniform(0.9, 1.1) * 0.5 * (env.bar_min + env.bar_max)
        sx, sy = float(mx + length * np.cos(angle)), float(my + length * np.sin(angle))
        try:
            env.reset(options={"master_start": (mx, my), "slave_start": (sx, sy)})
        except ConfigError:  # a start the team may not take: the reset refuses it
            continue
        steps = int(rng.integers(0, 3))
        env.num_steps = steps
        actions = rng.uniform(-1.5, 1.5, size=(2, 1)).astype(np.float32)
        draws = copy.deepcopy(env.np_random)
        obs, rewards, terminations, truncations, infos = env.step({MASTER: actions[0], SLAVE: actions[1]})
        nmx, nmy, nsx, nsy, flags, m_reward, s_reward, terminated, truncated = bar_step(
            world, draws, mx, my, sx, sy, steps, actions[0][0], actions[1][0])
        observe_master(world, nmx, nmy, master_obs)
        observe_slave(world, nmx, nmy, nsx, nsy, slave_obs)
        assert_same_bits(((nmx, nmy), (nsx, nsy)), (infos[MASTER]["position"], infos[SLAVE]["position"]))
        assert_same_bits((m_reward, s_reward), (rewards[MASTER], rewards[SLAVE]), "rewards")
        assert (terminated, truncated) == (terminations[MASTER], truncations[MASTER])
        assert_same_bits(master_obs, obs[MASTER], "master observation")
        assert_same_bits(slave_obs, obs[SLAVE], "slave observation")
        assert draws.random() == env.np_random.random()
        flags_seen |= flags
    assert flags_seen & 0b11111  # some violations came up


def test_team_start_draws_as_the_reset():
    assert_jitted(team_start)
    env = BarCarryEnv(start_noise=60.0)  # large enough that some draws are refused
    env.reset(seed=3)
    world = env.world()
    for _ in range(300):
        draws = copy.deepcopy(env.np_random)
        env.reset()
        (mx, my), (sx, sy) = env.positions
        assert_same_bits(team_start(world, draws, world.master_start_x, world.master_start_y, world.slave_start_x,
                                    world.slave_start_y), (mx, my, sx, sy))
        assert draws.random() == env.np_random.random()


@njit
def _draw_from_table(table, out):
    for i in range(out.shape[0]):
        rng = generator_at(table, i)
        out[i, 0] = rng.standard_normal()
        out[i, 1] = rng.uniform(-2.0, 3.0)
        out[i, 2] = rng.random()


def test_generator_table_steps_the_generators_themselves():
    assert_jitted(generator_at, _draw_from_table)
    generators = [np.random.default_rng(s) for s in range(5)]
    twins = [copy.deepcopy(g) for g in generators]
    out = np.zeros((5, 3))
    _draw_from_table(K.generator_table(generators), out)
    for g, twin, row in zip(generators, twins, out):
        assert_same_bits(row.tolist(), [twin.standard_normal(), twin.uniform(-2.0, 3.0), twin.random()])
        assert g.random() == twin.random()  # the table advanced the Generator itself
