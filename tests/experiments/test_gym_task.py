"""``rvq train gym:ENV``: honest success, derived defaults, env kwargs, odd spaces and bad input."""

import json
import math
import tomllib
import warnings

import gymnasium as gym
import numpy as np
import pytest

from rvq.agents import load_agent
from rvq.agents import gym_defaults
from rvq.cli.main import main
from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments.gym_task import GymTaskConfig, resolve
from rvq.runs.episodes import EpisodeStats
from rvq.runs.gym import judged_success


class TinyEnv(gym.Env):
    """A 1-D walk; ``shape`` (the observation box's), ``unbounded``, ``space`` and ``act_dims`` vary the spaces."""

    def __init__(self, shape=(2,), unbounded=False, space="box", falls=False, act_dims=1):
        bound = np.inf if unbounded else 1.0
        self.observation_space = (gym.spaces.Dict({"x": gym.spaces.Box(-1, 1, (1,))}) if space == "dict"
                                  else gym.spaces.Box(-bound, bound, shape, dtype=np.float32))
        self.action_space = gym.spaces.Discrete(2) if space == "discrete" else gym.spaces.Box(-1, 1, (act_dims,), np.float32)
        self.shape, self.falls = shape, falls

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = 0.0, 0
        return self._obs(), {}

    def _obs(self):
        return np.full(self.shape, self.x, dtype=np.float32)

    def step(self, action):
        self.x = float(np.clip(self.x + 0.3 * float(np.asarray(action).ravel()[0]), -1, 1))
        self.t += 1
        terminated = self.falls and self.x <= -1
        return self._obs(), -abs(self.x) - (1.0 if terminated else 0.0), terminated, self.t >= 10, {}


for name, kwargs in {"Tiny": {}, "TinyGrid": {"shape": (2, 2)}, "TinyOpen": {"unbounded": True},
                     "TinyDict": {"space": "dict"}, "TinyDiscrete": {"space": "discrete"},
                     "TinyFalls": {"falls": True}, "TinyWide": {"shape": (5,)},
                     "TinyPlane": {"act_dims": 2}, "TinyArm": {"act_dims": 7}}.items():
    if f"rvqtest/{name}-v0" not in gym.registry:
        gym.register(f"rvqtest/{name}-v0", entry_point=TinyEnv, kwargs=kwargs, max_episode_steps=10)


def train(tmp_path, env_id, *extra):
    out = tmp_path / "run"
    argv = ["train", f"gym:{env_id}", "--seeds", "1", "--episodes", "4", "--set", "eval_every=2",
            "--set", "eval_episodes=2", "--engine", "reference", "--workers", "1", "--no-progress", "--out", str(out),
            *extra]
    return main(argv), out


def test_success_is_judged_by_the_task_not_by_termination():
    fell = EpisodeStats(5, -3.0, True, math.nan, 0, None)
    assert math.isnan(judged_success(fell, None))  # terminated, but the task defines no success
    assert judged_success(fell, -4.0) == 1.0 and judged_success(fell, -2.0) == 0.0
    told = EpisodeStats(5, -3.0, True, math.nan, 0, False)
    assert judged_success(told, -4.0) == 0.0  # info["is_success"] wins over the threshold


def test_a_task_without_success_reports_returns_only(tmp_path, capsys):
    code, out = train(tmp_path, "rvqtest/TinyFalls-v0")
    err = capsys.readouterr().err
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success_rule"] is None and summary["first_success"] is None
    assert "greedy_success" not in summary["final"] and summary["final"]["greedy_return"]["median"] is not None
    assert "no success defined" in err
    assert main(["plot", str(out)]) == 0
    table = capsys.readouterr().out
    assert "greedy return" in table and "none defined" in table
    assert (out / "learning_curves.png").read_bytes()[:4] == b"\x89PNG"


def test_derived_defaults_land_in_config_toml_and_given_values_win(tmp_path, capsys):
    code, out = train(tmp_path, "rvqtest/Tiny-v0", "--set", "rvq.gamma=0.5")
    assert code == 0, capsys.readouterr().err
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["derive"] == [] and cfg["rvq"]["gamma"] == 0.5
    assert cfg["rvq"]["tilings"] == 32 and cfg["rvq"]["grid"] == [8, 8]  # derived: tile coding, 2 dimensions
    assert cfg["rvq"]["q_step"] == "normalised"  # the gym agents' step
    assert cfg["rvq"]["reward_scale"] > 0 and cfg["rvq"]["q_init"] <= 0.0  # every reward here is <= 0
    again = tmp_path / "again"
    assert main(["train", "gym:rvqtest/Tiny-v0", "--config", str(out / "config.toml"), "--engine", "reference", "--workers", "1",
                 "--no-progress", "--out", str(again)]) == 0
    first, second = (json.loads((d / "summary.json").read_text()) for d in (out, again))
    assert second.pop("derived") == [] and first.pop("derived")
    assert first == second  # the recorded values repeat the run
    assert (again / "episodes.csv").read_text() == (out / "episodes.csv").read_text()


def test_derivations():
    assert gym_defaults.gamma_for(200) == pytest.approx(0.95)
    assert gym_defaults.gamma_for(10) == 0.9 and gym_defaults.gamma_for(10**6) == 0.999
    roll = gym_defaults.Rollout(np.array([-2.0, -1.0, -0.5]), np.array([-3.5]), np.zeros(1), np.ones(1))
    assert gym_defaults.reward_scale_for(90.0, roll)[0] == 90.0
    assert gym_defaults.reward_scale_for(None, roll)[0] == 1.5
    # costs only (no positive reward seen): 0, or a positive threshold, bounds every value from above
    assert gym_defaults.q_init_for(None, roll, 0.9)[0] == 0.0
    assert gym_defaults.q_init_for(-100.0, roll, 0.9)[0] == 0.0
    assert gym_defaults.q_init_for(90.0, roll, 0.9)[0] == 90.0
    # +1 a step (a cart-pole): 1 / (1 - 0.98) = 50 is the bound, below the undiscounted threshold 475
    paid = gym_defaults.Rollout(np.ones(3), np.array([3.0]), np.zeros(1), np.ones(1))
    assert gym_defaults.q_init_for(475.0, paid, 0.98)[0] == pytest.approx(50.0)
    assert gym_defaults.q_init_for(20.0, paid, 0.98)[0] == 20.0
    assert gym_defaults.q_init_for(None, paid, 0.98)[0] == pytest.approx(50.0)
    flat = gym_defaults.Rollout(np.zeros(4), np.zeros(1), np.zeros(1), np.ones(1))
    with pytest.raises(Exception, match="reward scale"):
        gym_defaults.reward_scale_for(None, flat)


def test_tilings_follow_the_observation_dimensions_and_the_gym_step_is_normalised():
    fcmac = "features=fcmac"
    for env_id, dims, tilings in (("rvqtest/Tiny-v0", 2, 4), ("rvqtest/TinyGrid-v0", 4, 4), ("rvqtest/TinyWide-v0", 5, 1)):
        for agent in ("rvq", "srv", "q"):
            cfg, notes = resolve(GymTaskConfig(env_id=env_id, agent=agent))
            agent_cfg = getattr(cfg, agent)
            # tile coding, the default: 32 tilings, and wider tiles as the dimensions grow
            assert agent_cfg.features == "tiles" and agent_cfg.tilings == 32, (env_id, agent)
            assert agent_cfg.grid == ({2: 8, 4: 6, 5: 4}[dims],) * dims and agent_cfg.q_step == "normalised"
            assert "tilings = 32 (tile coding)" in notes
            # the FCMAC's 2^dims cells per tiling keep one tiling beyond 4 dimensions, and its grid of 9
            cfg, notes = resolve(from_mapping(GymTaskConfig, {"env_id": env_id, "agent": agent,
                                                              agent: dict([fcmac.split("=")])}))
            agent_cfg = getattr(cfg, agent)
            assert (agent_cfg.tilings, agent_cfg.grid) == (tilings, (9,) * dims), (env_id, agent)
            assert any(n.startswith("tilings = 4") for n in notes) == (tilings == 4)
    assert [gym_defaults.tile_grid(d) for d in range(1, 9)] == [8, 8, 8, 6, 4, 4, 4, 4]
    no_tilings = tuple(d for d in gym_defaults.DEFAULT_DERIVE if d != "tilings")
    assert resolve(GymTaskConfig(env_id="rvqtest/Tiny-v0", derive=no_tilings))[0].rvq.tilings == 1


def test_an_action_of_2_or_more_dimensions_gets_commands_over_every_one():
    for env_id, layout, commands in (("rvqtest/Tiny-v0", "grid", 4), ("rvqtest/TinyPlane-v0", "product", 3),
                                     ("rvqtest/TinyArm-v0", "grid", 4)):  # 7-D: a product would be 2^7 commands
        for agent in ("rvq", "srv", "q"):
            cfg, notes = resolve(GymTaskConfig(env_id=env_id, agent=agent))
            agent_cfg = getattr(cfg, agent)
            assert (agent_cfg.command_layout, agent_cfg.commands) == (layout, commands), (env_id, agent)
            assert any(n.startswith("commands = 3 per dimension") for n in notes) == (layout == "product")
    assert [gym_defaults.product_parts(d) for d in range(1, 8)] == [None, 3, 3, 2, 2, 2, None]
    kept = resolve(GymTaskConfig(env_id="rvqtest/TinyPlane-v0", derive=()))[0].rvq
    assert (kept.command_layout, kept.commands) == ("grid", 4)


@pytest.mark.parametrize("extra, layout, commands", [
    ([], "product", 3), (["--commands", "5"], "grid", 5), (["--commands", "2,3"], "grid", [2, 3]),
    (["--set", "rvq.commands=[3, 2]"], "grid", [3, 2]), (["--set", "rvq.command_layout=product"], "product", 4)])
def test_given_counts_or_layout_win_over_the_derived_product(tmp_path, capsys, extra, layout, commands):
    code, out = train(tmp_path, "rvqtest/TinyPlane-v0", *extra)
    assert code == 0, capsys.readouterr().err
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert (cfg["rvq"]["command_layout"], cfg["rvq"]["commands"]) == (layout, commands)


def test_rank_2_observations_are_flattened_and_env_kwargs_reach_the_env(tmp_path, capsys):
    code, out = train(tmp_path, "rvqtest/TinyGrid-v0", "--env-kwargs", "falls=true")
    assert code == 0, capsys.readouterr().err
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["env_kwargs"] == {"falls": True} and len(cfg["rvq"]["grid"]) == 4


def test_an_unbounded_box_takes_the_warm_up_range_with_a_note(tmp_path, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("error", gym_defaults.UnboundedBoxWarning)  # the run tells it in its note, not a second time
        code, out = train(tmp_path, "rvqtest/TinyOpen-v0")
    err = capsys.readouterr().err
    assert code == 0, err
    assert "unbounded dimensions 0, 1" in err.splitlines()[0]
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert all(math.isfinite(v) for v in cfg["rvq"]["obs_low"] + cfg["rvq"]["obs_high"])


@pytest.mark.parametrize("env_id, extra, needles", [
    ("NoSuchEnv-v9", [], ["NoSuchEnv-v9"]),
    ("rvqtest/TinyDiscrete-v0", [], ["Discrete", "not a Box"]),
    ("rvqtest/TinyDict-v0", [], ["Dict", "not a Box"]),
    ("rvqtest/Tiny-v0", ["--env-kwargs", "gravity=3"], ["rejects gravity=3"]),
    ("rvqtest/TinyOpen-v0", ["--no-warmup"], ["unbounded", "obs_low"]),
    ("rvqtest/Tiny-v0", ["--set", "rvq.reward_scale=0"], ["reward_scale", "0.0"]),
    ("rvqtest/Tiny-v0", ["--set", "rvq.reward_scale=nan"], ["reward_scale", "nan"]),
    ("rvqtest/Tiny-v0", ["--set", "derive=['nope']"], ["derive", "nope"]),
    ("rvqtest/Tiny-v0", ["--set", "alpha_end=2"], ["alpha_end", "[0, 1]"]),
    ("rvqtest/TinyPlane-v0", ["--commands", "3,3,3"], ["3 counts for a 2-D action", "commands = [3, 3]"]),
    ("rvqtest/TinyPlane-v0", ["--commands", "3,x"], ["--commands must be N or N,N,...", "3,x"]),
    ("rvqtest/Tiny-v0", ["--set", "rvq.commands=[40, 40]", "--set", "rvq.command_layout=product"], ["1600 commands"]),
])
def test_bad_gym_input_is_one_line_and_code_2(tmp_path, capsys, env_id, extra, needles):
    code, out = train(tmp_path, env_id, *extra)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rvq: error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert not (out / "summary.json").exists()


def test_alpha_and_epsilon_fall_linearly_to_their_end_fractions_and_q_steps_by_the_annealed_alpha():
    from rvq.agents import make_agent
    from rvq.runs.gym import Anneal

    cfg, _ = resolve(GymTaskConfig(env_id="rvqtest/Tiny-v0", alpha_end=0.2, epsilon_end=0.0))
    env = cfg.make_env()
    make = lambda c: make_agent("rvq", env.observation_space, env.action_space, c, seed=3, engine="reference")
    agent = make(cfg.rvq)
    anneal = Anneal(agent, cfg.alpha_end, cfg.epsilon_end)
    anneal.to(0.5)
    assert agent.config.alpha == pytest.approx(cfg.rvq.alpha * 0.6)
    assert agent.config.epsilon == pytest.approx(cfg.rvq.epsilon * 0.5)
    anneal.to(1.0)
    assert agent.config.alpha == pytest.approx(cfg.rvq.alpha * 0.2) and agent.config.epsilon == 0.0
    # the annealed agent's Q moves exactly as an agent built with that alpha would: the step reads the new value
    import dataclasses
    twin = make(dataclasses.replace(cfg.rvq, alpha=agent.config.alpha, epsilon=0.0))
    obs, nxt = np.array([0.1, 0.1], np.float32), np.array([0.4, 0.4], np.float32)
    plain = make(cfg.rvq)
    for a in (agent, twin, plain):
        a.update(obs, a.act(obs), -1.0, nxt, False, False)
    np.testing.assert_array_equal(agent.q, twin.q)
    assert not np.array_equal(agent.q, plain.q)


def test_the_gym_runs_anneal_by_default_and_constant_rates_are_one_setting_away(tmp_path, capsys):
    runs = {}
    for name, extra in (("default", []), ("constant", ["--set", "alpha_end=1.0", "--set", "epsilon_end=1.0"]),
                        ("greedy-end", ["--set", "alpha_end=0.0", "--set", "epsilon_end=0.0"])):
        code, out = train(tmp_path / name, "rvqtest/Tiny-v0", *extra)
        assert code == 0, capsys.readouterr().err
        runs[name] = ((out / "episodes.csv").read_text(), tomllib.loads((out / "config.toml").read_text()))
    assert runs["default"][1]["alpha_end"] == 0.1 and runs["default"][1]["epsilon_end"] == 0.1
    assert len({text for text, _ in runs.values()}) == 3  # each schedule trains differently


def _final_checkpoint(tmp_path, name, *settings):
    out = tmp_path / name
    argv = ["train", "gym:Pendulum-v1", "--agent", "q", "--seeds", "1", "--episodes", "6", "--no-warmup",
            "--set", "q.obs_low=[-1,-1,-8]", "--set", "q.obs_high=[1,1,8]", "--set", "eval_episodes=3",
            "--engine", "reference", "--workers", "1", "--no-progress", "--out", str(out), *settings]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    return summary["checkpoints"][-1], load_agent(out / "agents" / "seed_000.npz").q


def test_a_checkpoints_score_does_not_depend_on_the_evaluation_schedule(tmp_path):
    # Pendulum starts at a random angle: the evaluation episodes a checkpoint plays come from its own mark
    often, q_often = _final_checkpoint(tmp_path, "often", "--set", "eval_every=1")
    rarely, q_rarely = _final_checkpoint(tmp_path, "rarely", "--set", "eval_every=4")
    assert np.array_equal(q_often, q_rarely)  # evaluating never changes what is learnt
    assert often["episode"] == rarely["episode"] == 6
    assert often["greedy_return"] == rarely["greedy_return"]


def test_a_step_budgets_checkpoints_do_not_depend_on_the_schedule(tmp_path):
    budget = ["--set", "steps=1200"]
    fine, _ = _final_checkpoint(tmp_path, "fine", *budget, "--set", "eval_every_steps=200")
    coarse, _ = _final_checkpoint(tmp_path, "coarse", *budget, "--set", "eval_every_steps=600")
    assert fine["env_steps"] == coarse["env_steps"] == 1200
    assert fine["greedy_return"] == coarse["greedy_return"]


def test_each_mark_plays_its_own_evaluation_episodes():
    from rvq.runs.seeding import evaluation_resets

    assert evaluation_resets(7, 10, 3) == evaluation_resets(7, 10, 5)[:3]  # more episodes extend, not reshuffle
    assert evaluation_resets(7, 10, 3) != evaluation_resets(7, 20, 3)
    assert evaluation_resets(7, 10, 3) != evaluation_resets(8, 10, 3)


@pytest.mark.parametrize("value, arg", [(5, "5"), ([1, 2], "[1, 2]"), ("abc", '"abc"')])
def test_env_kwargs_that_are_not_a_table_are_a_one_line_error(value, arg, capsys):
    with pytest.raises(ConfigError, match="env_kwargs must be a table"):
        from_mapping(GymTaskConfig, {"env_id": "Pendulum-v1", "env_kwargs": value})
    assert main(["train", "gym:Pendulum-v1", "--seeds", "1", "--episodes", "1", "--set", f"env_kwargs={arg}"]) == 2
    assert "env_kwargs must be a table" in capsys.readouterr().err


class _NoRenderMode(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self):  # takes no render_mode
        pass


def test_an_env_that_takes_no_render_mode_is_named_as_rejecting_it():
    gym.register("rvq-test/NoRenderMode-v0", entry_point=_NoRenderMode, max_episode_steps=5)
    try:
        with pytest.raises(ConfigError, match="rejects no env kwargs with render_mode='rgb_array'"):
            GymTaskConfig(env_id="rvq-test/NoRenderMode-v0").make_env(render_mode="rgb_array")
    finally:
        gym.registry.pop("rvq-test/NoRenderMode-v0")
