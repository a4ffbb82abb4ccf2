"""Teams of N robots on the bar task: the chain's agents, the learning schemes, their folders."""

import dataclasses

import numpy as np
import pytest

from rvq.cli.main import main
from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments import bar
from rvq.experiments.bar import BarConfig, greedy_team_trace
from rvq.runs import bar as bar_seed
from rvq.runs.engines import loop_engines
from rvq.runs.seeding import run_seeds

VIOLATION = -0.1


def config(n: int = 3, **values) -> BarConfig:
    data = {"seeds": 1, "trials": 3, "eval_every": 3, "eval_epsilon_episodes": 1, "env": {"max_cycles": 40,
                                                                                         "n_robots": n}}
    data.update(values)
    return from_mapping(BarConfig, data)


def arrays(agent) -> dict:
    return {k: v.copy() for k, v in agent.arrays().items()}


def same_arrays(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


class Recorder:
    """A robot that heads along ``action`` and records what it learns from."""

    def __init__(self, action: float = 0.0):
        self.action = np.array([action], np.float32)
        self.rewards, self.observations = [], []

    def reset(self):
        pass

    def act(self, obs):
        self.observations.append(np.array(obs))
        return self.action

    greedy = act

    def update(self, obs, action, reward, next_obs, terminated, truncated):
        self.rewards.append(reward)


def recorded_trial(n: int, headings, **options):
    """A learning trial of ``n`` scripted robots on the real field, with every step's env output."""
    env = config(n).env.make()
    env.reset(seed=0)
    seen, step = [], env.step

    def recording_step(actions):
        out = step(actions)
        seen.append(out)
        return out

    env.step = recording_step
    team = [Recorder(h) for h in headings]
    stats = bar_seed.run_trial(env, *team, mode="learn", max_cycles=6, violation_reward=VIOLATION, **options)
    return env, team, seen, stats


def test_the_third_robots_seeds_follow_the_first_six_streams():
    assert run_seeds(0, 4, 8)[:6] == run_seeds(0, 4, 6)


def test_a_pretrained_master_is_the_same_in_a_team_of_two_and_of_three():
    """The master's pretraining draws from streams 2 and 6: a chain adds streams after them, and these stay.
    It starts where the team's master starts, which for a chain of no stagger is the layout's own start."""
    _, two = bar_seed.train_robots(config(2, trials=1, pretrain_master=2, freeze_master=True), 0)
    flat = config(3, trials=1, pretrain_master=2, freeze_master=True)
    flat = dataclasses.replace(flat, env=dataclasses.replace(flat.env, chain_stagger=0.0))
    _, three = bar_seed.train_robots(flat, 0)
    assert len(two) == 2 and len(three) == 3
    assert same_arrays(arrays(two[0]), arrays(three[0]))
    # staggered, the chain's master stands 80 ahead of the layout's start, and pretrains from there
    _, staggered = bar_seed.train_robots(config(3, trials=1, pretrain_master=2, freeze_master=True), 0)
    assert not same_arrays(arrays(two[0]), arrays(staggered[0]))


def test_master_slave_robots_learn_from_their_own_rewards():
    names = ("robot_0", "robot_1", "robot_2")
    _, team, seen, stats = recorded_trial(3, (0.5, -0.5, 0.0))
    for name, robot in zip(names, team):
        assert robot.rewards == [out[1][name] for out in seen]
    assert stats.slave_return == pytest.approx(np.mean([sum(r.rewards) for r in team[1:]]))


def test_team_reward_gives_every_robot_the_masters_reward_with_the_teams_faults():
    names = ("robot_0", "robot_1", "robot_2")
    _, team, seen, stats = recorded_trial(3, (0.5, -0.5, 0.0), team_reward=True)
    expected = []
    for _, rewards, _, _, infos in seen:
        fault = any(infos[n]["violation"] is not None for n in names[1:]) and infos[names[0]]["violation"] is None
        expected.append(rewards[names[0]] + (VIOLATION if fault else 0.0))
    assert any(e != out[1][names[0]] for e, out in zip(expected, seen))  # a follower's fault was charged
    for robot in team:
        assert robot.rewards == pytest.approx(expected, abs=1e-12)
    assert stats.master_return == pytest.approx(sum(expected))


def test_neighbours_see_their_followers_offset():
    env, team, seen, _ = recorded_trial(3, (0.0, 0.0, 0.0), neighbours=250.0)
    assert [r.observations[0].shape[0] for r in team] == [4, 7, 5]
    infos = seen[0][4]
    (x0, y0), (x1, y1), (x2, y2) = (infos[f"robot_{k}"]["position"] for k in range(3))
    np.testing.assert_allclose(team[0].observations[1][2:], [(x1 - x0) / 250, (y1 - y0) / 250], rtol=1e-6)
    np.testing.assert_allclose(team[1].observations[1][5:], [(x2 - x1) / 250, (y2 - y1) / 250], rtol=1e-6)
    np.testing.assert_array_equal(team[1].observations[1][:5], seen[0][0]["robot_1"])
    np.testing.assert_array_equal(team[2].observations[1], seen[0][0]["robot_2"])


def test_neighbours_widen_the_grids_to_the_follower():
    cfg = config(3, scheme="neighbours")
    grids = [c.grid for _, _, c in bar_seed.robot_configs(cfg, cfg.env.make())]
    assert grids == [(9, 5, 5, 5), (9, 5, 5, 5, 5, 5, 5), (9, 5, 5, 5, 5)]


@pytest.mark.parametrize("scheme", ["master-slave", "team-reward", "neighbours"])
def test_a_team_of_three_trains_saves_and_loads(tmp_path, scheme):
    cfg = config(3, scheme=scheme)
    summary = bar.run(cfg, tmp_path / "run", workers=1, engine="reference", progress=False)
    assert summary["n_robots"] == 3 and summary["scheme"] == scheme
    files = sorted(p.name for p in (tmp_path / "run" / "agents").iterdir())
    assert files == ["seed_000_master.npz", "seed_000_robot_2.npz", "seed_000_slave.npz"]
    _, trained = bar_seed.train_robots(cfg, 0)
    loaded = bar.load_robots(tmp_path / "run", cfg, 0, engine="reference")
    assert len(loaded) == 3
    for a, b in zip(trained, loaded):
        assert same_arrays(arrays(a), arrays(b))
    trace, stats, _ = greedy_team_trace(tmp_path / "run", 0)
    assert len(trace) == stats.steps + 1 and all(len(points) == 3 for points in trace)
    assert bar.run_seeds(tmp_path / "run", cfg) == [0]


def test_a_chains_folder_misses_a_robot(tmp_path):
    cfg = config(3)
    bar.run(cfg, tmp_path / "run", workers=1, engine="reference", progress=False)
    (tmp_path / "run" / "agents" / "seed_000_robot_2.npz").unlink()
    with pytest.raises(Exception, match="robot_2.npz is missing"):
        bar.run_seeds(tmp_path / "run", cfg)


def test_schemes_other_than_the_papers_run_the_python_loop():
    pytest.importorskip("numba")
    assert loop_engines(config(2), "fast") == ("fast", "fast")
    assert loop_engines(config(2, scheme="team-reward"), "fast") == ("reference", "fast")
    assert loop_engines(config(3), "fast") == ("reference", "fast")


def test_bad_schemes_and_flags_are_one_line_errors(capsys, tmp_path):
    with pytest.raises(ConfigError, match="scheme must be"):
        config(3, scheme="everyone")
    assert main(["train", "navigation", "--robots", "3", "--no-progress"]) == 2
    assert "belong to the bar task" in capsys.readouterr().err
    assert main(["train", "bar", "--robots", "1", "--no-progress", "--seeds", "1"]) == 2
    assert "n_robots must be" in capsys.readouterr().err
    # a master pretrained alone has no follower to observe: refused before anything trains, in one line
    assert main(["scaling", "--robots", "3", "--schemes", "neighbours", "--pretrain-master", "5", "--seeds", "1",
                 "--trials", "2", "--no-progress", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "under scheme = 'neighbours' the master also observes its follower's offset" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("scheme", ["master-slave", "neighbours"])
def test_a_chains_compiled_agents_learn_the_reference_bits(scheme):
    pytest.importorskip("numba", reason="the compiled agents need numba")
    cfg = config(3, scheme=scheme, trials=2, eval_every=2)
    run_ref, ref = bar_seed.train_robots(cfg, 1, agent_engine="reference")
    run_fast, fast = bar_seed.train_robots(cfg, 1, agent_engine="fast")
    for key, column in run_ref.episodes.items():
        np.testing.assert_array_equal(column, run_fast.episodes[key])
    for a, b in zip(run_ref.checkpoints, run_fast.checkpoints, strict=True):
        assert a.keys() == b.keys() and all(a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])) for k in a)
    for a, b in zip(ref, fast):
        assert same_arrays(arrays(a), arrays(b))


@pytest.fixture(scope="module")
def chain_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chain") / "run"
    bar.run(config(3), folder, workers=1, engine="reference", progress=False)
    return folder


def test_a_chains_traces_are_drawn(chain_folder, tmp_path):
    assert main(["plot", str(chain_folder), "--out", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "bar_traces.png").stat().st_size > 0


def test_transfer_refuses_a_chain(chain_folder, tmp_path, capsys):
    assert main(["transfer", str(chain_folder), "--trials", "0", "--no-progress", "--out", str(tmp_path / "t")]) == 2
    assert "transfer takes a team of two" in capsys.readouterr().err
