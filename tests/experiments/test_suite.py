"""``rvq suite`` and the step budgets beneath it: exact budgets, a table equal to its runs, resume, bad input."""

import csv
import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

from rvq.cli.main import main
from rvq.experiments import gym_task, suite
from rvq.stats import iqm


class Walk(gym.Env):
    """Ten steps an episode, reward 1 a step: what a step budget does is plain to count."""

    observation_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1, np.float32), {}

    def step(self, action):
        return np.zeros(1, np.float32), 1.0, False, False, {}


if "rvqtest/Walk-v0" not in gym.registry:
    gym.register("rvqtest/Walk-v0", entry_point=Walk, max_episode_steps=10)


def test_a_step_budget_trains_exactly_that_many_steps_and_evaluates_between_episodes(tmp_path):
    cfg = gym_task.GymTaskConfig(env_id="rvqtest/Walk-v0", agent="q", seeds=2, steps=25, eval_every_steps=4,
                                 eval_episodes=1, warmup_episodes=1, derive=("gamma",))
    assert cfg.checkpoints == [4, 8, 12, 16, 20, 24, 25]
    summary = gym_task.run(cfg, tmp_path / "run", workers=1, engine="reference", progress=False)
    with (tmp_path / "run" / "episodes.csv").open() as fh:
        episodes = list(csv.DictReader(fh))
    # 10 + 10, then the third episode cut at the budget: 5 steps (return 5)
    for seed in ("0", "1"):
        assert [int(r["steps"]) for r in episodes if r["seed"] == seed] == [10, 10, 5]
        assert [float(r["return"]) for r in episodes if r["seed"] == seed] == [10.0, 10.0, 5.0]
    with (tmp_path / "run" / "checkpoints.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["seed"] == "0"]
    # marks 4 and 8 are passed by the first episode, 12-20 by the second: each gets that episode's evaluation
    assert [int(r["env_steps"]) for r in rows] == [10, 10, 20, 20, 20, 25, 25]
    assert [int(r["episode"]) for r in rows] == [1, 1, 2, 2, 2, 3, 3]
    assert summary["steps"] == 25 and summary["episodes_completed"] == [3, 3] and summary["episodes"] == 3
    assert summary["training_steps_total_median"] == 25.0
    assert [c["env_steps"] for c in summary["checkpoints"]] == [10, 10, 20, 20, 20, 25, 25]
    assert summary["final"]["greedy_return"]["median"] == 10.0  # a greedy episode is the env's 10 steps


def test_bad_step_budgets_are_one_line_errors(capsys):
    assert main(["train", "gym:rvqtest/Walk-v0", "--set", "steps=-1", "--no-progress"]) == 2
    assert main(["train", "gym:rvqtest/Walk-v0", "--set", "steps=10", "--set", "eval_every_steps=0",
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["rvq: error: steps must be non-negative (0: count episodes), got -1",
                   "rvq: error: eval_every_steps must be at least 1, got 0"]


QUICK_CONFIG = suite.quick(suite.SuiteConfig(seeds=2))
task_of = {t.env_id: t for t in QUICK_CONFIG.tasks}
QUICK = ["suite", "--quick", "--agents", "rvq,srv,q", "--engine", "auto", "--workers", "1", "--no-progress"]


@pytest.fixture(scope="module")
def quick_suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite") / "out"
    assert main([*QUICK, "--out", str(out)]) == 0
    return out


def test_the_quick_suite_table_is_its_runs_summaries(quick_suite):
    table = json.loads((quick_suite / "suite.json").read_text())["rows"]
    assert [(r["task"], r["agent"]) for r in table] == [(t.env_id, a) for t in suite.DEFAULT_TASKS
                                                        for a in ("rvq", "srv", "q")]
    assert {r["task"] for r in table if r["held_out"]} == {"rvq/PointMassObstacle-v0"}
    budgets = {t.env_id: 2000 if t.env_id == "MountainCarContinuous-v0" else 1000 for t in suite.DEFAULT_TASKS}
    for r in table:
        folder = quick_suite / r["task"].replace("/", "-") / r["agent"]
        summary = json.loads((folder / "summary.json").read_text())
        returns = summary["final_per_seed"]["greedy_return"]
        assert r["seeds"] == summary["seeds"] == len(returns) == 2
        assert r["return_median"] == summary["final"]["greedy_return"]["median"] == pytest.approx(np.median(returns))
        assert r["return_iqm"] == pytest.approx(iqm(np.array(returns)))
        assert r["return_worst"] == min(returns)
        assert r["return_iqm_ci_low"] <= r["return_iqm"] <= r["return_iqm_ci_high"]
        assert r["env_steps"] == summary["steps"] == budgets[r["task"]]
        with (folder / "episodes.csv").open() as fh:
            episodes = list(csv.DictReader(fh))
        steps = [sum(int(e["steps"]) for e in episodes if e["seed"] == s) for s in ("0", "1")]
        assert steps == [budgets[r["task"]]] * 2  # every agent, every seed: the task's budget exactly
        threshold = gym.spec(r["task"]).reward_threshold
        if threshold is None:  # Pendulum, the reacher: no threshold, no count of seeds past it
            assert r["seeds_at_threshold"] is None
        else:
            assert r["seeds_at_threshold"] == sum(v >= threshold for v in returns)
        assert r["greedy_success"] == summary["final"].get("greedy_success")
        assert r["random_return"] == pytest.approx(np.mean(suite.random_returns(QUICK_CONFIG, task_of[r["task"]])))
        assert r["normalised_iqm"] is None  # no SAC in this suite: nothing to normalise by
    with (quick_suite / "suite.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [float(c["return_median"]) for c in rows] == [r["return_median"] for r in table]
    text = (quick_suite / "suite.md").read_text()
    for r in table:
        assert f"| {r['task']} | {r['agent']} | 2 | {r['env_steps']} | {r['return_median']:.1f} |" in text
    tuned, held = text.split("Held-out tasks")
    assert "| rvq/PointMassObstacle-v0 |" in held and "| rvq/PointMassObstacle-v0 |" not in tuned
    assert "rvq train gym:Pendulum-v1 --agent srv --seeds 2 --base-seed 0 --set steps=1000" in text
    assert f"--out {quick_suite}/MountainCarContinuous-v0/q" in text
    assert (quick_suite / "returns.png").stat().st_size > 0 and (quick_suite / "final_returns.png").stat().st_size > 0
    compared = json.loads((quick_suite / "suite.json").read_text())["comparisons"]
    assert [(c["task"], c["against"]) for c in compared] == [(t.env_id, a) for t in suite.DEFAULT_TASKS for a in ("q", "srv")]
    assert {c["verdict"] for c in compared} == {"too few seeds to judge"}  # 2 seeds a side: no interval


def test_a_second_suite_keeps_the_complete_runs_and_refuses_other_budgets(quick_suite, capsys):
    before = {p: p.stat().st_mtime_ns for p in quick_suite.glob("*/*/summary.json")}
    table = (quick_suite / "suite.json").read_text()
    assert main([*QUICK, "--out", str(quick_suite)]) == 0
    assert capsys.readouterr().err.count("kept the complete run") == 3 * len(suite.DEFAULT_TASKS)
    assert {p: p.stat().st_mtime_ns for p in quick_suite.glob("*/*/summary.json")} == before
    assert (quick_suite / "suite.json").read_text() == table
    assert main([*QUICK, "--seeds", "1", "--out", str(quick_suite)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds a run of another configuration" in err[0] and "--replace-changed" in err[0]


def test_a_setting_of_one_agent_retrains_that_agents_runs_only(quick_suite, tmp_path, capsys):
    out = tmp_path / "suite"
    shutil.copytree(quick_suite, out)
    before = {p: p.stat().st_mtime_ns for p in out.glob("*/*/summary.json")}
    changed = [*QUICK, "--set", "rvq.mean_offset_rate=0.25", "--out", str(out)]
    assert main(changed) == 2  # the rvq runs of the old setting are not this suite's: nothing is lost
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "/rvq holds a run of another configuration" in err[-1]
    assert main([*changed, "--replace-changed"]) == 0
    assert capsys.readouterr().err.count("kept the complete run") == 2 * len(suite.DEFAULT_TASKS)  # srv and q
    after = {p: p.stat().st_mtime_ns for p in out.glob("*/*/summary.json")}
    assert {p for p in after if after[p] != before[p]} == set(out.glob("*/rvq/summary.json"))
    assert all("mean_offset_rate = 0.25" in p.read_text() for p in out.glob("*/rvq/config.toml"))


def test_a_run_recorded_before_a_key_existed_is_not_kept_as_a_run_of_its_default(quick_suite, tmp_path, capsys):
    out = tmp_path / "suite"
    shutil.copytree(quick_suite, out)
    old = out / "Pendulum-v1" / "q" / "config.toml"
    lines = old.read_text().splitlines(keepends=True)
    old.write_text("".join(line for line in lines if not line.startswith("command_centres")))
    assert main([*QUICK, "--out", str(out)]) == 2  # read back, it would equal today's config: the key says otherwise
    err = capsys.readouterr().err.strip().splitlines()
    assert "Pendulum-v1/q holds a run of another configuration" in err[-1]
    assert sum("another configuration" in line for line in err) == 1  # the rvq and srv runs before it were kept


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "0"], "--seeds must be at least 1, got 0"),
    (["--agents", "rvq,dqn"], "--agents: unknown agent 'dqn' (known: rvq, srv, q, sac)"),
    (["--agents", "q,q"], "--agents must name each agent once, got 'q,q'"),
    (["--workers", "-1"], "--workers must be non-negative (0: every core), got -1"),
])
def test_bad_suite_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    assert main(["suite", "--quick", "--out", str(tmp_path / "s"), *argv]) == 2
    assert capsys.readouterr().err.strip() == f"rvq: error: {message}"
    assert not (tmp_path / "s").exists()


def test_a_suite_never_writes_into_a_folder_of_other_files(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["suite", "--quick", "--out", str(tmp_path)]) == 2
    assert "holds 'notes.txt', which rvq suite does not write" in capsys.readouterr().err
    assert main(["suite", "--quick", "--out", str(tmp_path / "notes.txt")]) == 2


def test_sac_without_the_extra_is_the_extras_one_line_error(tmp_path, capsys):
    try:
        import stable_baselines3  # noqa: F401
        pytest.skip("the baselines extra is installed")
    except ImportError:
        pass
    assert main(["suite", "--quick", "--agents", "rvq,sac", "--out", str(tmp_path / "s")]) == 2
    assert "deep baselines need the extra" in capsys.readouterr().err


def test_a_step_budget_on_fixed_length_episodes_trains_what_an_episode_count_does(tmp_path):
    # Pendulum's episodes are all 200 steps: 600 steps are 3 episodes, whatever the evaluation schedule
    base = {"env_id": "Pendulum-v1", "agent": "rvq", "seeds": 1, "eval_episodes": 1, "warmup_episodes": 1}
    by_episodes = gym_task.GymTaskConfig(**base, episodes=3, eval_every=1)
    by_steps = gym_task.GymTaskConfig(**base, steps=600, eval_every_steps=600)
    for cfg, name in ((by_episodes, "e"), (by_steps, "s")):
        gym_task.run(cfg, tmp_path / name, workers=1, engine="reference", progress=False)
    assert (tmp_path / "e" / "episodes.csv").read_text() == (tmp_path / "s" / "episodes.csv").read_text()


def test_normalised_scores_put_the_random_policy_at_0_and_sacs_iqm_at_1(tmp_path):
    from rvq.report import suite as suite_report

    rows = []
    for agent, returns in (("sac", [-200.0, -150.0, -100.0, -150.0]), ("rvq", [-700.0, -400.0, -400.0, -400.0])):
        folder = tmp_path / agent
        folder.mkdir()
        summary = {"agent": agent, "seeds": 4, "final": {"greedy_return": {"median": float(np.median(returns))}},
                   "final_per_seed": {"greedy_return": returns}}
        (folder / "summary.json").write_text(json.dumps(summary))
        rows.append(suite_report.row("T", folder, None, random_return=-1150.0))
    rows.append({**rows[1], "task": "U", "agent": "rvq"})  # a task without SAC keeps no normalised score
    suite_report.normalise(rows)
    sac, rvq, alone = rows
    assert sac["return_iqm"] == -150.0 and sac["normalised_iqm"] == pytest.approx(1.0)
    # rvq's IQM -400 sits (-400 + 1150) / (-150 + 1150) = 0.75 of the way from random to SAC
    assert rvq["normalised_iqm"] == pytest.approx(0.75)
    assert rvq["normalised_ci_low"] <= 0.75 <= rvq["normalised_ci_high"]
    assert alone["normalised_iqm"] is None


def test_rvq_is_judged_against_q_and_srv_by_the_probability_that_its_seed_scores_higher(tmp_path):
    from rvq.report import suite as suite_report

    def folder(name, returns):
        path = tmp_path / name
        path.mkdir()
        summary = {"agent": name.split("-")[0], "seeds": len(returns),
                   "final": {"greedy_return": {"median": float(np.median(returns))}},
                   "final_per_seed": {"greedy_return": returns}}
        (path / "summary.json").write_text(json.dumps(summary))
        return path

    rows = [suite_report.row("T", folder("rvq", [6.0, 7.0, 8.0, 9.0, 10.0]), None),
            suite_report.row("T", folder("q", [1.0, 2.0, 3.0, 4.0, 5.0]), None),
            suite_report.row("T", folder("srv", [6.0, 7.0, 8.0, 9.0, 10.0]), None),
            suite_report.row("U", folder("rvq-u", [1.0, 2.0, 3.0, 4.0, 5.0]), None),
            suite_report.row("U", folder("q-u", [6.0, 7.0, 8.0, 9.0, 10.0]), None),
            suite_report.row("V", folder("rvq-v", [1.0, 2.0]), None),
            suite_report.row("V", folder("q-v", [3.0, 4.0]), None)]
    found = {(c["task"], c["against"]): c for c in suite_report.comparisons(rows)}
    assert sorted(found) == [("T", "q"), ("T", "srv"), ("U", "q"), ("V", "q")]  # U and V ran no srv
    # every rvq seed beats every q seed: P = 1 and so does every resample; identical seeds tie at 0.5
    assert found["T", "q"]["p_improvement"] == 1.0 and found["T", "q"]["verdict"] == "rvq higher"
    assert found["T", "srv"]["p_improvement"] == 0.5 and found["T", "srv"]["verdict"] == "no difference shown"
    assert found["U", "q"]["p_improvement"] == 0.0 and found["U", "q"]["verdict"] == "rvq lower"
    assert found["V", "q"]["verdict"] == "too few seeds to judge" and found["V", "q"]["ci_low"] is None
    text = suite_report.markdown(rows)
    assert "| T | q | 8.0 / 3.0 | 1.00 [1.00, 1.00] | rvq higher |" in text
    assert "| V | q | 1.5 / 3.5 | 0.00 | too few seeds to judge |" in text


def test_suite_settings_reach_every_run_of_their_agent_and_are_not_derived(tmp_path):
    sc = suite.SuiteConfig(seeds=1, settings=("q.trace_lambda=0.5", "q.q_init=3.0", "alpha_end=0.5"))
    cfg = suite.gym_config(sc, suite.DEFAULT_TASKS[0], "q")
    assert cfg.q.trace_lambda == 0.5 and cfg.q.q_init == 3.0 and cfg.alpha_end == 0.5
    assert "q_init" not in cfg.derive and "gamma" in cfg.derive
    assert suite.gym_config(sc, suite.DEFAULT_TASKS[0], "rvq").rvq.trace_lambda == 0.9  # the default: the setting was q's
    assert "--set q.trace_lambda=0.5 --set q.q_init=3.0" in suite.command(sc, suite.DEFAULT_TASKS[0], "q")


def test_a_wrong_suite_setting_is_one_line_before_anything_trains(tmp_path, capsys):
    assert main(["suite", "--quick", "--set", "q.nonsense=1", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rvq: error:") and "nonsense" in err[0]
    assert not (tmp_path / "s").exists()
