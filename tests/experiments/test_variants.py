"""The Section V variants through the experiments and ``rvq train``: the drawn gate, the moving goal.

Neither has a compiled loop; ``fast`` runs the reference loop with the agents' compiled steps,
which must give the reference's numbers.
"""

from __future__ import annotations

import dataclasses
import json

import pytest

from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments.bar import BarConfig
from rvq.experiments.navigation import NavigationConfig
from rvq.runs import bar as bar_seed
from rvq.runs.engines import loop_engines, train_bar_seeds, train_navigation_seeds
from tests.cli.test_cli_train import call
from tests.same_bits import assert_same_bits

GATE = {"gate_y": [150, 350], "gate_y_held_out": [225, 275], "max_cycles": 60}
GRIDS = {}  # in the gate's frame (the default) the robots observe as many numbers as on the fixed gate


def bar_config(**kw) -> BarConfig:
    return from_mapping(BarConfig, {"seeds": 1, "trials": 4, "eval_every": 2, "eval_epsilon_episodes": 1,
                                    "env": GATE, **GRIDS, **kw})


def nav_config(**kw) -> NavigationConfig:
    return from_mapping(NavigationConfig, {"seeds": 1, "episodes": 6, "eval_every": 3, "eval_epsilon_episodes": 1,
                                           "env": {"goal_motion": "path", "observation": "polar",
                                                   "max_episode_steps": 80}, **kw})


def same_runs(a, b) -> None:
    assert_same_bits(b.episodes, a.episodes, "episodes")
    assert_same_bits(b.checkpoints, a.checkpoints, "checkpoints")


def test_variants_run_the_python_loop_the_paper_s_tasks_the_compiled_one():
    assert loop_engines(bar_config(), "fast") == ("reference", "fast")
    assert loop_engines(nav_config(), "fast") == ("reference", "fast")
    assert loop_engines(bar_config(), "reference") == ("reference", "reference")
    assert loop_engines(BarConfig(), "fast") == ("fast", "fast")
    assert loop_engines(NavigationConfig(), "fast") == ("fast", "fast")


@pytest.mark.parametrize("make, train", [(bar_config, train_bar_seeds), (nav_config, train_navigation_seeds)])
def test_compiled_agent_steps_give_the_reference_s_numbers(make, train):
    cfg = make()
    (ref,), (fast,) = train(cfg, [0], "reference", workers=1), train(cfg, [0], "fast", workers=1)
    same_runs(ref, fast)
    assert ref.episodes["steps"].sum() > 0


def test_the_held_out_evaluation_draws_its_gates_from_the_band(monkeypatch):
    made = []
    env_cls = type(bar_config().env)
    make = env_cls.make

    def recording(self, **overrides):
        env = make(self, **overrides)
        made.append(env)
        return env

    monkeypatch.setattr(env_cls, "make", recording)
    bar_seed.train_team(bar_config(eval_held_out=True), 0)
    train_env, eval_env = made[:2]
    assert train_env.config.gate_draw == "train" and eval_env.config.gate_draw == "held_out"
    assert 225 <= eval_env.gate_centre <= 275
    assert not 225 < train_env.gate_centre < 275


@pytest.mark.parametrize("kw, message", [
    ({"eval_held_out": True, "env": {"gate_y": [150, 350]}}, "needs env.gate_y_held_out"),
    ({"pretrain_master": 5}, "pretrain_master"),
])
def test_bad_variant_configs_are_one_line_errors(kw, message):
    with pytest.raises(ConfigError, match=message):
        bar_config(**kw)


@pytest.mark.parametrize("env, message", [
    ({"goal_motion": "path"}, "must be observed"),
    ({"observation": "cartesian_polar"}, "moving goal's"),
    ({"goal_path": [[835, 200]]}, "give env.goal_motion"),
])
def test_bad_moving_goal_configs_are_one_line_errors(env, message):
    with pytest.raises(ConfigError, match=message):
        from_mapping(NavigationConfig, {"env": env})


def test_rvq_train_runs_both_variants(tmp_path):
    code, out, err = call(["train", "bar", "--seeds", "1", "--trials", "2", "--workers", "1", "--no-progress", "--json",
                           "--set", "env.gate_y=[150,350]", "--set", "env.gate_y_held_out=[225,275]",
                           "--set", "eval_held_out=true", "--set", "env.max_cycles=40",
                           "--out", str(tmp_path / "bar")])
    assert code == 0, err
    assert "gate_y_held_out = [225.0, 275.0]" in (tmp_path / "bar" / "config.toml").read_text()
    assert json.loads((tmp_path / "bar" / "timing.json").read_text())["engine"] in ("reference loop, compiled agents",
                                                                                  "reference")
    code, out, err = call(["train", "navigation", "--agent", "q8", "--seeds", "1", "--episodes", "3", "--workers", "1",
                           "--no-progress", "--set", "env.goal_motion=jump", "--set", "env.observation=polar",
                           "--out", str(tmp_path / "nav")])
    assert code == 0, err
    # a grid that does not fit the gate's observation is a one-line error naming the fix
    code, out, err = call(["train", "bar", "--seeds", "1", "--trials", "2", "--workers", "1", "--no-progress",
                           "--set", "env.gate_y=[150,350]", "--set", "env.gate_frame=false", "--out", str(tmp_path / "bad")])
    assert code == 2 and "master.rvq.grid" in err and len(err.strip().splitlines()) == 1


def test_the_layout_runs_put_rvq_srv_and_q8_with_their_defaults_on_the_other_layouts():
    from rvq.experiments import reproduce, variants

    rc = dataclasses.replace(reproduce.QUICK, variant_seeds=3)
    runs = {name: from_mapping(NavigationConfig, data) for name, data in variants.layout_runs(rc).items()}
    assert sorted(runs) == sorted(f"{layout}/{agent}" for layout in ("empty", "cluttered") for agent in ("rvq", "srv", "q8"))
    for name, cfg in runs.items():
        layout, agent = name.split("/")
        assert (cfg.env.layout, cfg.agent, cfg.seeds, cfg.episodes) == (layout, agent, 3, rc.navigation_episodes)
        assert cfg.rvq == NavigationConfig().rvq and cfg.srv == NavigationConfig().srv and cfg.q == NavigationConfig().q
        assert cfg.env.compiled_loop  # the layout's goal stays: the compiled loop runs them, cheaply
