"""``rvq plot`` on a mix of ``rvq train`` and ``rvq baseline`` folders, without torch.

The baseline folder is written by hand (tests/conftest.py); tests/baselines plots real ones.
"""

import contextlib
import io
import subprocess
import sys

import numpy as np
import pytest

from rvq.cli.main import main
from rvq.report.env_steps import checkpoint_env_steps, from_output_folder

PNG = b"\x89PNG\r\n\x1a\n"
NAV = ["--seeds", "2", "--episodes", "20", "--set", "eval_every=10", "--set", "env.max_episode_steps=100",
       "--engine", "reference", "--workers", "1", "--no-progress"]


def call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def rvq_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot_mix") / "q4"
    code, _, stderr = call(["train", "navigation", "--agent", "q4", *NAV, "--out", str(out)])
    assert code == 0, stderr
    return out


@pytest.fixture
def without_sb3(monkeypatch):
    # None in sys.modules makes `import stable_baselines3` fail, as where the extra is not installed
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)


def test_checkpoints_on_env_steps(rvq_run, fake_baseline, tmp_path):
    baseline = fake_baseline(tmp_path / "sac")
    assert checkpoint_env_steps(baseline) == [1000.0, 2000.0, 3000.0]
    steps = np.loadtxt(rvq_run / "episodes.csv", delimiter=",", skiprows=1, usecols=(0, 2))
    cumulative = {s: np.cumsum(steps[steps[:, 0] == s, 1]) for s in (0, 1)}
    expected = [float(np.median([cumulative[s][e - 1] for s in (0, 1)])) for e in (10, 20)]
    assert checkpoint_env_steps(rvq_run) == expected


def test_plot_puts_rvq_and_a_baseline_on_one_chart(rvq_run, fake_baseline, tmp_path, without_sb3):
    baseline = fake_baseline(tmp_path / "sac")
    figs = tmp_path / "figs"
    code, stdout, stderr = call(["plot", str(rvq_run), str(baseline), "--out", str(figs)])
    assert code == 0, stderr
    for name in ("greedy_paths.png", "learning_curves.png"):
        assert (figs / name).read_bytes()[:8] == PNG, name
    # without the extra the baseline's greedy panel says what is missing; the rest is drawn
    assert "need the extra rvq[baselines]" in stderr
    lines = stdout.strip().splitlines()
    assert stdout == (figs / "summary.md").read_text() and len(lines) == 4
    assert "env steps to greedy success of 95% of seeds (first / held)" in lines[0]
    rvq_row, sac_row = ([cell.strip() for cell in line.strip("|").split("|")] for line in lines[2:])
    assert sac_row[:5] == ["SAC (SB3)", "2", "1.00", "-", "0.50"]
    assert sac_row[5] == "43.0 [42.0, 44.0]" and sac_row[6] == "1.150 [1.125, 1.175]"
    assert sac_row[8:] == ["3000", "3000 / 3000", "240.0"]
    figures = from_output_folder(rvq_run)

    def shown(v):
        return "never" if v is None else f"{v:.0f}"

    assert rvq_row[0] == "q4" and rvq_row[9] == (f"{shown(figures['env_steps_to_greedy_success_095'])} / "
                                                 f"{shown(figures['env_steps_to_greedy_success_095_held'])}")
    assert float(rvq_row[10]) > 0  # rvq train now records its wall clock too


def test_plot_of_a_bar_baseline(fake_baseline, tmp_path, without_sb3):
    baseline = fake_baseline(tmp_path / "bar-ppo", task="bar", algo="ppo")
    code, stdout, stderr = call(["plot", str(baseline)])
    assert code == 0, stderr
    for name in ("bar_traces.png", "learning_curves.png"):
        assert (baseline / name).read_bytes()[:8] == PNG, name
    assert stdout.strip().splitlines()[2].startswith("| PPO (SB3) | 2 | 1.00 | - |")


def test_plotting_rvq_folders_imports_neither_torch_nor_sb3(rvq_run, tmp_path):
    code = ("import sys; from rvq.cli.main import main;"
            f"assert main(['plot', {str(rvq_run)!r}, '--out', {str(tmp_path)!r}]) == 0;"
            "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"
    assert (tmp_path / "greedy_paths.png").is_file()


@pytest.mark.parametrize("content, message", [
    ('{"experiment": "navigation", "checkpoints": [], "final": {}}', "neither rvq train's nor rvq baseline's (no agent or algo)"),
    ('{"agent": "rvq"}', "neither rvq train's nor rvq baseline's (it lacks experiment, checkpoints or final)"),
    ("[1, 2]", "not a summary (a JSON object)"),
    ("{", "not valid JSON"),
])
def test_a_folder_that_is_neither_is_a_one_line_error(rvq_run, tmp_path, content, message):
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text(content)
    code, stdout, stderr = call(["plot", str(rvq_run), str(other), "--out", str(tmp_path / "figs")])
    assert code == 2 and stdout == ""
    assert stderr.startswith("rvq: error: ") and message in stderr and stderr.count("\n") == 1
    assert not (tmp_path / "figs" / "learning_curves.png").exists()


def test_a_folder_without_summary_names_both_commands(tmp_path):
    code, _, stderr = call(["plot", str(tmp_path)])
    assert code == 2 and stderr.count("\n") == 1
    assert "output folder of 'rvq train' or 'rvq baseline'" in stderr


def test_labels_given_or_derived_name_the_rows_and_legends(rvq_run, tmp_path):
    import json

    other = tmp_path / "q4-alpha"
    code, _, stderr = call(["train", "navigation", "--agent", "q4", *NAV, "--set", "q.alpha=0.25",
                            "--label", "q4 fast alpha", "--out", str(other)])
    assert code == 0, stderr
    assert json.loads((other / "summary.json").read_text())["label"] == "q4 fast alpha"

    def rows(*extra):
        code, stdout, stderr = call(["plot", str(rvq_run), str(other), "--out", str(tmp_path / "figs"), *extra])
        assert code == 0, stderr
        return [line.strip("|").split("|")[0].strip() for line in stdout.strip().splitlines()[2:]]

    # the unlabelled run is named by what sets it apart from the other q4 run
    first, second = rows()
    assert first.startswith("q4, q.alpha=") and "0.25" not in first and second == "q4 fast alpha"
    assert rows("--label", "A", "--label", "B") == ["A", "B"]
    code, _, stderr = call(["plot", str(rvq_run), str(other), "--label", "A"])
    assert code == 2 and "one per folder" in stderr
