"""The bar task (Section IV, second half) and the 1.5x-bar transfer: trials, remedies, output folders."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
from gymnasium import spaces

from rvq.agents import load_agent
from rvq.config import from_mapping, load_toml
from rvq.errors import CheckpointError
from rvq.experiments import bar, transfer
from rvq.experiments.bar import BarConfig, greedy_team_trace
from rvq.runs import bar as bar_seed
from rvq.runs import episodes
from rvq.runs.bar import MASTER, SLAVE, run_trial, train_team

VIOLATION = -0.1


def config(**values) -> BarConfig:
    data = {"seeds": 2, "trials": 4, "eval_every": 2, "eval_epsilon_episodes": 2, "pretrain_master": 3,
            "env": {"max_cycles": 120}}
    data.update(values)
    return from_mapping(BarConfig, data)


CFG = config()


def arrays(agent) -> dict:
    return {k: v.copy() for k, v in agent.arrays().items()}


def same_arrays(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def read_csv(path):
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


# --- trials ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def team():
    run, master, slave = train_team(config(trials=3, pretrain_master=2), 0)
    return master, slave


def test_greedy_trial_is_deterministic_and_learns_nothing(team):
    master, slave = team
    before = (arrays(master), arrays(slave))
    rng_states = (master.rng.bit_generator.state, slave.rng.bit_generator.state)
    results = []
    for _ in range(2):
        env = CFG.env.make()
        env.reset(seed=0)
        trace: list = []
        stats = run_trial(env, master, slave, mode="greedy", max_cycles=80, trace=trace)
        results.append((stats, trace))
    (s1, t1), (s2, t2) = results
    assert s1 == s2 and t1 == t2
    assert len(t1) == s1.steps + 1
    assert t1[0] == ((120.0, 400.0), (120.0, 160.0))  # the layout's starts
    assert same_arrays(arrays(master), before[0]) and same_arrays(arrays(slave), before[1])
    assert (master.rng.bit_generator.state, slave.rng.bit_generator.state) == rng_states


def test_epsilon_trial_is_deterministic_given_its_generator(team):
    master, slave = team
    outcomes = []
    for _ in range(2):
        env = CFG.env.make()
        env.reset(seed=0)
        trace: list = []
        run_trial(env, master, slave, mode="epsilon", max_cycles=40, rng=np.random.default_rng(5), epsilon=0.5,
                  trace=trace)
        outcomes.append(trace)
    assert outcomes[0] == outcomes[1]
    env = CFG.env.make()
    env.reset(seed=0)
    greedy: list = []
    run_trial(env, master, slave, mode="greedy", max_cycles=40, trace=greedy)
    assert greedy != outcomes[0]  # with epsilon 0.5 some random actions were taken


def test_train_team_is_deterministic():
    cfg = config(trials=3, eval_every=3, pretrain_master=1)
    (r1, m1, s1), (r2, m2, s2) = train_team(cfg, 1), train_team(cfg, 1)
    for key in r1.episodes:
        assert np.array_equal(r1.episodes[key], r2.episodes[key]), key
    assert len(r1.checkpoints) == 1 and same(r1.checkpoints[0], r2.checkpoints[0])
    assert same_arrays(arrays(m1), arrays(m2)) and same_arrays(arrays(s1), arrays(s2))
    r3, _, _ = train_team(cfg, 0)
    assert not np.array_equal(r1.episodes["slave_return"], r3.episodes["slave_return"])


# --- remedies ------------------------------------------------------------------------------


def snapshot_after_pretraining(monkeypatch):
    """Patch bar_seed.pretrain to record the master's arrays when its pretraining ends."""
    snaps = []
    original = bar_seed.pretrain

    def pretrain(cfg, master, env_seed):
        snaps.append(("fresh", arrays(master)))
        original(cfg, master, env_seed)
        snaps.append(("pretrained", arrays(master)))

    monkeypatch.setattr(bar_seed, "pretrain", pretrain)
    return snaps


def test_freeze_master_leaves_the_master_unchanged(monkeypatch):
    snaps = snapshot_after_pretraining(monkeypatch)
    run, master, slave = train_team(config(freeze_master=True, trials=4, pretrain_master=3), 0)
    (_, fresh), (_, pretrained) = snaps
    assert not same_arrays(fresh, pretrained)              # pretraining did teach it
    assert same_arrays(arrays(master), pretrained)         # the team trials did not
    assert np.any(slave.q != CFG.slave.rvq.q_init)         # while the slave learnt
    # the control: without freezing, the team trials change the master
    snaps.clear()
    _, master2, _ = train_team(config(freeze_master=False, trials=4, pretrain_master=3), 0)
    assert same_arrays(snaps[1][1], pretrained)            # same pretraining
    assert not same_arrays(arrays(master2), pretrained)


def test_pretrain_master_runs_before_the_team_trains(monkeypatch):
    calls = {"episodes": 0, "first_trial_q": []}
    original_episode, original_trial = episodes.run_episode, bar_seed.run_trial

    def run_episode(env, agent, **kwargs):
        assert not calls["first_trial_q"], "pretraining after the team started"
        assert kwargs["mode"] == "learn" and kwargs["max_steps"] == 120
        calls["episodes"] += 1
        return original_episode(env, agent, **kwargs)

    def run_trial_spy(env, master, slave, **kwargs):
        calls["first_trial_q"].append(master.q.copy())
        return original_trial(env, master, slave, **kwargs)

    monkeypatch.setattr(episodes, "run_episode", run_episode)
    monkeypatch.setattr(bar_seed, "run_trial", run_trial_spy)
    cfg = config(trials=1, eval_every=1, eval_epsilon_episodes=1, pretrain_master=4)
    train_team(cfg, 0)
    assert calls["episodes"] == 4
    q_at_team_start = calls["first_trial_q"][0]
    assert np.any(q_at_team_start != cfg.master.rvq.q_init)
    calls.update(episodes=0, first_trial_q=[])
    train_team(config(trials=1, eval_every=1, eval_epsilon_episodes=1, pretrain_master=0), 0)
    assert calls["episodes"] == 0
    assert np.all(calls["first_trial_q"][0] == cfg.master.rvq.q_init)


def test_master_alone_is_the_bar_field_without_the_slave():
    nav = CFG.env.master_alone()
    layout = nav.layout
    assert layout.start == (120.0, 400.0) and layout.goal == bar.BarConfig().env.make().layout.goal
    assert len(layout.obstacles) == 2
    assert nav.step_length == CFG.env.master_step
    assert nav.bump_reward == pytest.approx(CFG.env.step_reward + CFG.env.violation_reward)
    # the same observation of the same point as the master gets in the team
    obs, _ = nav.reset(seed=0)
    team_obs, _ = CFG.env.make().reset(seed=0)
    assert np.array_equal(obs, team_obs[MASTER])


class ScriptedEnv:
    """Five steps: only the slave violates, both, only the master, neither, then the goal."""

    script = [(None, "bar_too_long"), ("obstacle", "obstacle"), ("out_of_field", None), (None, None), (None, None)]

    def action_space(self, name):
        return spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, seed=None):
        self.t = 0
        return self._obs(), {a: {"position": (0.0, float(self.t)), "violation": None} for a in (MASTER, SLAVE)}

    def _obs(self):
        return {MASTER: np.array([self.t / 10, 0.0], np.float32), SLAVE: np.zeros(4, np.float32)}

    def step(self, actions):
        m, s = self.script[self.t]
        self.t += 1
        done = self.t == len(self.script)
        rewards = {MASTER: -0.01 + (VIOLATION if m else 0.0) + (1.0 if done else 0.0), SLAVE: 0.0 if s else 0.5}
        infos = {MASTER: {"violation": m, "position": (0.0, float(self.t))},
                 SLAVE: {"violation": s, "position": (1.0, float(self.t))}}
        return self._obs(), rewards, {MASTER: done, SLAVE: done}, {MASTER: False, SLAVE: False}, infos

    def env_rewards(self):
        return [-0.01 + (VIOLATION if m else 0.0) for m, _ in self.script[:-1]] + [0.99]


class Recorder:
    def __init__(self):
        self.rewards = []

    def reset(self):
        pass

    def act(self, obs):
        return np.zeros(1, np.float32)

    greedy = act

    def update(self, obs, action, reward, next_obs, terminated, truncated):
        self.rewards.append(reward)


@pytest.mark.parametrize("shares", [False, True])
def test_master_shares_violations_exactly_when_only_the_slave_violated(shares):
    env, master, slave = ScriptedEnv(), Recorder(), Recorder()
    stats = run_trial(env, master, slave, mode="learn", max_cycles=10, shares_violations=shares,
                      violation_reward=VIOLATION)
    expected = env.env_rewards()
    if shares:
        expected[0] += VIOLATION  # step 0 alone: the slave violated and the master did not
    assert master.rewards == pytest.approx(expected, abs=1e-12)
    assert slave.rewards == [0.0, 0.0, 0.5, 0.5, 0.5]
    assert stats.master_return == pytest.approx(sum(expected))
    assert (stats.steps, stats.success, stats.violations) == (5, True, 3)


def test_fixed_master_is_not_updated_in_learning_trials():
    master, slave = Recorder(), Recorder()
    stats = run_trial(ScriptedEnv(), master, slave, mode="learn", max_cycles=10, master_fixed=True)
    assert master.rewards == [] and len(slave.rewards) == 5 and stats.success


def test_shared_violations_on_the_real_field():
    """Master heads up, slave down: the bar overstretches, first undoing the slave alone, then both."""
    class Constant(Recorder):
        def __init__(self, action):
            super().__init__()
            self.action = np.array([action], np.float32)

        def act(self, obs):
            return self.action

    def trial(shares):
        env = CFG.env.make()
        env.reset(seed=0)
        seen = []
        step = env.step

        def recording_step(actions):
            out = step(actions)
            seen.append((out[4][MASTER]["violation"], out[4][SLAVE]["violation"], out[1][MASTER]))
            return out

        env.step = recording_step
        master = Constant(0.5)
        run_trial(env, master, Constant(-0.5), mode="learn", max_cycles=8, shares_violations=shares,
                  violation_reward=CFG.env.violation_reward)
        return seen, master.rewards

    seen, plain = trial(False)
    seen_again, shared = trial(True)
    assert seen == seen_again
    only_slave = [m is None and s is not None for m, s, _ in seen]
    assert only_slave[0] and seen[0][1] == "bar_too_long"
    assert any(m is not None for m, _, _ in seen)  # later the master's move is undone too
    assert plain == [r for _, _, r in seen]
    for flag, p, s in zip(only_slave, plain, shared):
        assert s == pytest.approx(p + CFG.env.violation_reward if flag else p, abs=1e-12)


# --- the output folder -------------------------------------------------------------------


@pytest.fixture(scope="module")
def bar_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("bar")
    trained = {}
    original = bar_seed.train_team

    def capture(cfg, seed, *args, **kwargs):
        result = original(cfg, seed, *args, **kwargs)
        trained[seed] = result[1:]
        return result

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bar_seed, "train_team", capture)
        summary = bar.run(CFG, out, workers=1, engine="reference", progress=False)
    return out, summary, trained


def test_bar_run_writes_the_navigation_files_and_both_agents(bar_folder):
    out, summary, trained = bar_folder
    assert from_mapping(BarConfig, load_toml(out / "config.toml")) == CFG
    header, rows = read_csv(out / "episodes.csv")
    assert header == ["seed", "episode", "steps", "return", "slave_return", "success", "violations"]
    assert len(rows) == CFG.seeds * CFG.trials
    assert all(1 <= int(r[2]) <= 120 for r in rows)
    header, cps = read_csv(out / "checkpoints.csv")
    assert header[:3] == ["seed", "episode", "greedy_success"]  # the policy as learned leads
    assert len(cps) == CFG.seeds * len(CFG.checkpoints)
    data = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert data["experiment"] == "bar" and data["episode_unit"] == "trial"
    assert (data["seeds"], data["episodes"], data["pretrain_master"]) == (2, 4, 3)
    assert data["master_shares_violations"] is False
    assert data["optimal_steps"] == 33  # the bar_gate layout's geometric minimum (see its TOML)
    assert data["optimal_path_length"] == pytest.approx(656.23, abs=0.01)
    assert [c["episode"] for c in data["checkpoints"]] == [2, 4]
    assert data["final"]["greedy_success"] == summary["final"]["greedy_success"]
    for key in ("greedy_aided_success", "greedy_success", "epsilon_success", "greedy_aided_steps"):
        assert key in data["final"]
    names = sorted(p.name for p in (out / "agents").iterdir())
    assert names == ["seed_000_master.npz", "seed_000_slave.npz", "seed_001_master.npz", "seed_001_slave.npz"]
    for seed, (master, slave) in trained.items():
        loaded_m = load_agent(out / "agents" / f"seed_{seed:03d}_master.npz")
        loaded_s = load_agent(out / "agents" / f"seed_{seed:03d}_slave.npz")
        assert loaded_m.kind == "rvq" and loaded_m.commands.n == 4 and loaded_s.commands.n == 8
        assert loaded_s.observation_space.shape == (5,)  # position, the master relative to it, the bar length
        assert same_arrays(arrays(loaded_m), arrays(master)) and same_arrays(arrays(loaded_s), arrays(slave))


def test_saved_team_replays_its_final_greedy_evaluation(bar_folder):
    out, _, trained = bar_folder
    header, cps = read_csv(out / "checkpoints.csv")
    col = {k: i for i, k in enumerate(header)}
    for seed, (master, slave) in trained.items():
        # the trained agents' own greedy policy is the plain one; the aided replay matches the aided evaluation
        trace, stats, _ = greedy_team_trace(out, seed, unstick=True)
        for agent in (master, slave):
            agent.config = dataclasses.replace(agent.config, greedy_unstick=True)
        env = CFG.env.make()
        env.reset(seed=0)
        mine: list = []
        live = run_trial(env, master, slave, mode="greedy", max_cycles=CFG.env.max_cycles, trace=mine)
        for agent in (master, slave):
            agent.config = dataclasses.replace(agent.config, greedy_unstick=False)
        assert stats == live and trace == mine
        final = [r for r in cps if int(r[col["seed"]]) == seed][-1]
        assert float(final[col["greedy_aided_success"]]) == float(stats.success)
        # by default the replay is the policy as learned, the final plain greedy evaluation
        _, plain, _ = greedy_team_trace(out, seed)
        assert float(final[col["greedy_success"]]) == float(plain.success)
        if plain.success:
            assert float(final[col["greedy_steps"]]) == plain.steps


# --- transfer ------------------------------------------------------------------------------


def strict_json(path):
    return json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in {path.name}"))


def test_transfer_zero_shot_fine_tuned_and_fresh(bar_folder, tmp_path):
    folder, _, _ = bar_folder
    summary = transfer.run(folder, 1.5, 2, tmp_path, workers=1, progress=False)
    data = strict_json(tmp_path / "transfer.json")
    assert data["summary"] == json.loads(json.dumps(summary))
    assert (summary["bar_scale"], summary["fine_tune_trials"], summary["seeds"]) == (1.5, 2, 2)
    for part in ("zero_shot", *transfer.PARTS):
        assert {"greedy_success", "epsilon_success", "greedy_steps"} <= set(summary[part]), part
        assert 0.0 <= summary[part]["greedy_success"] <= 1.0
    rows = data["seeds"]
    assert [r["seed"] for r in rows] == [0, 1]
    for r in rows:
        for part in transfer.PARTS:
            assert len(r[f"{part}_steps_per_trial"]) == 2 and all(1 <= s <= 120 for s in r[f"{part}_steps_per_trial"])
    assert summary["zero_shot"]["greedy_success"] == np.mean([r["zero_shot"]["greedy_success"] for r in rows])
    for part in transfer.PARTS:
        last10 = [np.mean(r[f"{part}_steps_per_trial"]) for r in rows]
        assert summary[part]["steps_per_trial_last10"]["median"] == pytest.approx(np.median(last10))


def test_transfer_fine_tunes_the_same_team_again_with_its_master_frozen(bar_folder, tmp_path):
    folder, _, _ = bar_folder
    transfer.run(folder, 1.5, 3, tmp_path, workers=1, progress=False)
    row = strict_json(tmp_path / "transfer.json")["seeds"][0]
    cfg = from_mapping(BarConfig, load_toml(folder / "config.toml"))
    long_cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, bar_scale=1.5), trials=3, eval_every=3,
                                   freeze_master=True)
    master, slave, _ = transfer._trained_team(folder, cfg, 0)
    before = master.q.copy()
    run, master, _ = bar_seed.train_team(long_cfg, 0, master=master, slave=slave)
    assert row["fine_tuned_frozen_steps_per_trial"] == run.episodes["steps"].tolist()
    assert np.array_equal(master.q, before)  # the frozen master learnt nothing


def test_transfer_zero_shot_only_at_the_same_scale_replays_training(bar_folder, tmp_path):
    folder, _, _ = bar_folder
    summary = transfer.run(folder, 1.0, 0, tmp_path, workers=1, progress=False)
    assert "fine_tuned" not in summary and "fresh" not in summary
    rows = strict_json(tmp_path / "transfer.json")["seeds"]
    assert all(set(r) == {"seed", "zero_shot"} for r in rows)
    header, cps = read_csv(folder / "checkpoints.csv")
    col = {k: i for i, k in enumerate(header)}
    for r in rows:
        final = [c for c in cps if int(c[col["seed"]]) == r["seed"]][-1]
        # the same agents on the same bar: the greedy evaluation at the end of training
        assert r["zero_shot"]["greedy_success"] == float(final[col["greedy_success"]])


def test_transfer_needs_trained_agents(bar_folder, tmp_path):
    with pytest.raises(CheckpointError, match="rvq train bar"):
        transfer.run(tmp_path, 1.5, 0, tmp_path / "out", workers=1, progress=False)
    folder, _, _ = bar_folder
    (tmp_path / "config.toml").write_text((folder / "config.toml").read_text())
    (tmp_path / "agents").mkdir()
    with pytest.raises(CheckpointError, match="not the output folder"):
        transfer.run(tmp_path, 1.5, 0, tmp_path / "out", workers=1, progress=False)


def test_transfer_on_a_navigation_run_says_it_is_not_a_bar_run(tmp_path):
    from rvq.experiments import navigation

    folder = tmp_path / "nav"
    navigation.run(navigation.NavigationConfig(agent="q4", seeds=1, episodes=2, eval_every=1, eval_epsilon_episodes=1),
                   folder, workers=1, engine="reference", progress=False)
    assert (folder / "config.toml").is_file() and any((folder / "agents").iterdir())
    with pytest.raises(CheckpointError, match=r"is a navigation run, not a bar run: transfer needs the output folder "
                                              r"of 'rvq train bar'"):
        transfer.run(folder, 1.5, 0, tmp_path / "out", workers=1, progress=False)
