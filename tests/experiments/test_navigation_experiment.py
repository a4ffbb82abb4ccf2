"""The single-robot experiment (Section IV.A-B): training loop, seeds, summaries, output folder."""

import csv
import json
import math

import numpy as np
import pytest

from rvq.agents import RVQAgent, load_agent
from rvq.config import from_mapping, load_toml
from rvq.experiments import navigation
from rvq.experiments.navigation import NavigationConfig, greedy_trace
from rvq.report.summary import summarise
from rvq.runs import navigation as seed_run
from rvq.runs.episodes import SeedRun
from rvq.runs.navigation import train_seed

EPISODE_COLUMNS = ["seed", "episode", "steps", "return", "success", "path_length", "bumps"]
CHECKPOINT_KEYS = ["episode", "greedy_success", "greedy_steps", "greedy_path_length", "greedy_path_ratio",
                   "greedy_aided_success", "greedy_aided_steps", "greedy_aided_path_length",
                   "greedy_aided_path_ratio", "epsilon_success", "epsilon_steps"]


def config(**values) -> NavigationConfig:
    data = {"agent": "rvq", "seeds": 2, "episodes": 30, "eval_every": 10, "eval_epsilon_episodes": 3,
            "env": {"max_episode_steps": 150, "heading_noise": 0.05}}
    for key, value in values.items():
        if isinstance(value, dict):
            data[key] = {**data.get(key, {}), **value}
        else:
            data[key] = value
    return from_mapping(NavigationConfig, data)


CFG = config()


def same(a, b) -> bool:
    """Equality of nested dicts / lists / arrays / floats in which NaN equals NaN."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def agent_arrays(agent) -> dict:
    return {k: v.copy() for k, v in agent.arrays().items()}


def read_csv(path):
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


# --- one seed --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def seed0(tmp_path_factory):
    """train_seed(CFG, 0), saving its agent, plus the trained agent object itself."""
    made = []
    original = seed_run.make_agent

    def capture(*args, **kwargs):
        made.append(original(*args, **kwargs))
        return made[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(seed_run, "make_agent", capture)
        run = train_seed(CFG, 0, tmp_path_factory.mktemp("seed0"))
    assert len(made) == 1
    return run, made[0]


def test_train_seed_is_deterministic(seed0, tmp_path):
    first, first_agent = seed0
    again = train_seed(CFG, 0, tmp_path)
    assert first.episodes.keys() == again.episodes.keys()
    for key in first.episodes:
        assert same(first.episodes[key], again.episodes[key]), key
    assert same(first.checkpoints, again.checkpoints)
    assert first.first_success == again.first_success
    assert same(agent_arrays(load_agent(again.agent_path)), agent_arrays(first_agent))


def test_seed_run_shape_and_checkpoints(seed0):
    run, _ = seed0
    assert run.seed == 0
    assert {k: v.shape for k, v in run.episodes.items()} == {k: (30,) for k in
                                                             ("steps", "return", "success", "path_length", "bumps")}
    assert run.episodes["steps"].dtype == np.int64 and run.episodes["success"].dtype == np.bool_
    assert np.all((run.episodes["steps"] >= 1) & (run.episodes["steps"] <= 150))
    # an episode that did not reach the goal ran to the truncation
    assert np.all(run.episodes["steps"][~run.episodes["success"]] == 150)
    assert [c["episode"] for c in run.checkpoints] == [10, 20, 30]
    for c in run.checkpoints:
        assert list(c) == CHECKPOINT_KEYS
        for label in ("greedy_aided", "greedy"):
            assert c[f"{label}_success"] in (0.0, 1.0)
            assert math.isnan(c[f"{label}_steps"]) == (c[f"{label}_success"] == 0.0)
        assert 0.0 <= c["epsilon_success"] <= 1.0
    expected_first = int(np.argmax(run.episodes["success"])) + 1 if run.episodes["success"].any() else None
    assert run.first_success == expected_first


def test_different_seeds_differ(folders):
    one, _, _ = folders
    _, rows = read_csv(one / "episodes.csv")
    returns = {seed: [float(r[3]) for r in rows if r[0] == str(seed)] for seed in (0, 1)}
    assert returns[0] != returns[1]
    short = {"episodes": 3, "eval_every": 3, "eval_epsilon_episodes": 1}
    base0, base7 = train_seed(config(**short), 0), train_seed(config(base_seed=7, **short), 0)
    assert not np.array_equal(base0.episodes["return"], base7.episodes["return"])


def test_evaluations_do_not_perturb_training():
    # evaluation has its own environment and random stream: the checkpoint schedule leaves training alone
    dense = train_seed(config(episodes=6, eval_every=2, eval_epsilon_episodes=2), 0)
    sparse = train_seed(config(episodes=6, eval_every=6, eval_epsilon_episodes=2), 0)
    assert [c["episode"] for c in dense.checkpoints] == [2, 4, 6]
    assert [c["episode"] for c in sparse.checkpoints] == [6]
    for key in dense.episodes:
        assert np.array_equal(dense.episodes[key], sparse.episodes[key]), key
    assert dense.checkpoints[-1].keys() == sparse.checkpoints[-1].keys()
    for key in dense.checkpoints[-1]:
        if not key.startswith("epsilon"):  # the epsilon policy's stream was drawn from twice before
            assert same(dense.checkpoints[-1][key], sparse.checkpoints[-1][key]), key


def test_checkpoint_schedule():
    assert config(episodes=30, eval_every=10).checkpoints == [10, 20, 30]
    assert config(episodes=25, eval_every=10).checkpoints == [10, 20, 25]
    assert config(episodes=5, eval_every=10).checkpoints == [5]


# --- the output folder -------------------------------------------------------------------


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    one, two = tmp_path_factory.mktemp("nav_w1"), tmp_path_factory.mktemp("nav_w2")
    summary = navigation.run(CFG, one, workers=1, engine="reference", progress=False)
    navigation.run(CFG, two, workers=2, engine="reference", progress=False)
    return one, two, summary


def test_results_do_not_depend_on_the_number_of_processes(folders):
    one, two, _ = folders
    for name in ("summary.json", "episodes.csv", "checkpoints.csv", "config.toml"):
        assert (one / name).read_text() == (two / name).read_text(), name
    for seed in range(CFG.seeds):
        a = load_agent(one / "agents" / f"seed_{seed:03d}.npz")
        b = load_agent(two / "agents" / f"seed_{seed:03d}.npz")
        assert same(agent_arrays(a), agent_arrays(b))


def test_config_toml_round_trips(folders):
    one, _, _ = folders
    assert from_mapping(NavigationConfig, load_toml(one / "config.toml")) == CFG


def test_episodes_csv(folders, seed0):
    one, _, _ = folders
    header, rows = read_csv(one / "episodes.csv")
    assert header == EPISODE_COLUMNS
    assert len(rows) == CFG.seeds * CFG.episodes
    assert [(int(r[0]), int(r[1])) for r in rows] == [(s, e) for s in range(CFG.seeds) for e in range(1, 31)]
    run0, _ = seed0
    mine = [r for r in rows if r[0] == "0"]
    assert [int(r[2]) for r in mine] == run0.episodes["steps"].tolist()
    assert [int(r[4]) for r in mine] == run0.episodes["success"].astype(int).tolist()
    assert [int(r[6]) for r in mine] == run0.episodes["bumps"].tolist()
    assert np.allclose([float(r[3]) for r in mine], run0.episodes["return"], rtol=0, atol=1e-12)


def test_checkpoints_csv_agrees_with_the_summary(folders):
    one, _, summary = folders
    header, rows = read_csv(one / "checkpoints.csv")
    assert header == ["seed", *CHECKPOINT_KEYS]
    assert len(rows) == CFG.seeds * len(CFG.checkpoints)
    col = {name: i for i, name in enumerate(header)}
    for cp in summary["checkpoints"]:
        at = [r for r in rows if int(r[col["episode"]]) == cp["episode"]]
        assert len(at) == CFG.seeds
        for key in ("greedy_aided_success", "greedy_success", "epsilon_success"):
            assert cp[key] == pytest.approx(np.mean([float(r[col[key]]) for r in at]))
        steps = [float(r[col["greedy_steps"]]) for r in at if r[col["greedy_steps"]] != ""]
        assert cp["greedy_steps"]["n"] == len(steps)


def test_summary_json(folders):
    one, _, returned = folders
    summary = json.loads((one / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    for key in ("experiment", "agent", "seeds", "episodes", "base_seed", "optimal_path_length", "optimal_steps",
                "first_success_median", "first_success", "never_succeeded", "training_steps_total_median",
                "final", "checkpoints"):
        assert key in summary, key
    assert (summary["experiment"], summary["agent"], summary["seeds"], summary["episodes"]) == ("navigation", "rvq", 2, 30)
    # the default layout's shortest path: 773.85 long, at least 39 steps of 20 (see its TOML)
    assert summary["optimal_path_length"] == pytest.approx(773.85, abs=0.01)
    assert summary["optimal_steps"] == 39
    assert [c["episode"] for c in summary["checkpoints"]] == [10, 20, 30]
    assert summary["final"] == summary["checkpoints"][-1]
    for cp in summary["checkpoints"]:
        for key in ("greedy_aided_success", "greedy_success", "epsilon_success"):
            assert 0.0 <= cp[key] <= 1.0
        assert set(cp["greedy_steps"]) == {"median", "q25", "q75", "n"}
    # consistent with episodes.csv
    header, rows = read_csv(one / "episodes.csv")
    firsts, totals = [], []
    for seed in range(2):
        mine = [r for r in rows if r[0] == str(seed)]
        wins = [int(r[1]) for r in mine if r[4] == "1"]
        firsts.append(wins[0] if wins else None)
        totals.append(sum(int(r[2]) for r in mine))
    assert summary["first_success"] == firsts
    assert summary["never_succeeded"] == sum(f is None for f in firsts)
    assert summary["training_steps_total_median"] == pytest.approx(np.median(totals))
    assert returned["first_success_median"] == summary["first_success_median"]


def test_saved_agents_act_like_the_trained_ones(folders, seed0):
    one, _, _ = folders
    _, trained = seed0
    loaded = load_agent(one / "agents" / "seed_000.npz")
    assert type(loaded) is RVQAgent and loaded.config == trained.config
    assert same(agent_arrays(loaded), agent_arrays(trained))
    rng = np.random.default_rng(3)
    for obs in rng.uniform(-1, 1, size=(200, 2)).astype(np.float32):
        loaded.reset()
        trained.reset()
        assert np.array_equal(loaded.greedy(obs), trained.greedy(obs))


# --- summaries over seeds -----------------------------------------------------------------


def hand_run(seed, first, greedy_steps, greedy_success, steps_total=10):
    steps = np.full(2, steps_total // 2, dtype=np.int64)
    cps = [{"episode": e, "greedy_aided_success": s, "greedy_success": 0.0, "epsilon_success": 0.5,
            "greedy_steps": g} for e, g, s in zip((10, 20), greedy_steps, greedy_success)]
    return SeedRun(seed, {"steps": steps}, cps, first)


def test_summarise_medians_iqrs_and_rates():
    cfg = config(seeds=4, episodes=20, eval_every=10)
    runs = [hand_run(0, 3, (40.0, 40.0), (1.0, 1.0), 10), hand_run(1, None, (math.nan, 50.0), (0.0, 1.0), 20),
            hand_run(2, 12, (60.0, 60.0), (1.0, 1.0), 30), hand_run(3, 7, (100.0, math.nan), (1.0, 0.0), 100)]
    s = summarise(cfg, runs, 700.0, 35, "navigation")
    first, final = s["checkpoints"]
    assert first["episode"] == 10 and final["episode"] == 20 and s["final"] == final
    # NaN (a failed seed) is left out of the spread: 40, 60, 100
    assert first["greedy_steps"] == {"median": 60.0, "q25": 50.0, "q75": 80.0, "n": 3}
    # 40, 50, 60: linear quartiles
    assert final["greedy_steps"] == {"median": 50.0, "q25": 45.0, "q75": 55.0, "n": 3}
    assert first["greedy_aided_success"] == 0.75 and final["greedy_aided_success"] == 0.75
    assert first["greedy_success"] == 0.0 and first["epsilon_success"] == 0.5
    assert "greedy_path_ratio" not in first  # only the metrics the seeds reported
    # first successes 3, never, 12, 7: the never counts as infinitely late -> median of (3, 7, 12, inf)
    assert s["first_success"] == [3, None, 12, 7]
    assert s["first_success_median"] == 9.5
    assert s["never_succeeded"] == 1
    assert s["training_steps_total_median"] == 25.0
    assert (s["optimal_path_length"], s["optimal_steps"], s["seeds"], s["episodes"]) == (700.0, 35, 4, 20)
    json.dumps(s, allow_nan=False)  # no NaN left: what --json prints is what summary.json holds


def test_summarise_all_failed_checkpoint_is_null():
    cfg = config(seeds=2, episodes=20, eval_every=10)
    runs = [hand_run(0, None, (math.nan, math.nan), (0.0, 0.0)), hand_run(1, None, (math.nan, math.nan), (0.0, 0.0))]
    s = summarise(cfg, runs, 700.0, 35, "navigation")
    assert s["final"]["greedy_steps"] == {"median": None, "q25": None, "q75": None, "n": 0}
    assert s["final"]["greedy_success"] == 0.0
    assert s["first_success_median"] is None and s["never_succeeded"] == 2


@pytest.mark.parametrize("firsts, median", [
    ([5, None, 12], 12.0),           # one late seed of three: the middle one is finite
    ([5, 9, 12, 20, None], 12.0),
    ([4, 8], 6.0),
    ([5, None, None], None),         # more than half never succeeded
    ([None, None, None, 1, 2], None),
    ([None], None),
])
def test_median_first_success(firsts, median):
    cfg = config(seeds=len(firsts), episodes=20, eval_every=20)
    runs = [SeedRun(i, {"steps": np.ones(20, dtype=np.int64)},
                    [{"episode": 20, "greedy_success": 0.0, "greedy_steps": math.nan}], f)
            for i, f in enumerate(firsts)]
    assert summarise(cfg, runs, 1.0, 1, "navigation")["first_success_median"] == median


# --- learning happens ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def learnt(tmp_path_factory):
    cfg = from_mapping(NavigationConfig, {
        "agent": "q4", "seeds": 1, "episodes": 100, "eval_every": 50, "eval_epsilon_episodes": 2,
        "env": {"layout": "empty", "max_episode_steps": 150}, "q": {"q_features": "fcmac"}})
    out = tmp_path_factory.mktemp("learnt")
    summary = navigation.run(cfg, out, workers=1, engine="reference", progress=False)
    return cfg, out, summary


def test_q4_learns_the_empty_field(learnt):
    cfg, out, summary = learnt
    final = summary["final"]
    assert final["episode"] == 100
    assert final["greedy_success"] == 1.0
    # the straight run is 740 long: 37 steps of 20; the learnt greedy path is (near) straight
    assert summary["optimal_steps"] == 37
    assert 37 <= final["greedy_steps"]["median"] <= 42
    assert summary["first_success_median"] is not None and summary["first_success_median"] <= 60
    header, rows = read_csv(out / "episodes.csv")
    steps = np.array([int(r[2]) for r in rows])
    assert steps[:10].mean() > 100          # untrained: mostly truncated at 150
    assert steps[-10:].mean() < 0.5 * steps[:10].mean()
    assert steps[-10:].mean() < 60


def test_saved_agent_replays_the_final_greedy_evaluation(learnt):
    cfg, out, summary = learnt
    trace, success, steps, loaded_cfg = greedy_trace(out, 0)
    assert loaded_cfg == cfg
    assert success and steps == summary["final"]["greedy_steps"]["median"]
    assert len(trace) == steps + 1
    x, y = trace[-1]
    assert 800 <= x <= 870 and 200 <= y <= 300  # ends in the goal region


# --- the Q-first remedy -------------------------------------------------------------------


def test_q_first_episodes_freeze_the_units_and_use_command_centres(monkeypatch):
    n_first = 4
    cfg = config(seeds=1, episodes=n_first + 3, eval_every=n_first + 3, eval_epsilon_episodes=1, q_first_episodes=n_first,
                 env={"max_episode_steps": 60, "heading_noise": 0.0})
    calls = []
    original_act = RVQAgent.act

    def act(self, obs):
        frozen_units = (np.all(self.srrv_mu == 0.0) and np.all(self.srrv_v == self.config.v_init)
                        and np.all(self.srrv_r_max == -np.inf))
        action = original_act(self, obs)
        centre = any(np.array_equal(action, c.astype(np.float32)) for c in self.commands.centres)
        calls.append((self.learn_units, frozen_units, centre, bool(np.any(self.q != self.config.q_init))))
        return action

    monkeypatch.setattr(RVQAgent, "act", act)
    run = train_seed(cfg, 0)
    steps = run.episodes["steps"]
    q_only = [c for c in calls if not c[0]]
    both = [c for c in calls if c[0]]
    assert len(q_only) == steps[:n_first].sum()          # exactly the first n_first episodes
    assert len(both) == steps[n_first:].sum()
    assert all(frozen for _, frozen, _, _ in q_only)     # the SRRV tables never changed
    assert all(centre for _, _, centre, _ in q_only)     # every action a command centre
    assert q_only[-1][3]                                 # while Q did learn
    assert not all(centre for _, _, centre, _ in both)   # afterwards the units refine the commands
    assert not both[-1][1]                               # and their tables move


def test_without_q_first_the_units_learn_from_the_start(monkeypatch):
    cfg = config(seeds=1, episodes=1, eval_every=1, eval_epsilon_episodes=1, env={"max_episode_steps": 30})
    centres = []
    original_act = RVQAgent.act

    def act(self, obs):
        action = original_act(self, obs)
        centres.append(any(np.array_equal(action, c.astype(np.float32)) for c in self.commands.centres))
        return action

    monkeypatch.setattr(RVQAgent, "act", act)
    train_seed(cfg, 0)
    assert not all(centres)


# --- learning curves -----------------------------------------------------------------------


@pytest.mark.parametrize("window, first_x, points", [(10, 10, 21), (1, 1, 30), (50, 1, 30)])
def test_learning_curve_x_is_the_episode(folders, tmp_path, monkeypatch, window, first_x, points):
    from rvq.report import plots

    one, _, _ = folders
    plt = plots._pyplot()
    figures = []
    monkeypatch.setattr(plt, "close", figures.append)
    plots.learning_curves([one], tmp_path / "curves.png", window=window)
    (fig,) = figures
    x = fig.axes[0].lines[0].get_xdata()
    # a 10-episode mean is drawn at its window's last episode; a run shorter than the window unsmoothed
    assert len(x) == points and x[0] == first_x and x[-1] == 30
    checkpoints = fig.axes[1].lines[0].get_xdata()
    assert list(checkpoints) == [10, 20, 30]
    plt.close(fig)


def test_rvq_navigates_on_the_finer_grid_and_the_literal_rows_keep_the_papers_table():
    """RVQ's 9 x 5 cells stall at the box's corner; the paper's literal rows stay on its 9 x 5 table."""
    from rvq.experiments.reproduce import QUICK, navigation_runs

    default = NavigationConfig()
    assert default.rvq.grid == navigation.RVQ_GRID == (15, 9)
    assert default.rvq.record_step == navigation.RVQ_RECORD_STEP == 0.2
    assert default.srv.grid == default.q.grid == (9, 5)
    runs = navigation_runs(QUICK)
    for name in ("rvq-paper", "rvq-paper, Q only if moved", "rvq-paper, Q first"):
        literal = from_mapping(NavigationConfig, runs[name]).rvq
        assert (literal.grid, literal.record_step) == ((9, 5), 1.0), name
    assert from_mapping(NavigationConfig, runs["rvq"]).rvq.grid == (15, 9)
