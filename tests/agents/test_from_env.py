"""Agents built from an environment: the config ``rvq train gym:`` derives, and its schedule in ``learn``.

The environment is a user's own, defined in tests/agents/point_mass4.py: a 4-D observation and a
2-D action, registered under an id so that the CLI's config can make it.
"""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from rvq.agents import EnvSetup, gym_defaults, LearnSchedule, load_agent, make_agent
from rvq.agents.from_env import GYM_AGENT, GYM_RVQ
from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments import gym_task
from rvq.runs.seeding import run_seeds
from tests.agents.point_mass4 import ENV_ID, LIMIT, PointMass4

def cli_config(kind="rvq", **overrides):
    """What ``rvq train gym:ENV_ID --agent KIND [--set KIND.KEY=VALUE ...]`` resolves to."""
    cfg = from_mapping(gym_task.GymTaskConfig, {"env_id": ENV_ID, "agent": kind, **({kind: overrides} if overrides else {})})
    resolved, _ = gym_task.resolve(gym_task.keep_given(cfg, set(overrides)))
    return resolved


@pytest.mark.parametrize("kind", ["rvq", "srv", "q"])
def test_make_agent_on_an_env_has_the_config_rvq_train_gym_derives(kind):
    agent = make_agent(kind, gym.make(ENV_ID), seed=0, engine="reference")
    expected = getattr(cli_config(kind), kind)
    assert agent.config == expected
    # the equality compares derived values: the ones this task changes from the gym agent's own table
    plain = EnvSetup().kind_config(kind, 4)
    changed = {f.name for f in dataclasses.fields(plain) if getattr(plain, f.name) != getattr(agent.config, f.name)}
    assert {"gamma", "tilings", "commands", "command_layout"} <= changed
    assert agent.config.gamma == gym_defaults.gamma_for(LIMIT) and agent.config.grid == (6, 6, 6, 6) and agent.config.features == "tiles"
    assert agent.config.commands == gym_defaults.product_parts(2) and agent.config.q_step == "normalised"
    setup = gym_task.GymTaskConfig()
    assert agent.schedule == LearnSchedule(setup.alpha_end, setup.epsilon_end, LIMIT) != LearnSchedule()


def test_a_mapping_is_kept_and_not_derived_over_as_set_is_on_the_cli():
    agent = make_agent("rvq", gym.make(ENV_ID), {"gamma": 0.9, "commands": 5}, seed=0, engine="reference")
    expected = cli_config("rvq", gamma=0.9, commands=5).rvq
    assert agent.config == expected and agent.config.gamma == 0.9
    assert agent.config.command_layout == "grid" and agent.commands.n == 5  # commands given: layout kept as well


def test_the_warmup_seed_is_the_agents_seed():
    setup = EnvSetup(derive=("q_init", "reward_scale"))
    # a positive reward somewhere makes q_init depend on what the random rollout met
    env = gym.wrappers.TransformReward(gym.make(ENV_ID), lambda r: r + 0.5)
    a, b = (make_agent("rvq", env, seed=s, setup=setup, engine="reference").config for s in (1, 2))
    assert a.reward_scale != b.reward_scale
    assert make_agent("rvq", env, seed=1, setup=setup, engine="reference").config == a


def test_learn_runs_rvq_train_gyms_schedule_to_the_bit(tmp_path):
    budget = 400
    cfg = dataclasses.replace(cli_config(), seeds=1, steps=budget, eval_every_steps=budget, eval_episodes=1)
    gym_task.run(cfg, tmp_path / "run", engine="reference", progress=False)
    env_seed, agent_seed, _ = run_seeds(cfg.base_seed, 0, 3)
    env = gym.make(ENV_ID)
    agent = make_agent("rvq", env, cfg.rvq, seed=agent_seed, engine="reference")
    env.reset(seed=env_seed)  # as the run seeds its env once; learn's resets then continue its stream
    agent.learn(budget)
    trained = load_agent(next((tmp_path / "run" / "agents").glob("*.npz")), engine="reference")
    for name, table in trained.arrays().items():
        np.testing.assert_array_equal(agent.arrays()[name], table, err_msg=name)
    assert agent.config == cfg.rvq  # the annealing is undone when learn returns
    # without the annealing the tables part: the schedule is what made them equal
    plain = make_agent("rvq", env, cfg.rvq, seed=agent_seed, engine="reference", setup=EnvSetup(alpha_end=1.0, epsilon_end=1.0))
    env.reset(seed=env_seed)
    plain.learn(budget)
    assert not np.array_equal(plain.q, agent.q)


def test_grid_takes_one_number_for_every_dimension():
    env = PointMass4()
    agent = make_agent("q", env.observation_space, env.action_space, {"grid": 5, "command_layout": "product"}, seed=0,
                       engine="reference")
    assert agent.fcmac.cells.tolist() == [5, 5, 5, 5] and agent.config.grid == (5,)
    with pytest.raises(ConfigError, match=r"grid has 2 entries but the observation has 4 dimensions: set grid to one "
                                          r"number for every dimension \(grid = 9\) or to 4 numbers"):
        make_agent("rvq", env.observation_space, env.action_space, seed=0)


@pytest.mark.parametrize("call, says", [
    (lambda env: make_agent("rvq", env.observation_space), "pass env, or env.observation_space and env.action_space"),
    (lambda env: make_agent("rvq", env, setup=EnvSetup(warmup_episodes=-1)), "set warmup_episodes = 0"),
    (lambda env: make_agent("rvq", env, setup=EnvSetup(alpha_end=2.0)), "set alpha_end = 1"),
    (lambda env: make_agent("rvq", env, {"grid": 0}), "set grid = 9"),
    (lambda env: make_agent("rvq", env, env.action_space), "brings its own action space"),
])
def test_every_refusal_says_what_to_set(call, says):
    with pytest.raises(ConfigError, match=says):
        call(gym.make(ENV_ID))


def test_the_gym_agents_own_defaults_are_the_cli_tables():
    cfg = gym_task.GymTaskConfig()
    for kind in ("rvq", "srv", "q"):
        table = getattr(cfg, kind)
        assert {k: getattr(table, k) for k in GYM_AGENT} == GYM_AGENT
    assert {k: getattr(cfg.rvq, k) for k in GYM_RVQ} == GYM_RVQ
    assert make_agent("rvq", gym.make(ENV_ID), seed=0, engine="reference").config.mean_offset_rate == GYM_RVQ["mean_offset_rate"]


def test_a_mapping_overlays_the_setups_own_table():
    setup = EnvSetup(rvq=dataclasses.replace(EnvSetup().rvq, alpha=0.2))
    agent = make_agent("rvq", gym.make(ENV_ID), {"epsilon": 0.3}, setup=setup, seed=0, engine="reference")
    assert (agent.config.alpha, agent.config.epsilon) == (0.2, 0.3)
    with pytest.raises(ConfigError, match="unknown config key 'alpah'"):
        make_agent("rvq", gym.make(ENV_ID), {"alpah": 0.3}, seed=0)


@pytest.mark.parametrize("env_id", ["MountainCar-v0", "CartPole-v1"])
def test_make_agent_on_an_env_with_discrete_actions_is_a_one_line_error(env_id):
    with pytest.raises(ConfigError, match="action space must be a Box, got Discrete"):
        make_agent("rvq", gym.make(env_id))


class _BadRollout(gym.Env):
    """An env whose steps give an observation of the wrong shape, or a reward that is not a number."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, mode: str) -> None:
        self.mode = mode

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action):
        obs = np.zeros(3 if self.mode == "shape" else 2, np.float32)
        return obs, {"reward": "1.5", "flag": True}.get(self.mode, 0.0), False, False, {}


@pytest.mark.parametrize("mode, why", [("shape", r"observation from step\(\) that is not numbers of the observation "
                                                 r"space's shape \(2,\)"),
                                       ("reward", "reward that is not a number: '1.5'"),
                                       ("flag", "reward that is not a number: True")])
def test_an_env_that_steps_wrong_data_in_the_warmup_is_a_one_line_error(mode, why):
    with pytest.raises(ConfigError, match=why):
        make_agent("rvq", gym.wrappers.TimeLimit(_BadRollout(mode), 20), engine="reference")
