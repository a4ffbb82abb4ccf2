"""SB3 on a Gymnasium task (rvq.baselines.gym), as ``rvq suite`` runs it beside rvq's agents.

Only ``make test-baselines`` runs these (marker ``baselines``); nothing here imports torch at module level.
"""

import csv
import json

import pytest

from rvq.baselines.config import SACConfig
from rvq.cli.main import main
from rvq.report.suite import row

pytestmark = pytest.mark.baselines


def test_sac_on_pendulum_has_the_folder_of_a_step_budgeted_gym_run(tmp_path):
    pytest.importorskip("stable_baselines3")
    from rvq.baselines.gym import GymBaselineConfig, run

    cfg = GymBaselineConfig(env_id="Pendulum-v1", seeds=2, steps=500, eval_every_steps=250, eval_episodes=1,
                            sac=SACConfig(net_arch=(16, 16), batch_size=16))
    summary = run(cfg, tmp_path / "sac", progress=False)
    assert summary["algo"] == "sac" and summary["experiment"] == "gym" and summary["success_rule"] is None
    assert [c["env_steps"] for c in summary["checkpoints"]] == [250, 500]
    assert summary["episodes_completed"] == [2, 2]  # Pendulum's 200-step episodes: the third is unfinished
    with (tmp_path / "sac" / "checkpoints.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["env_steps"]) for r in rows] == [250, 500, 250, 500]
    got = row("Pendulum-v1", tmp_path / "sac", None)
    per_seed = json.loads((tmp_path / "sac" / "summary.json").read_text())["final_per_seed"]["greedy_return"]
    assert got["agent"] == "SAC (SB3)" and got["env_steps"] == 500 and got["return_worst"] == min(per_seed)
    again = run(cfg, None, progress=False)  # a seed repeats on the same machine and versions
    assert again["final_per_seed"]["greedy_return"] == per_seed


def test_the_suite_runs_sac_on_the_same_budget(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "suite"
    assert main(["suite", "--quick", "--seeds", "1", "--agents", "q,sac", "--workers", "1", "--engine", "reference",
                 "--no-progress", "--out", str(out)]) == 0
    table = json.loads((out / "suite.json").read_text())["rows"]
    assert [(r["task"], r["agent"]) for r in table] == [("Pendulum-v1", "q"), ("Pendulum-v1", "SAC (SB3)"),
                                                        ("MountainCarContinuous-v0", "q"),
                                                        ("MountainCarContinuous-v0", "SAC (SB3)")]
    assert [r["env_steps"] for r in table] == [1000, 1000, 2000, 2000]
    assert main(["suite", "--quick", "--seeds", "1", "--agents", "q,sac", "--workers", "1", "--engine", "reference",
                 "--no-progress", "--out", str(out)]) == 0  # everything kept: nothing trains again
