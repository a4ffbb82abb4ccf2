"""SB3's shape of ``learn``, ``load``, ``num_timesteps``, the repr, the callbacks and the logger."""

import csv

import gymnasium as gym
import numpy as np
import pytest

from rvq.agents import LearnSchedule, RVQAgent, load_agent, make_agent
from rvq.agents.callbacks import CheckpointCallback, EvalCallback, evaluate
from rvq.agents.logger import configure
from rvq.errors import CheckpointError, ConfigError, PathError
from tests.agents.point_mass4 import ENV_ID, LIMIT, PointMass4


def endless():
    """The point mass whose episodes end at the time limit alone, so that the schedules below are worked by hand."""
    return gym.make(ENV_ID, terminates=False)


def env_agent(seed=0):
    return make_agent("rvq", endless(), seed=seed, engine="reference")


def test_learn_takes_the_budget_first_and_the_env_from_construction():
    agent = env_agent()
    assert agent.learn(150) is agent and agent.num_timesteps == 150
    agent.learn(40)  # SB3's default: the count starts again
    assert agent.num_timesteps == 40
    twin = env_agent()
    twin.learn(total_timesteps=150)
    twin.learn(40, env=twin.env)
    for name, table in agent.arrays().items():
        np.testing.assert_array_equal(table, twin.arrays()[name], err_msg=name)


def test_reset_num_timesteps_false_counts_on_and_carries_on_the_episode():
    agent = env_agent()
    seen = []
    agent.learn(LIMIT // 2, callback=lambda s: seen.append(s["episode_steps"]))
    agent.learn(LIMIT // 2, callback=lambda s: seen.append(s["episode_steps"]), reset_num_timesteps=False)
    assert agent.num_timesteps == 2 * (LIMIT // 2)
    assert seen == list(range(1, 2 * (LIMIT // 2) + 1))  # one episode across both calls
    agent.learn(5, callback=lambda s: seen.append(s["episode_steps"]))
    assert seen[-5:] == [1, 2, 3, 4, 5] and agent.num_timesteps == 5


def test_the_older_form_counts_on_but_starts_a_new_episode_as_it_did():
    agent, twin = env_agent(), env_agent()
    seen = []
    agent.learn(agent.env, LIMIT // 2)
    agent.learn(agent.env, 10, callback=lambda s: seen.append(s["episode_steps"]))
    assert seen == list(range(1, 11)) and agent.num_timesteps == LIMIT // 2 + 10
    twin.learn(LIMIT // 2)
    twin.learn(10)  # the new form's default: a new episode, counted from 0
    np.testing.assert_array_equal(agent.q, twin.q)
    assert twin.num_timesteps == 10


def test_the_older_call_forms_still_work_and_count_on():
    env = PointMass4()
    agent = make_agent("q", env.observation_space, env.action_space, {"command_layout": "product", "grid": 3}, seed=0,
                       engine="reference")
    agent.learn(gym.wrappers.TimeLimit(PointMass4(), 20), 30)
    agent.learn(gym.wrappers.TimeLimit(PointMass4(), 20), total_timesteps=30)
    assert agent.num_timesteps == 60
    steps = []
    agent.learn(12, steps.append)  # SB3's positional callback, on the env the older calls left
    assert [s["timestep"] for s in steps] == list(range(1, 13)) and agent.num_timesteps == 12


@pytest.mark.parametrize("call, says", [
    (lambda a: make_agent("rvq", PointMass4().observation_space, PointMass4().action_space,
                          {"grid": 3, "command_layout": "product"}).learn(10), "learn needs an environment"),
    (lambda a: a.learn(10, env=gym.make("rvq/Navigation-v0")), r"observation space has shape \(2,\), the agent's \(4,\)"),
    (lambda a: a.learn(0), "total_timesteps must be a positive integer"),
    (lambda a: a.learn(10, log_interval=0), "log_interval must be a positive integer"),
    (lambda a: a.learn(10, callback=3), "callback must be callable"),
    (lambda a: a.learn(10, n_steps=3), "unexpected argument 'n_steps'"),
])
def test_learn_refuses_in_one_line_saying_what_to_pass(call, says):
    with pytest.raises(ConfigError, match=says) as err:
        call(env_agent())
    assert "\n" not in str(err.value)


def test_num_timesteps_and_the_schedule_are_saved_and_load_takes_the_env(tmp_path):
    agent = env_agent()
    agent.learn(70)
    agent.save(tmp_path / "a.npz")
    env = endless()
    again = RVQAgent.load(tmp_path / "a.npz", env=env, engine="reference")
    assert again.num_timesteps == 70 and again.schedule == agent.schedule != LearnSchedule()
    assert again.env is env and again.config == agent.config
    again.learn(10, reset_num_timesteps=False)
    assert again.num_timesteps == 80
    assert load_agent(tmp_path / "a.npz", env).env is env
    with pytest.raises(ConfigError, match="observation space has shape"):
        load_agent(tmp_path / "a.npz", gym.make("rvq/Navigation-v0"))


def test_an_agent_file_with_a_bad_step_count_is_refused(tmp_path):
    agent = env_agent()
    agent.num_timesteps = -4
    agent.save(tmp_path / "a.npz")
    with pytest.raises(CheckpointError, match="num_timesteps must be a non-negative integer"):
        load_agent(tmp_path / "a.npz")


def test_repr_shows_kind_shapes_and_the_fields_that_differ_from_the_defaults():
    agent = env_agent()
    agent.learn(20)
    text = repr(agent)
    assert text.startswith("RVQAgent(kind='rvq', observation_shape=(4,), action_shape=(2,), commands=9, ")
    assert "num_timesteps=20" in text and "schedule=LearnSchedule(alpha_end=0.1" in text
    assert "q_step='normalised'" in text and "tilings=32" in text and "features='tiles'" in text
    assert f"gamma={agent.config.gamma!r}" in text
    assert "srrv_alpha" not in text  # a default is left out
    plain = make_agent("rvq", PointMass4().observation_space, PointMass4().action_space,
                       {"grid": 3, "command_layout": "product"}, engine="reference")
    assert "schedule" not in repr(plain) and "config=RVQConfig(grid=(3,), command_layout='product')" in repr(plain)


def test_eval_callback_evaluates_between_episodes_and_keeps_the_best(tmp_path):
    agent = env_agent()
    eval_env = endless()
    eval_env.reset(seed=5)
    callback = EvalCallback(eval_env, eval_freq=50, n_eval_episodes=2, best_model_save_path=tmp_path, log_path=tmp_path)
    ends = []
    agent.learn(4 * LIMIT, callback=[callback, lambda s: ends.append(s["num_timesteps"]) if s["truncated"] else None])
    # after the episode that reaches 50, 100, ...: each of these episodes ends at a multiple of the limit
    assert [e[0] for e in callback.evaluations] == [LIMIT, 2 * LIMIT, 3 * LIMIT, 4 * LIMIT] == ends
    assert callback.best_mean_reward == max(e[1] for e in callback.evaluations)
    saved = np.load(tmp_path / "evaluations.npz")
    assert saved["results"].shape == (4, 2) and saved["timesteps"].tolist() == [e[0] for e in callback.evaluations]
    assert load_agent(tmp_path / "best_model.npz").num_timesteps in saved["timesteps"].tolist()
    twin_env = endless()
    twin_env.reset(seed=5)
    twin = env_agent()
    twin.learn(LIMIT)  # the same training up to the first evaluation: the evaluation plays what evaluate plays
    returns, _ = evaluate(twin, twin_env, 2, max_steps=LIMIT)
    assert callback.results[0] == returns


def test_evaluation_leaves_training_as_it_was():
    agent, twin = env_agent(), env_agent()
    agent.learn(3 * LIMIT, callback=EvalCallback(endless(), eval_freq=LIMIT, n_eval_episodes=1))
    twin.learn(3 * LIMIT)
    np.testing.assert_array_equal(agent.q, twin.q)


def test_checkpoint_callback_saves_every_save_freq_steps(tmp_path):
    agent = env_agent()
    callback = CheckpointCallback(save_freq=LIMIT, save_path=tmp_path, name_prefix="pm")
    agent.learn(2 * LIMIT + 10, callback=callback)
    assert [p.name for p in callback.saved] == [f"pm_{LIMIT}_steps.npz", f"pm_{2 * LIMIT}_steps.npz"]
    assert load_agent(callback.saved[-1]).num_timesteps == 2 * LIMIT
    with pytest.raises(ConfigError, match="save_freq must be a positive number of environment steps"):
        CheckpointCallback(save_freq=0, save_path=tmp_path)


def test_a_callback_returning_false_stops_every_callback_after_that_step():
    agent = env_agent()
    seen = []
    agent.learn(100, callback=[lambda s: s["timestep"] < 7 and None, lambda s: seen.append(s["timestep"])])
    assert seen == list(range(1, 8)) and agent.num_timesteps == 7


def test_the_logger_writes_the_rollout_to_stdout_and_csv(tmp_path, capsys):
    agent = env_agent()
    agent.set_logger(configure(tmp_path, ["stdout", "csv"]))
    agent.learn(5 * LIMIT, log_interval=2, callback=EvalCallback(endless(), eval_freq=2 * LIMIT, n_eval_episodes=1))
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    rollout = [r for r in rows if r["rollout/ep_len_mean"]]
    # episodes 2 and 4, then the fifth when learn returns; the evaluations at 120 and 240 steps in rows of their own
    assert [int(r["time/total_timesteps"]) for r in rollout] == [2 * LIMIT, 4 * LIMIT, 5 * LIMIT]
    assert [int(r["time/episodes"]) for r in rollout] == [2, 4, 5]
    assert all(float(r["rollout/ep_len_mean"]) == LIMIT for r in rollout)
    assert float(rollout[0]["train/learning_rate"]) < agent.config.alpha  # annealed while it ran
    assert len([r for r in rows if r["eval/mean_reward"]]) == 2
    out = capsys.readouterr().out
    assert out.count("| rollout/ep_rew_mean") == 3 and "| eval/mean_reward" in out


def test_the_logger_refuses_what_it_cannot_write(tmp_path):
    with pytest.raises(ConfigError, match="use any of stdout, csv, tensorboard"):
        configure(tmp_path, ["json"])
    with pytest.raises(ConfigError, match="give configure a folder"):
        configure(None, ["csv"])


def test_tensorboard_output_writes_an_event_file(tmp_path):
    pytest.importorskip("tensorboard")
    agent = env_agent()
    agent.set_logger(configure(tmp_path, ["tensorboard"]))
    agent.learn(2 * LIMIT, log_interval=1)
    agent.logger.close()
    assert list(tmp_path.glob("events.out.tfevents.*"))


def test_progress_bar_counts_the_steps(capsys):
    env_agent().learn(LIMIT, progress_bar=True)
    err = capsys.readouterr().err
    assert f"{LIMIT}/{LIMIT} steps" in err


def test_a_copy_leaves_the_env_and_the_logger_behind(tmp_path):
    import copy
    import pickle

    agent = env_agent()
    agent.set_logger(configure(tmp_path, ["csv"]))
    agent.learn(LIMIT // 2)
    for twin in (copy.deepcopy(agent), pickle.loads(pickle.dumps(agent))):
        assert twin.env is None and twin.logger is None and twin.num_timesteps == LIMIT // 2
        np.testing.assert_array_equal(twin.q, agent.q)
    assert agent.env is not None and agent.logger is not None


@pytest.mark.parametrize("build, what", [
    (lambda f: CheckpointCallback(50, f), "save_path"),
    (lambda f: EvalCallback(gym.make(ENV_ID), log_path=f), "log_path"),
    (lambda f: EvalCallback(gym.make(ENV_ID), best_model_save_path=f), "best_model_save_path"),
    (lambda f: configure(f, ["csv"]), "the logger's folder"),
])
def test_a_folder_that_is_a_file_is_refused_when_given_not_mid_learn(build, what, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("kept")
    with pytest.raises(PathError, match=f"{what} .*afile is a file, not a folder"):
        build(afile)
    with pytest.raises(PathError, match=f"{what} .*afile/sub cannot be made: .*afile is a file, not a folder"):
        build(afile / "sub")
    assert afile.read_text() == "kept"


def test_a_checkpoint_name_prefix_with_a_folder_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="name_prefix must be a file name's start"):
        CheckpointCallback(50, tmp_path, name_prefix="a/b")


@pytest.mark.parametrize("where, why", [("d", "it is a folder"), ("missing/a.npz", "No such file"),
                                        ("afile/a.npz", "Not a directory")])
def test_save_to_a_path_it_cannot_write_is_a_path_error_and_leaves_no_file(where, why, tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "afile").write_text("kept")
    nav = gym.make("rvq/Navigation-v0")
    agent = make_agent("rvq", nav.observation_space, nav.action_space, engine="reference")
    with pytest.raises(PathError, match=why):
        agent.save(tmp_path / where)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["afile", "d"]
