"""What a command agent does with input it must refuse: one-line errors, and nothing learnt or drawn.

Every case runs on both engines: the compiled steps read their arrays as declared, so a
misshaped batch that got through would be learnt on the wrong streams; a batch refused
for one stream must leave the agent as if it had not come.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import rvq  # noqa: F401  (registers the environments)
from rvq import compiled
from rvq.agents import RVQConfig, make_agent
from rvq.errors import ConfigError, NumericError

ENGINES = ["reference", pytest.param("fast", marks=pytest.mark.skipif(not compiled.available(), reason="needs numba"))]
N = 4
OBS = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
ACT = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
CFG = RVQConfig(grid=(3, 3, 3), commands=4, command_layout="grid")


def agent_for(engine: str, seed: int = 0):
    return make_agent("rvq", OBS, ACT, CFG, seed=seed, engine=engine)


def batch(seed: int = 1):
    draw = np.random.default_rng(seed)
    obs = draw.uniform(-1, 1, (N, 3)).astype(np.float32)
    return obs, np.clip(obs + draw.normal(0, 0.1, obs.shape), -1, 1).astype(np.float32), draw.normal(0, 1, N)


def same_tables(a, b) -> bool:
    return all(np.array_equal(x, b.arrays()[k]) for k, x in a.arrays().items())


NO = np.zeros(N, dtype=bool)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_misshaped_batch_is_refused_not_reshaped(engine):
    """A transposed action, a (2, 2) batch of rewards or string flags for four streams: refused, nothing learnt."""
    obs, nxt, rewards = batch()
    clean, hostile = agent_for(engine), agent_for(engine)
    for agent in (clean, hostile):
        actions = agent.act(obs)
    for bad in ({"action": np.ascontiguousarray(actions.T)}, {"reward": rewards.reshape(2, 2)},
                {"terminated": np.array(["False"] * N)}, {"truncated": NO[:2]}, {"learn": np.zeros(N)},
                {"reward": rewards.astype(complex)}):
        args = {"action": actions, "reward": rewards, "terminated": NO, "truncated": NO, **bad}
        with pytest.raises(ConfigError, match="batched update of 4 streams needs") as err:
            hostile.update(obs, args["action"], args["reward"], nxt, args["terminated"], args["truncated"],
                           learn=args.get("learn"))
        assert "\n" not in str(err.value)
    for agent in (clean, hostile):
        agent.update(obs, actions, rewards, nxt, NO, NO)
    assert same_tables(clean, hostile)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_batch_refused_for_one_stream_learns_nothing_and_draws_nothing(engine):
    """A non-finite observation in stream 2 is refused before stream 0 acts or learns; retried clean,
    the run is the one that never saw it (the old steps had streams 0-1 act and learn first)."""
    obs, nxt, rewards = batch()
    clean, hostile = agent_for(engine), agent_for(engine)
    bad_obs, bad_next = obs.copy(), nxt.copy()
    bad_obs[2, 1] = np.nan
    bad_next[2, 0] = np.inf
    with pytest.raises(ConfigError, match="stream 2 of the batch: observation must be finite"):
        hostile.act(bad_obs)
    np.testing.assert_array_equal(clean.act(obs), actions := hostile.act(obs))
    bad_actions = actions.copy()
    bad_actions[2] = np.nan
    for wrong, what in ((dict(next_obs=bad_next), "next observation"), (dict(action=bad_actions), "action")):
        args = {"next_obs": nxt, "action": actions, **wrong}
        with pytest.raises(ConfigError, match=f"stream 2 of the batch: {what} must be finite"):
            hostile.update(obs, args["action"], rewards, args["next_obs"], NO, NO)
    assert same_tables(clean, hostile)
    for agent in (clean, hostile):
        agent.update(obs, actions, rewards, nxt, NO, NO)
        agent.act(nxt)
    assert same_tables(clean, hostile)


@pytest.mark.parametrize("engine", ENGINES)
def test_reset_takes_exactly_one_boolean_per_live_stream(engine):
    agent = agent_for(engine)
    obs, _, _ = batch()
    agent.act(obs)
    for which in ([0, 3], np.array([True]), np.ones(8, bool), [], "abcd", object(), np.zeros((2, 2), bool)):
        with pytest.raises(ConfigError, match=r"one boolean per stream \(for batches of 4\)"):
            agent.reset(which)
    agent.reset(np.array([True, False, False, True]))
    assert set(agent._streams) == {N}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("batched", [False, True])
@pytest.mark.filterwarnings("ignore:overflow encountered")
def test_after_an_overflow_the_agent_refuses_every_step(engine, batched):
    """A reward that overflows a table is a NumericError, and so is every later step: the tables are
    not finite any more, and a later error must not blame an innocent transition."""
    agent = agent_for(engine)
    obs, nxt, _ = batch()
    if not batched:
        obs, nxt = obs[0], nxt[0]
    huge = np.full(N, 1e308) if batched else 1e308
    flags = NO if batched else False
    with pytest.raises(NumericError, match="no longer finite after this update"):
        for _ in range(3):
            agent.update(obs, agent.act(obs), huge, nxt, flags, flags)
    for step in (lambda: agent.act(obs), lambda: agent.greedy(obs),
                 lambda: agent.update(obs, np.zeros((N, 2) if batched else 2, np.float32), huge * 0, nxt, flags,
                                      flags)):
        with pytest.raises(NumericError, match=r"an earlier update overflowed \(.*\): the agent's tables are no"):
            step()


@pytest.mark.parametrize("engine", ENGINES)
def test_the_fields_that_shaped_an_agent_cannot_change_in_its_config(engine):
    agent = agent_for(engine)
    for change in ({"commands": 16}, {"grid": (3, 3, 4)}, {"q_init": 1.0}):
        with pytest.raises(ConfigError, match=f"{next(iter(change))} shaped the agent"):
            agent.config = dataclasses.replace(agent.config, **change)
    agent.config = dataclasses.replace(agent.config, greedy_unstick=False)  # a step's parameter: taken
    assert agent.config.greedy_unstick is False and agent.config.commands == 4
    # the same settings in another type are no change, and an agent builds from numpy bounds
    agent.config = dataclasses.replace(agent.config, grid=[3, 3, 3])
    bounded = dataclasses.replace(CFG, obs_low=OBS.low, obs_high=OBS.high)
    agent = make_agent("rvq", OBS, ACT, bounded, seed=0, engine=engine)
    agent.config = dataclasses.replace(bounded, obs_low=tuple(OBS.low.tolist()), sigma_min=0.01)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_single_transition_refuses_batch_arguments_and_non_bool_flags(engine):
    agent = agent_for(engine)
    obs, nxt, _ = batch()
    action = agent.act(obs[0])
    for kwargs, match in ((dict(learn=np.array([False])), "learn picks the streams"),
                          (dict(truncated="garbage"), "truncated must be a bool"),
                          (dict(terminated=np.array([True, False])), "terminated must be a bool"),
                          (dict(reward="1.5"), "numeric reward")):
        args = {"reward": 0.5, "terminated": False, "truncated": False, **kwargs}
        learn = args.pop("learn", None)
        with pytest.raises(ConfigError, match=match):
            agent.update(obs[0], action, args["reward"], nxt[0], args["terminated"], args["truncated"], learn=learn)
    agent.update(obs[0], action, 0.5, nxt[0], np.bool_(False), 0)  # numpy's bools and 0 / 1 are flags
    agent.update(obs[0], agent.act(obs[0]), 0.5, nxt[0], np.array(False), np.array([0]))  # and arrays of one


@pytest.mark.parametrize("engine", ENGINES)
def test_a_wrong_observation_is_named_by_its_shape_not_its_numbers(engine):
    agent = agent_for(engine)
    for call in (agent.act, agent.greedy, lambda o: agent.predict(o)):
        with pytest.raises(ConfigError) as err:
            call(np.zeros((256, 5)))
        assert "shape (256, 5)" in str(err.value) and len(str(err.value)) < 200 and "\n" not in str(err.value)
    for hidden in (np.array([0.5 + 1j, 0.0, 0.0]), np.ma.masked_array([0.1, 0.2, 0.3], mask=[1, 0, 0])):
        with pytest.raises(ConfigError, match="observation must be 3 finite numbers"):
            agent.act(hidden)


def test_learn_on_a_vector_env_says_how_to_step_one():
    envs = gym.make_vec("rvq/Navigation-v0", num_envs=2, vectorization_mode="vector_entry_point")
    agent = make_agent("rvq", envs.single_observation_space, envs.single_action_space, seed=0)
    with pytest.raises(ConfigError, match="learn runs one environment, got a vector environment of 2"):
        agent.learn(envs, 10)
    assert not agent.q.any()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_batch_of_another_size_between_act_and_update_leaves_the_streams_alone(engine):
    """An evaluation on 2 observations between a 4-stream act and its update: the 4 streams keep their
    pending steps, so what they learn is what they learn without it (another size once replaced them)."""
    obs, nxt, rewards = batch()
    plain, interleaved = agent_for(engine), agent_for(engine)
    for agent in (plain, interleaved):
        for t in range(6):
            actions = agent.act(obs)
            if agent is interleaved:
                agent.greedy(nxt[:2])
                agent.reset(np.array([True, False]))
            agent.update(obs, actions, rewards, nxt, NO, NO)
            obs, nxt = nxt, np.clip(nxt[::-1] * 0.9 + 0.05 * t, -1, 1).astype(np.float32)
        obs, nxt, rewards = batch()
    assert same_tables(plain, interleaved)
    assert set(interleaved._streams) == {2, N}


@pytest.mark.parametrize("engine", ENGINES)
def test_the_one_other_shape_of_a_one_number_action_or_a_reward_is_taken(engine):
    """(N,) actions for a one-number action box and (N, 1) rewards mean what (N, 1) and (N,) do."""
    one = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
    agents = [make_agent("rvq", OBS, one, RVQConfig(grid=(3, 3, 3)), seed=2, engine=engine) for _ in range(2)]
    obs, nxt, rewards = batch()
    for agent, flat in zip(agents, (False, True)):
        actions = agent.act(obs)
        agent.update(obs, actions[:, 0].copy() if flat else actions, rewards[:, None] if flat else rewards, nxt,
                     NO, NO)
    assert same_tables(*agents)
    agents[0].reset(np.array([1, 0, 0, 1]))  # a 0 / 1 mask is a mask


@pytest.mark.parametrize("engine", ENGINES)
def test_an_evaluation_of_shrinking_batches_keeps_few_streams_and_the_training_ones(engine):
    """Greedy batches of 40 down to 1 between a training act and its update: at most KEPT_BATCH_SIZES
    sizes keep streams, the training size (one an update learnt from) among them, and its streams
    learn what they would have learnt without the evaluation."""
    from rvq.agents.batched import KEPT_BATCH_SIZES

    agent, plain = agent_for(engine), agent_for(engine)
    obs, nxt, rewards = batch()
    evaluation = np.random.default_rng(5).uniform(-1, 1, (40, 3))
    for t in range(2):
        for a in (agent, plain):
            actions = a.act(obs)
            if t == 1 and a is agent:
                for n in [n for n in range(40, 0, -1) if n != N]:  # a batch of N is the training streams' own
                    agent.greedy(evaluation[:n])
            a.update(obs, actions, rewards, nxt, NO, NO)
        obs, nxt = nxt, obs
    assert N in agent._streams and len(agent._streams) <= KEPT_BATCH_SIZES
    assert same_tables(agent, plain)


@pytest.mark.parametrize("engine", ENGINES)
def test_predict_refuses_a_bad_batch_before_any_row_acts(engine):
    agent = agent_for(engine)
    bad = np.zeros((3, 3))
    bad[2, 1] = np.nan
    state = agent.rng.bit_generator.state
    with pytest.raises(ConfigError, match="row 2 of the batch: observation must be finite"):
        agent.predict(bad)
    assert agent.rng.bit_generator.state == state


@pytest.mark.parametrize("engine", ENGINES)
def test_an_agent_pickled_with_one_set_of_streams_loads_with_them_kept_by_size(engine):
    """Before batch sizes kept streams of their own, an agent held one Streams (or None)."""
    agent, twin = agent_for(engine), agent_for(engine)
    obs, nxt, rewards = batch()
    for a in (agent, twin):
        actions = a.act(obs)
    state = agent.__getstate__()
    state["_streams"] = state["_streams"][N]
    del state["_batches"], state["_learning_sizes"]
    old = object.__new__(type(agent))
    old.__setstate__(state)
    assert set(old._streams) == {N} and old._learning_sizes == {N}
    for a in (old, twin):
        a.update(obs, actions, rewards, nxt, NO, NO)
    assert same_tables(old, twin)
