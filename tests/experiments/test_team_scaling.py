"""The scaling experiment: its cells, their figures and verdicts, the table and the command."""

import json

import pytest

from rvq.cli.main import main
from rvq.errors import ConfigError
from rvq.experiments import team_scaling
from rvq.experiments.team_scaling import ScalingConfig, cell_row


def summary(greedy, aided, steps, ratios, seeds=None):
    return {"seeds": seeds or len(greedy), "episodes": 600, "optimal_steps": 33,
            "final_per_seed": {"greedy_success": greedy, "greedy_aided_success": aided, "greedy_steps": steps,
                               "greedy_step_ratio": ratios}}


def test_a_cells_rates_intervals_and_medians():
    row = cell_row(3, "rvq", "master-slave", summary([1.0, 0.0, 1.0, 1.0], [1.0] * 4, [40.0, None, 36.0, 50.0],
                                                     [40 / 33, None, 36 / 33, 50 / 33]))
    assert row["greedy_success"] == 0.75 and row["greedy_aided_success"] == 1.0
    assert row["greedy_ci"] == pytest.approx([0.3006, 0.9544], abs=1e-4)
    assert row["greedy_aided_ci"][1] == 1.0
    assert row["greedy_steps_median"] == 40.0 and row["greedy_step_ratio_median"] == pytest.approx(40 / 33)
    assert row["verdict"] == "short"
    assert team_scaling.table([row])[2].split(" | ")[4] == "0.75 (no interval under 5 seeds)"
    five = cell_row(3, "rvq", "master-slave", summary([1.0] * 5, [1.0] * 5, [40.0] * 5, [40 / 33] * 5))
    assert team_scaling.table([five])[2].split(" | ")[4] == "1.00 [0.57, 1.00]"


@pytest.mark.parametrize("n, wins, ratio, expected", [
    (3, 20, 1.2, "met"), (3, 20, 1.6, "missed"), (3, 10, 1.2, "missed"), (4, 19, 3.0, "met"),
    (4, 15, 1.0, "short"), (4, 16, 1.0, "met"), (3, 12, 1.0, "missed"), (6, 0, None, "no target"), (2, 20, 1.0, "no target")])
def test_verdicts_against_the_targets(n, wins, ratio, expected):
    greedy = [1.0] * wins + [0.0] * (20 - wins)
    ratios = [ratio if g else None for g in greedy]
    row = cell_row(n, "q", "team-reward", summary(greedy, greedy, [33.0 * (ratio or 1)] * 20, ratios))
    assert row["verdict"] == expected


def test_bad_configs_fail_before_training():
    with pytest.raises(ConfigError, match="at least 2"):
        ScalingConfig(robots=(1, 3))
    with pytest.raises(ConfigError, match="scheme must be"):
        ScalingConfig(schemes=("all",))
    with pytest.raises(ConfigError, match="at least one"):
        ScalingConfig(agents=())
    with pytest.raises(ConfigError, match="give pretrain_master > 0 too"):
        ScalingConfig(freeze_master=True)


def test_the_command_trains_each_cell_and_resumes(tmp_path, capsys):
    args = ["scaling", "--robots", "2,3", "--agents", "q", "--seeds", "1", "--trials", "2", "--max-cycles", "30",
            "--out", str(tmp_path / "s"), "--workers", "1", "--engine", "reference", "--no-progress", "--json"]
    assert main(args) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["n_robots"], r["agent"], r["scheme"]) for r in rows] == [(2, "q", "master-slave"), (3, "q", "master-slave")]
    assert (tmp_path / "s" / "n3-master-slave-q" / "agents" / "seed_000_robot_2.npz").is_file()
    table = (tmp_path / "s" / "scaling.md").read_text()
    assert table.count("\n") == 4
    assert "| 3 | master-slave, far side for the chain | q | 1 | 0.00 (no interval under 5 seeds) |" in table
    stamp = (tmp_path / "s" / "n3-master-slave-q" / "summary.json").stat().st_mtime_ns
    assert main(args) == 0  # complete cells are read back, not retrained
    assert json.loads(capsys.readouterr().out) == rows
    assert (tmp_path / "s" / "n3-master-slave-q" / "summary.json").stat().st_mtime_ns == stamp
    assert team_scaling.cell_name(3, "q", "master-slave") == "n3-master-slave-q"
    assert main([*args, "--seeds", "2"]) == 0  # another budget: the cells are trained anew
    assert [r["seeds"] for r in json.loads(capsys.readouterr().out)] == [2, 2]


def test_bad_sizes_are_one_line_errors(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["scaling", "--robots", "2,x"])
    assert exit_.value.code == 2 and "team sizes" in capsys.readouterr().err


def test_the_follower_reward_and_the_frozen_master_reach_the_chains_only():
    cfg = ScalingConfig(robots=(2, 3), agents=("q",), seeds=1, trials=2, pretrain_master=1,
                        follower_reward="close", freeze_master=True)
    two, three = cfg.bar_config(2, "q", "master-slave"), cfg.bar_config(3, "q", "master-slave")
    assert two.env.follower_reward == "link" and three.env.follower_reward == "close"
    assert two.freeze_master and three.freeze_master and three.pretrain_master == 1
    row = cell_row(3, "q", "master-slave", summary([0.0] * 5, [0.0] * 5, [None] * 5, [None] * 5))
    row.update(follower_reward="close", freeze_master=True, pretrain_master=1)
    assert team_scaling.table_rows([row])[0][1] == "master-slave, master first (1), then frozen, close followers"
    with pytest.raises(ConfigError, match="follower_reward must be"):
        ScalingConfig(robots=(3,), follower_reward="ahead")


def test_the_commands_defaults_are_the_configs():
    from rvq.cli.main import build_parser

    args = build_parser().parse_args(["scaling"])
    defaults = ScalingConfig()
    for name in ("robots", "agents", "schemes", "seeds", "trials", "pretrain_master", "eval_every", "max_cycles",
                 "follower_reward", "freeze_master", "far_side", "base_seed"):
        assert getattr(args, name) == getattr(defaults, name), name
