"""``rvq train``, ``rvq plot`` and ``rvq transfer``, called in-process: outputs and user errors."""

import contextlib
import io
import json

import pytest

from rvq.cli.main import main

PNG = b"\x89PNG\r\n\x1a\n"
NAV = ["--seeds", "2", "--episodes", "20", "--set", "eval_every=10", "--set", "env.max_episode_steps=100",
       "--engine", "reference", "--workers", "1", "--no-progress"]
BAR = ["--seeds", "2", "--trials", "3", "--set", "env.max_cycles=60", "--set", "eval_epsilon_episodes=2",
       "--workers", "1", "--no-progress"]


def call(argv):
    """main(argv) with its stdout and stderr captured (for module-scoped fixtures, where capsys is not)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def strict(text):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in JSON output"))


@pytest.fixture(scope="module")
def nav_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_nav") / "run"
    return out, call(["train", "navigation", "--agent", "q4", *NAV, "--out", str(out), "--json"])


@pytest.fixture(scope="module")
def bar_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_bar") / "run"
    return out, call(["train", "bar", "--agent", "rvq", *BAR, "--pretrain-master", "2", "--out", str(out), "--json"])


def test_train_navigation_prints_the_summary_it_writes(nav_run):
    out, (code, stdout, stderr) = nav_run
    assert code == 0, stderr
    written = strict((out / "summary.json").read_text())
    assert strict(stdout) == written
    assert (written["experiment"], written["agent"], written["seeds"], written["episodes"]) == ("navigation", "q4", 2, 20)
    assert [c["episode"] for c in written["checkpoints"]] == [10, 20]
    for name in ("config.toml", "episodes.csv", "checkpoints.csv", "agents/seed_000.npz", "agents/seed_001.npz"):
        assert (out / name).is_file(), name
    assert len((out / "episodes.csv").read_text().splitlines()) == 1 + 2 * 20
    # one line on stderr names the agent, the minimum and the folder
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("q4: greedy success") and "geometric minimum 39" in line and str(out) in line


def test_train_without_json_keeps_stdout_empty(tmp_path, capsys):
    code = main(["train", "navigation", "--agent", "q8", "--seeds", "1", "--episodes", "2",
                 "--set", "env.max_episode_steps=10", "--engine", "reference", "--workers", "1", "--no-progress",
                 "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == 0 and captured.out == ""
    assert strict((tmp_path / "summary.json").read_text())["agent"] == "q8"


def test_flags_config_file_and_overrides_layer(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text('agent = "srv"\nseeds = 3\nepisodes = 9\n[env]\nlayout = "empty"\nmax_episode_steps = 7\n')
    out = tmp_path / "out"
    # file < explicit flags < --set
    code = main(["train", "navigation", "--config", str(config), "--seeds", "1", "--episodes", "5", "--set", "episodes=3",
                 "--set", "eval_every=3", "--engine", "reference", "--workers", "1", "--no-progress",
                 "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["agent"], summary["seeds"], summary["episodes"]) == ("srv", 1, 3)
    toml = (out / "config.toml").read_text()
    assert 'layout = "empty"' in toml and "max_episode_steps = 7" in toml


def test_plot_navigation(nav_run, capsys):
    out, (code, _, _) = nav_run
    assert code == 0
    assert main(["plot", str(out)]) == 0
    captured = capsys.readouterr()
    for name in ("greedy_paths.png", "learning_curves.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    table = (out / "summary.md").read_text()
    assert captured.out == table
    lines = table.strip().splitlines()
    assert lines[0].startswith("| run | seeds | greedy success") and len(lines) == 3
    assert lines[2].startswith("| q4 | 2 | ")
    assert "summary.md" in captured.err


def test_plot_to_another_folder_side_by_side(nav_run, tmp_path, capsys):
    out, _ = nav_run
    assert main(["plot", str(out), str(out), "--out", str(tmp_path / "figs")]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 4  # header, rule, two runs
    assert (tmp_path / "figs" / "greedy_paths.png").read_bytes()[:8] == PNG


def test_train_bar_plot_and_transfer(bar_run, tmp_path, capsys):
    out, (code, stdout, stderr) = bar_run
    assert code == 0, stderr
    written = strict((out / "summary.json").read_text())
    assert strict(stdout) == written
    assert (written["experiment"], written["episodes"], written["pretrain_master"]) == ("bar", 3, 2)
    assert written["episode_unit"] == "trial" and written["optimal_steps"] == 33
    for seed in (0, 1):
        for role in ("master", "slave"):
            assert (out / "agents" / f"seed_{seed:03d}_{role}.npz").is_file()

    assert main(["plot", str(out)]) == 0
    captured = capsys.readouterr()
    for name in ("bar_traces.png", "learning_curves.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    assert captured.out == (out / "summary.md").read_text()

    target = tmp_path / "long"
    code = main(["transfer", str(out), "--trials", "2", "--workers", "1", "--no-progress", "--out", str(target),
                 "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = strict((target / "transfer.json").read_text())
    assert strict(captured.out) == data["summary"]
    assert data["summary"]["bar_scale"] == 1.5 and data["summary"]["fine_tune_trials"] == 2
    assert {"zero_shot", "fine_tuned", "fresh"} <= set(data["summary"])
    assert captured.err.strip().startswith("bar x1.5: zero-shot greedy")


def test_transfer_default_folder_and_zero_trials(bar_run, capsys):
    out, _ = bar_run
    assert main(["transfer", str(out), "--trials", "0", "--bar-scale", "1.25", "--workers", "1", "--no-progress"]) == 0
    assert capsys.readouterr().out == ""
    data = strict((out / "transfer-1.25" / "transfer.json").read_text())
    assert "fine_tuned" not in data["summary"] and data["summary"]["bar_scale"] == 1.25


def test_set_on_one_key_of_an_agent_table_keeps_the_rest(tmp_path, capsys):
    # the bar's slave table has its own defaults (a 5-D grid, 8 commands, the stuck target): a --set must not reset them
    code = main(["train", "bar", "--seeds", "1", "--trials", "1", "--set", "env.max_cycles=5",
                 "--set", "eval_epsilon_episodes=1", "--set", "slave.rvq.alpha=0.3", "--workers", "1",
                 "--no-progress", "--out", str(tmp_path)])
    assert code == 0, capsys.readouterr().err
    from rvq.agents import load_agent

    slave = load_agent(tmp_path / "agents" / "seed_000_slave.npz")
    assert slave.config.alpha == 0.3
    assert slave.config.grid == (9, 5, 5, 5, 5) and slave.config.commands == 8 and slave.config.q_features == "fcmac"
    assert slave.config.stuck_target == "repeat"


# --- user errors: exit code 2 and one line naming the problem ----------------------------------


def layout_file(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


MALFORMED = "start = [60, 250\ngoal = = 3\n"
START_IN_OBSTACLE = ('start = [440, 250]\ngoal = [800, 200, 870, 300]\n'
                     'obstacles = [[400, 80, 480, 380]]\n')


def nav(*extra):
    return ["train", "navigation", "--seeds", "1", "--episodes", "2", "--set", "env.max_episode_steps=5",
            "--engine", "reference", "--workers", "1", "--no-progress", *extra]


def bar_args(*extra):
    return ["train", "bar", "--seeds", "1", "--set", "env.max_cycles=5", "--workers", "1", "--no-progress", *extra]


@pytest.mark.parametrize("argv, needles", [
    (nav("--agent", "nope"), ["agent", "'nope'"]),
    (nav("--layout", "nope"), ["unknown layout 'nope'"]),
    (nav("--layout", "{malformed}"), ["malformed TOML", "bad_layout.toml"]),
    (nav("--layout", "{inside}"), ["start", "inside obstacle 0"]),
    (nav("--set", "rvq.alpha=2"), ["rvq.alpha", "[0, 1]"]),
    (nav("--set", "nosuchkey=1"), ["unknown config key 'nosuchkey'"]),
    (nav("--set", "env.step_length=-3"), ["step_length"]),
    (nav("--set", "episodes=0"), ["episodes"]),
    (nav("--config", "missing.toml"), ["config file not found", "missing.toml"]),
    (nav("--trials", "3"), ["--trials", "bar"]),
    (["train", "nosuchtask", "--seeds", "1", "--episodes", "1", "--no-progress"], ["unknown task 'nosuchtask'"]),
    (bar_args("--trials", "1", "--episodes", "5"), ["--trials"]),
    (bar_args("--trials", "1", "--agent", "q4"), ["agent", "'q4'"]),
    (bar_args("--trials", "1", "--layout", "nope"), ["nope"]),
    (bar_args("--trials", "1", "--set", "env.slave_observation=relative"),
     ["slave.rvq.grid has 5 entries", "observes 4 numbers", "--set slave.rvq.grid=[5,5,5,5]"]),
    (["plot", "{empty}"], ["summary.json"]),
    (["plot", "{missing_dir}"], ["no such folder"]),
    (["transfer", "{empty}", "--trials", "0", "--no-progress"], ["rvq train bar"]),
    (["transfer", "{empty}", "--trials", "-1"], ["--trials"]),
    (["transfer", "{empty}", "--bar-scale", "0"], ["--bar-scale"]),
])
def test_bad_input_is_one_line_and_code_2(tmp_path, capsys, monkeypatch, argv, needles):
    monkeypatch.chdir(tmp_path)  # relative files are looked up here, stray outputs would land here
    (tmp_path / "empty").mkdir()
    fill = {"{malformed}": layout_file(tmp_path, "bad_layout.toml", MALFORMED),
            "{inside}": layout_file(tmp_path, "inside.toml", START_IN_OBSTACLE),
            "{empty}": str(tmp_path / "empty"), "{missing_dir}": str(tmp_path / "nowhere")}
    argv = [fill.get(a, a) for a in argv]
    if argv[0] == "train":
        argv += ["--out", str(tmp_path / "out")]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("rvq: error: ")
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert "Traceback" not in captured.err
    assert captured.out == ""
    assert not (tmp_path / "out" / "summary.json").exists()
    assert sorted(p.name for p in (tmp_path / "empty").iterdir()) == []
