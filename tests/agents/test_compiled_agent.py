"""The agent a user calls runs the same rules compiled and interpreted, to the last bit.

Each case drives two agents of one config and seed, one with ``engine="fast"`` and one
with ``engine="reference"``, through the same environment steps, and compares every
action and every table; batches run over the native vector environment with autoresets.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq.agents import AGENT_KINDS, QConfig, RVQConfig, SRVQConfig, make_agent
from rvq.agents.steps import CONSTRUCTION_FIELDS, step_params
from rvq.errors import ConfigError, NumericError
from rvq.units.learner import STRUCTURE, AgentParams
from tests.agents.loops import drive
from tests.same_bits import assert_jit_on, assert_same_bits

pytest.importorskip("numba", reason="the compiled agent needs numba (pip install -e '.[fast]')")

CELL = dict(q_features="cell")
CASES = {
    "q": ("q", QConfig(commands=4)),
    "q-cell-boltzmann-behaviour": ("q", QConfig(commands=8, exploration="boltzmann", target="behaviour", **CELL)),
    "q-tilings3-moved-unstick": ("q", QConfig(commands=4, tilings=3, q_update="moved", greedy_unstick=True)),
    "srv": ("srv", SRVQConfig(commands=4)),
    "srv-ml-cell": ("srv", SRVQConfig(commands=4, critic="ml", **CELL)),
    "srv-paper-tilings2": ("srv", SRVQConfig(commands=8, reinforcement="paper", tilings=2)),
    "rvq": ("rvq", RVQConfig(commands=8)),
    "rvq-paper-cell": ("rvq", RVQConfig(commands=4, reinforcement="paper", r_max_refresh=0.0, **CELL)),
    "rvq-td-decay-sigma-min": ("rvq", RVQConfig(commands=8, reinforcement="td", r_max_decay=0.1, sigma_min=0.05)),
    "rvq-cell-tilings3-epsilon-behaviour": ("rvq", RVQConfig(commands=8, tilings=3, target="behaviour", **CELL)),
    "rvq-normalised-tilings3": ("rvq", RVQConfig(commands=4, tilings=3, q_step="normalised")),
    "q-traces": ("q", QConfig(commands=4, trace_lambda=0.8)),
    "rvq-traces-normalised-tilings2": ("rvq", RVQConfig(commands=4, tilings=2, q_step="normalised", trace_lambda=0.9,
                                                        trace_cutoff=0.05)),
    "q-fcmac-asymmetric": ("q", QConfig(commands=4, tilings=4, offsets="asymmetric")),
    "q-tiles8": ("q", QConfig(commands=4, features="tiles", tilings=8)),
    "srv-tiles4-single-ml": ("srv", SRVQConfig(commands=4, features="tiles", tilings=4, tile_groups="single",
                                               critic="ml")),
    "rvq-tiles8-normalised": ("rvq", RVQConfig(commands=8, features="tiles", tilings=8, q_step="normalised")),
    "rvq-tiles-cell": ("rvq", RVQConfig(commands=4, features="tiles", tilings=4, **CELL)),
    "rvq-centre-gate": ("rvq", RVQConfig(commands=4, centre_rate=0.3, mean_offset_rate=0.3, centre_step=0.2)),
    "q-tiles8-traces": ("q", QConfig(commands=4, features="tiles", tilings=8, q_step="normalised", trace_lambda=0.8)),
}


def agent_on(engine, kind, obs_space, act_space, cfg, seed):
    """``make_agent`` on one engine; on ``fast`` with numba's JIT asserted on, so its steps are compiled."""
    if engine == "fast":
        assert_jit_on()
    agent = make_agent(kind, obs_space, act_space, cfg, seed=seed, engine=engine)
    assert agent.engine == engine
    return agent


def pair(kind, cfg, obs_space, act_space, seed=0):
    return [agent_on(e, kind, obs_space, act_space, cfg, seed) for e in ("fast", "reference")]


def assert_same_tables(a, b):
    b_arrays = b.arrays()
    assert a.arrays().keys() == b_arrays.keys()
    for name, array in a.arrays().items():
        assert_same_bits(array, b_arrays[name], name)


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_and_interpreted_agents_agree_on_navigation(case):
    kind, cfg = CASES[case]
    env = gym.make("rvq/Navigation-v0", heading_noise=0.05)
    traces = []
    agents = pair(kind, cfg, env.observation_space, env.action_space)
    for agent in agents:
        traces.append([])
        drive(agent, env, 600, seed=5, trace=traces[-1])
    assert_same_bits(np.array(traces[0]), np.array(traces[1]), "actions")
    assert_same_tables(*agents)
    assert np.any(agents[0].q != agents[0].config.q_init)  # the run learnt something


def test_every_form_of_observation_takes_the_same_step():
    """float32 (the env's), float64, a strided view and a list: the compiled step reads them all as the reference."""
    env = gym.make("rvq/Navigation-v0")
    forms = [lambda o: o, lambda o: o.astype(np.float64), lambda o: np.repeat(o.astype(np.float64), 2)[::2],
             lambda o: o.tolist()]
    traces = []
    agents = pair("rvq", RVQConfig(commands=8), env.observation_space, env.action_space)
    for agent in agents:
        traces.append([])
        obs, _ = env.reset(seed=3)
        for t in range(400):
            form = forms[t % len(forms)]
            action = agent.act(form(obs))
            next_obs, reward, terminated, truncated, _ = env.step(action)
            agent.update(form(obs), action if t % 3 else action.astype(np.float64), np.float64(reward),
                         form(next_obs), terminated, truncated)
            traces[-1].append(action.copy())
            obs = next_obs
            if terminated or truncated:
                obs, _ = env.reset()
                agent.reset()
    assert_same_bits(np.array(traces[0]), np.array(traces[1]), "actions")
    assert_same_tables(*agents)


def test_agents_agree_on_a_hashed_table_and_a_two_dimensional_action():
    env = gym.make("MountainCarContinuous-v0")
    box = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)  # the second action dimension is ignored below
    cfg = RVQConfig(grid=(40, 40, 40), tilings=2, commands=3, command_layout="grid", obs_low=(-1.2, -0.07, 0.0),
                    obs_high=(0.6, 0.07, 1.0))
    obs_space = gym.spaces.Box(np.array([-1.2, -0.07, 0.0], np.float32), np.array([0.6, 0.07, 1.0], np.float32))
    agents = pair("rvq", cfg, obs_space, box, seed=3)
    agents_fcmac = agents[0].fcmac
    assert not agents_fcmac.hashed or agents_fcmac.n_features <= 1 << 20
    traces = []
    for agent in agents:
        traces.append([])
        obs, _ = env.reset(seed=1)
        for t in range(300):
            x = np.append(obs, t / 300.0)
            action = agent.act(x)
            next_obs, reward, terminated, truncated, _ = env.step(action[:1])
            agent.update(x, action, reward, np.append(next_obs, (t + 1) / 300.0), terminated, truncated)
            traces[-1].append(action)
            obs = next_obs
    assert_same_bits(np.array(traces[0]), np.array(traces[1]), "actions")
    assert_same_tables(*agents)


@pytest.mark.parametrize("case", ["q-cell-boltzmann-behaviour", "srv", "rvq", "rvq-traces-normalised-tilings2"])
def test_batched_agents_agree_over_the_native_vector_env_through_autoresets(case):
    kind, cfg = CASES[case]
    n = 5
    results = []
    for engine in ("fast", "reference"):
        envs = gym.make_vec("rvq/Navigation-v0", num_envs=n, vectorization_mode="vector_entry_point",
                            heading_noise=0.1, max_episode_steps=60)
        agent = agent_on(engine, kind, envs.single_observation_space, envs.single_action_space, cfg, seed=2)
        obs, _ = envs.reset(seed=4)
        autoreset, actions, resets = np.zeros(n, dtype=bool), [], 0
        for t in range(250):
            action = agent.greedy(obs) if t % 9 == 4 else agent.act(obs)
            next_obs, reward, terminated, truncated, _ = envs.step(action)
            agent.update(obs, action, reward, next_obs, terminated, truncated, learn=~autoreset)
            autoreset = terminated | truncated
            resets += int(autoreset.sum())
            actions.append(action)
            obs = next_obs
            if t == 170:
                agent.reset()  # every stream, and the single-step memory
        assert resets > 0  # the run went through autoresets
        # a batch never builds (so never compiles) the single-observation steps
        assert agent._single is None
        results.append((np.array(actions), agent))
    assert_same_bits(results[0][0], results[1][0], "actions")
    assert_same_tables(results[0][1], results[1][1])


def test_a_batch_of_one_is_the_single_observation_agent():
    env = gym.make("rvq/Navigation-v0")
    single, batched = (make_agent("rvq", env.observation_space, env.action_space, RVQConfig(), seed=9)
                       for _ in range(2))
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        a = single.act(obs)
        b = batched.act(obs[None])
        np.testing.assert_array_equal(a, b[0])
        next_obs, reward, terminated, truncated, _ = env.step(a)
        single.update(obs, a, reward, next_obs, terminated, truncated)
        batched.update(obs[None], b, [reward], next_obs[None], [terminated], [truncated])
        obs = next_obs
    assert_same_tables(single, batched)


def test_batches_of_changing_sizes_between_single_steps_agree():
    """Each batch size gets streams of its own (the compiled steps bound to them anew) and single steps in
    between keep theirs: both engines give the same actions and tables."""
    env = gym.make("rvq/Navigation-v0")
    traces = []
    for engine in ("fast", "reference"):
        agent = agent_on(engine, "rvq", env.observation_space, env.action_space, RVQConfig(), seed=5)
        draw = np.random.default_rng(3)
        trace = []
        for n in (3, 1, 4, 3, 0, 2, 0, 3):
            obs = draw.uniform(-1, 1, (max(n, 1), 2)).astype(np.float32)
            nxt = np.clip(obs + draw.normal(0, 0.05, obs.shape), -1, 1).astype(np.float32)
            if n == 0:  # a single step
                action = agent.act(obs[0])
                agent.update(obs[0], action, 0.5, nxt[0], False, False)
            else:
                action = agent.act(obs)
                agent.update(obs, action, np.linspace(-1, 1, n), nxt, np.zeros(n, bool), np.zeros(n, bool))
            trace.append(action)
        assert agent._batch.streams.obs.shape[0] == 3
        traces.append((trace, agent))
    for a, b in zip(traces[0][0], traces[1][0]):
        assert_same_bits(a, b, "actions")
    assert_same_tables(traces[0][1], traces[1][1])


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_a_refused_batched_update_of_another_size_keeps_the_live_streams(engine):
    """A batched update whose parts do not agree on N is refused before a new size's streams could
    replace the live ones: the live batch's pending steps still learn as if it had not come."""
    env = gym.make("rvq/Navigation-v0")
    obs = np.random.default_rng(1).uniform(-1, 1, (3, 2)).astype(np.float32)
    no = np.zeros(3, dtype=bool)
    agents = [agent_on(engine, "rvq", env.observation_space, env.action_space, RVQConfig(), seed=4) for _ in range(2)]
    for refused in (False, True):
        agent = agents[refused]
        actions = agent.act(obs)
        if refused:
            with pytest.raises(ConfigError, match="batched update of 4 streams needs"):
                agent.update(np.zeros((4, 2), np.float32), np.zeros((5, 1), np.float32), np.zeros(4),
                             np.zeros((4, 2), np.float32), np.zeros(4, bool), np.zeros(4, bool))
        agent.update(obs, actions, np.ones(3), obs * 0.5, no, no)
    assert set(agents[1]._streams) == {3}
    assert_same_tables(*agents)


def test_every_config_field_reaches_the_rules_or_shapes_the_agent():
    # a new option cannot be forgotten on its way to AgentParams (and a silent default)
    step_fields = set(AgentParams._fields) - set(STRUCTURE)
    config_fields = set()
    for cls in AGENT_KINDS.values():
        config_fields |= {f.name for f in dataclasses.fields(cls.config_class)}
    assert config_fields - CONSTRUCTION_FIELDS == step_fields
    # (tests/agents/test_options.py: each word of a Literal field reaches its rule as its declared number)
    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(reinforcement="td", target="behaviour"))
    p = step_params(agent)
    assert p.kind == 2 and p.srrv_alpha == agent.config.srrv_alpha


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_bad_input_and_overflow_are_one_line_errors(engine):
    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(), seed=0, engine=engine)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ConfigError, match="observation must be 2 finite numbers"):
        agent.act(np.array([np.inf, 0.0]))
    with pytest.raises(ConfigError, match="observation must be 2 finite numbers"):
        agent.act([1.0, 2.0, 3.0])
    action = agent.act(obs)
    for reward in (None, "x", float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="reward"):
            agent.update(obs, action, reward, obs, False, False)
    with pytest.raises(ConfigError, match="action must be finite"):
        agent.update(obs, np.array([np.nan], np.float32), 0.0, obs, False, False)
    with pytest.raises(NumericError, match="(Q|SRRV) table is no longer finite"):
        for _ in range(50):  # Q grows towards the largest float, then past it
            agent.update(obs, action, 1e308, obs, False, False)


def test_a_copied_or_pickled_agent_learns_on_its_own_tables():
    import copy
    import pickle

    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(), seed=0)
    obs, _ = env.reset(seed=0)
    agent.act(obs)  # builds the compiled structure, which is not picklable
    twins = [pickle.loads(pickle.dumps(agent)), copy.deepcopy(agent)]
    actions = [twin.act(obs) for twin in twins]
    np.testing.assert_array_equal(actions[0], actions[1])
    twins[0].update(obs, actions[0], 1.0, obs, False, False)
    # the update wrote the copy's own public table, and nothing of the original's
    assert twins[0].q is not agent.q and not np.array_equal(twins[0].q, agent.q)


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_a_batch_s_bad_input_is_the_same_one_line_error_in_any_dtype(engine):
    env = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", env.observation_space, env.action_space, RVQConfig(), seed=0, engine=engine)
    obs, _ = env.reset(seed=0)
    no = np.zeros(3, dtype=bool)
    for dtype in (np.float32, np.float64):  # float32 goes to the steps as it is, float64 too
        batch = np.repeat(obs[None], 3, axis=0).astype(dtype)
        bad = batch.copy()
        bad[1, 0] = np.nan
        with pytest.raises(ConfigError, match=r"stream 1 of the batch: observation must be finite numbers, got \[nan"):
            agent.act(bad)
        actions = agent.act(batch)
        rewards = np.array([0.0, np.inf, 0.0])
        with pytest.raises(ConfigError, match=r"stream 1 of the batch: reward must be finite, got inf \(nothing"):
            agent.update(batch, actions, rewards, batch, no, no)
        # a stream that does not learn may carry any reward (an autoreset step's)
        agent.update(batch, actions, rewards, batch, no, no, learn=np.array([True, False, True]))
        with pytest.raises(ConfigError, match="stream 1 of the batch: next observation must be finite"):
            agent.update(batch, actions, np.zeros(3), bad, no, no)
        with pytest.raises(ConfigError, match="stream 1 of the batch: observation must be finite"):
            agent.update(bad, actions, np.zeros(3), batch, no, no)
