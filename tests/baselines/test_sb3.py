"""``rvq baseline``: Stable-Baselines3 on rvq's tasks, its outputs, and its errors.

Only ``make test-baselines`` runs these (marker ``baselines``). Nothing at module level
imports torch or stable_baselines3: the default run still collects this file.
"""

import contextlib
import csv
import io
import json
import subprocess
import sys

import pytest

from rvq.baselines.config import BarBaselineConfig, NavigationBaselineConfig, PPOConfig, SACConfig
from rvq.cli.main import main
from rvq.errors import ConfigError
from rvq.report.env_steps import from_output_folder, greedy_success_env_steps

pytestmark = pytest.mark.baselines

# Small networks and batches: these tests check the plumbing, not SB3's learning.
SMALL = {
    "sac": ["--set", "sac.net_arch=[32, 32]", "--set", "sac.batch_size=32"],
    "td3": ["--set", "td3.net_arch=[32, 32]", "--set", "td3.batch_size=32"],
    "ppo": ["--set", "ppo.net_arch=[32, 32]", "--set", "ppo.n_steps=256"],
}
NAV = ["--seeds", "2", "--steps", "2000", "--eval-every", "500", "--set", "eval_epsilon_episodes=2",
       "--set", "env.max_episode_steps=200", "--no-progress"]
BAR = ["--seeds", "1", "--steps", "1200", "--eval-every", "600", "--set", "eval_epsilon_episodes=2",
       "--set", "env.max_cycles=200", "--no-progress"]
SUMMARY_KEYS = {
    # rvq train's layout (rvq.report.summary.summarise) ...
    "experiment", "rvq_version", "agent", "seeds", "episodes", "base_seed", "optimal_path_length", "optimal_steps",
    "first_success_median", "first_success", "never_succeeded", "training_steps_total_median", "final",
    "final_per_seed", "checkpoints",
    # ... and the baseline's own fields (docs/baselines.md)
    "algo", "label", "steps", "eval_every_steps", "episodes_completed", "env_steps_to_greedy_success_095",
    "env_steps_to_greedy_success_095_held", "env_steps_to_first_greedy_success", "wall_clock_s",
    "wall_clock_s_per_seed", "versions", "determinism",
}


def call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def strict(text):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in JSON output"))


def read_csv(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module", params=["sac", "td3", "ppo"])
def nav_run(request, tmp_path_factory):
    algo = request.param
    out = tmp_path_factory.mktemp(f"baseline_nav_{algo}") / "run"
    code, stdout, stderr = call(["baseline", "navigation", "--algo", algo, *NAV, *SMALL[algo], "--out", str(out), "--json"])
    assert code == 0, stderr
    return algo, out, strict(stdout)


@pytest.fixture(scope="module")
def bar_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("baseline_bar") / "run"
    code, stdout, stderr = call(["baseline", "bar", "--algo", "ppo", *BAR, *SMALL["ppo"], "--out", str(out), "--json"])
    assert code == 0, stderr
    return out, strict(stdout)


def test_import_rvq_and_its_cli_do_not_import_torch():
    code = ("import sys, rvq, rvq.baselines, rvq.baselines.sb3, rvq.cli.baseline, rvq.cli.main;"
            "rvq.cli.main.build_parser();"
            "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def test_sb3_env_checker_passes_on_both_environments():
    import gymnasium
    from stable_baselines3.common.env_checker import check_env

    for env_id in ("rvq/Navigation-v0", "rvq/BarCarryJoint-v0"):
        env = gymnasium.make(env_id)
        for space in (env.observation_space, env.action_space):
            assert space.dtype.name == "float32" and (space.low == -1).all() and (space.high == 1).all()
        check_env(env.unwrapped, warn=True)


def test_navigation_run_writes_rvqs_layout(nav_run):
    algo, out, summary = nav_run
    for name in ("config.toml", "episodes.csv", "checkpoints.csv", "summary.json",
                 "agents/seed_000.zip", "agents/seed_001.zip", "monitor/seed_000.monitor.csv"):
        assert (out / name).is_file(), name
    assert strict((out / "summary.json").read_text()) == summary
    assert SUMMARY_KEYS <= set(summary)
    assert summary["experiment"] == "navigation" and summary["algo"] == summary["agent"] == algo
    assert summary["final_path_ratio"] == summary["final"]["greedy_path_ratio"]["median"]
    assert summary["versions"]["torch"].startswith("2.")


def test_navigation_metrics_are_in_range(nav_run):
    algo, out, summary = nav_run
    assert [c["env_steps"] for c in summary["checkpoints"]] == [500, 1000, 1500, 2000]
    assert summary["training_steps_total_median"] == 2000
    for c in summary["checkpoints"]:
        assert 0 <= c["greedy_success"] <= 1 and 0 <= c["epsilon_success"] <= 1
        ratio = c["greedy_path_ratio"]["median"]
        # the optimum is the geometric shortest path: no path that reaches the goal is shorter
        assert ratio is None or ratio >= 1
    rows = read_csv(out / "checkpoints.csv")
    for seed in ("0", "1"):
        mine = [r for r in rows if r["seed"] == seed]
        clocks = [float(r["wall_clock_s"]) for r in mine]
        episodes = [int(r["episode"]) for r in mine]
        assert clocks == sorted(clocks) and clocks[0] > 0
        assert episodes == sorted(episodes) and episodes[-1] >= 2000 // 200
    assert all(n >= summary["episodes"] for n in summary["episodes_completed"])
    episodes = read_csv(out / "episodes.csv")
    assert len(episodes) == 2 * summary["episodes"]
    for row in episodes:
        assert 1 <= int(row["steps"]) <= 200 and int(row["bumps"]) <= int(row["steps"])
        assert row["success"] in ("0", "1") and float(row["path_length"]) >= 0


def test_compare_reads_the_baseline_folder_as_its_summary(nav_run):
    _, out, summary = nav_run
    code, stdout, stderr = call(["baseline", "compare", str(out), "--json"])
    assert code == 0, stderr
    (row,) = strict(stdout)
    for key in ("env_steps_to_greedy_success_095", "env_steps_to_greedy_success_095_held",
                "env_steps_to_first_greedy_success"):
        assert row[key] == summary[key]


def test_bar_run_reports_steps_against_the_geometric_minimum(bar_run):
    out, summary = bar_run
    assert summary["experiment"] == "bar" and summary["episode_unit"] == "trial"
    assert summary["optimal_steps"] == 33
    assert [c["env_steps"] for c in summary["checkpoints"]] == [600, 1200]
    assert "final_step_ratio" in summary and "greedy_step_ratio" in summary["final"]
    assert set(read_csv(out / "episodes.csv")[0]) == {"seed", "episode", "steps", "return", "success", "violations"}
    assert (out / "agents" / "seed_000.zip").is_file()


def test_a_seed_repeats_exactly():
    from rvq.baselines import sb3

    cfg = NavigationBaselineConfig(algo="sac", seeds=1, steps=400, eval_every=200, eval_epsilon_episodes=2,
                                   sac=SACConfig(net_arch=(16,), batch_size=16))
    first, second = (sb3.train_seed(cfg, None, 0) for _ in range(2))

    def comparable(run):
        rows = [{k: v for k, v in row.items() if k != "wall_clock_s"} for row in run.checkpoints]
        return json.dumps(rows), {k: v.tolist() for k, v in run.episodes.items()}

    assert comparable(first) == comparable(second)


def test_a_missing_extra_is_a_one_line_error(monkeypatch, tmp_path):
    from rvq.baselines import sb3

    # None in sys.modules makes `import stable_baselines3` fail as if it were not installed
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    with pytest.raises(ConfigError, match=r"pip install 'rvq\[baselines\]'"):
        sb3.require_sb3()
    code, _, stderr = call(["baseline", "navigation", "--steps", "10", "--out", str(tmp_path / "run")])
    assert code == 2
    assert stderr == f"rvq: error: {sb3.MISSING_EXTRA}\n"
    assert not (tmp_path / "run").exists()


def test_an_unknown_algorithm_exits_with_code_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["baseline", "navigation", "--algo", "dqn"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'dqn'" in capsys.readouterr().err
    code, _, stderr = call(["baseline", "bar", "--set", "algo=dqn"])
    assert code == 2 and stderr.startswith("rvq: error: algo must be one of")


def test_bad_budgets_are_config_errors():
    with pytest.raises(ConfigError, match="steps must be at least 1"):
        NavigationBaselineConfig(steps=0)
    with pytest.raises(ConfigError, match="net_arch"):
        BarBaselineConfig(algo="ppo", ppo=PPOConfig(net_arch=(0,)))
    assert NavigationBaselineConfig(steps=2500, eval_every=1000).checkpoints == [1000, 2000, 2500]


def test_env_steps_to_greedy_success_definitions():
    rows = {0: [(100, False), (200, True), (300, True), (400, True)],
            1: [(100, False), (200, False), (300, True), (400, False)],
            2: [(100, False), (200, False), (300, True), (400, True)]}
    figures = greedy_success_env_steps(rows)
    assert figures["env_steps_to_first_greedy_success"] == {"median": 300.0, "per_seed": [200.0, 300.0, 300.0]}
    assert figures["env_steps_to_greedy_success_095"] == 300.0  # all three at 300
    assert figures["env_steps_to_greedy_success_095_held"] is None  # seed 1 fails again at 400
    rows[1][3] = (400, True)
    assert greedy_success_env_steps(rows)["env_steps_to_greedy_success_095_held"] == 300.0
    never = greedy_success_env_steps({0: [(100, False)], 1: [(100, False)], 2: [(100, True)]})
    assert never["env_steps_to_first_greedy_success"]["median"] is None
    assert never["env_steps_to_greedy_success_095"] is None


def test_env_steps_of_an_rvq_run_are_its_cumulative_training_steps(tmp_path):
    out = tmp_path / "q4"
    code, _, stderr = call(["train", "navigation", "--agent", "q4", "--seeds", "2", "--episodes", "20",
                            "--set", "eval_every=10", "--set", "env.max_episode_steps=100", "--engine", "reference",
                            "--workers", "1", "--no-progress", "--out", str(out)])
    assert code == 0, stderr
    steps = {s: [int(r["steps"]) for r in read_csv(out / "episodes.csv") if r["seed"] == s] for s in ("0", "1")}
    successes = {s: [float(r["greedy_success"]) == 1 for r in read_csv(out / "checkpoints.csv") if r["seed"] == s]
                 for s in ("0", "1")}
    expected = greedy_success_env_steps({int(s): [(sum(steps[s][:10]), successes[s][0]),
                                                  (sum(steps[s][:20]), successes[s][1])] for s in ("0", "1")})
    assert from_output_folder(out) == expected
    code, stdout, _ = call(["baseline", "compare", str(out)])
    assert code == 0 and stdout.startswith("| run |") and "| q4 | navigation | 2 |" in stdout


def test_greedy_traces_of_saved_baselines(nav_run, bar_run):
    from rvq.baselines import sb3

    _, nav_out, _ = nav_run
    trace, stats, cfg = sb3.greedy_trace(nav_out, seed=1)
    assert cfg.task == "navigation" and len(trace) == stats.steps + 1
    assert trace[0] == cfg.env.make().layout.start
    bar_out, _ = bar_run
    team, stats, cfg = sb3.greedy_trace(bar_out)
    assert cfg.task == "bar" and len(team) == stats.steps + 1
    assert all(len(master) == len(slave) == 2 for master, slave in team)


def test_plot_draws_rvq_and_a_baseline_on_one_chart(nav_run, tmp_path):
    algo, out, summary = nav_run
    mine = tmp_path / "q4"
    code, _, stderr = call(["train", "navigation", "--agent", "q4", "--seeds", "2", "--episodes", "20",
                            "--set", "eval_every=10", "--set", "env.max_episode_steps=100", "--engine", "reference",
                            "--workers", "1", "--no-progress", "--out", str(mine)])
    assert code == 0, stderr
    code, stdout, stderr = call(["plot", str(mine), str(out), "--out", str(tmp_path / "figs")])
    assert code == 0, stderr
    assert "rvq[baselines]" not in stderr  # SB3 is installed: no missing-extra note (the model itself is never loaded by a plot)
    for name in ("greedy_paths.png", "learning_curves.png"):
        assert (tmp_path / "figs" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    row = stdout.strip().splitlines()[3]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == f"{algo.upper()} (SB3)" and cells[8] == "2000"
    assert cells[10] == f"{summary['wall_clock_s']:.1f}"


def test_plot_draws_a_bar_baselines_team(bar_run, tmp_path):
    out, _ = bar_run
    code, stdout, stderr = call(["plot", str(out), "--out", str(tmp_path)])
    assert code == 0, stderr and "rvq[baselines]" not in stderr
    assert (tmp_path / "bar_traces.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert stdout.strip().splitlines()[2].startswith("| PPO (SB3) | 1 |")


def test_run_for_report_trains_every_algorithm_on_both_tasks(tmp_path):
    import dataclasses

    from rvq.baselines import sb3
    from rvq.config import load_toml
    from rvq.report import baselines as baselines_report
    from rvq.experiments.reproduce import QUICK

    rc = dataclasses.replace(QUICK, baseline_seeds=1, baseline_steps=300, baseline_eval_every=300, bar_max_cycles=100)
    sb3.run_for_report(tmp_path, rc, progress=False)
    found = baselines_report.find_baselines(tmp_path)
    assert {task: sorted(f.name for f in folders) for task, folders in found.items()} == {
        "navigation": ["navigation-ppo", "navigation-sac", "navigation-td3"],
        "bar": ["bar-ppo", "bar-sac", "bar-td3"]}
    for folder in found["bar"]:
        assert load_toml(folder / "config.toml")["env"]["max_cycles"] == 100
        assert strict((folder / "summary.json").read_text())["training_steps_total_median"] == 300
