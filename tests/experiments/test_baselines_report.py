"""The baselines section of ``rvq reproduce``'s report, on hand-written baseline folders (no torch)."""

import contextlib
import io
import sys

import pytest

from rvq.cli.main import main
from rvq.errors import ConfigError
from rvq.experiments import bar, navigation
from rvq.experiments.bar import BarConfig, BarEnvConfig
from rvq.experiments.navigation import NavigationConfig, NavigationEnvConfig
from rvq.report import baselines as baselines_report
from rvq.report.document import to_markdown
from rvq.report.env_steps import from_output_folder


def call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def report_runs(tmp_path_factory):
    """Tiny rvq runs in a report folder, as rvq reproduce keeps them (summaries with their folders)."""
    out = tmp_path_factory.mktemp("report")
    nav_cfg = NavigationConfig(agent="q4", seeds=2, episodes=20, eval_every=10,
                               env=NavigationEnvConfig(max_episode_steps=100))
    nav = navigation.run(nav_cfg, out / "navigation" / "q4", workers=1, engine="reference", progress=False)
    nav["folder"] = out / "navigation" / "q4"
    bar_cfg = BarConfig(agent="rvq", seeds=2, trials=3, eval_every=3, eval_epsilon_episodes=2,
                        pretrain_master=2, env=BarEnvConfig(max_cycles=60))
    team = bar.run(bar_cfg, out / "bar" / "rvq", workers=1, engine="reference", progress=False)
    team["folder"] = out / "bar" / "rvq"
    return out, {"navigation": {"q4": nav}, "bar": {"rvq master first": team}}


def tables(blocks):
    return [(b[1], b[2]) for b in blocks if b[0] == "table"]


def test_without_baselines_the_section_says_plainly_none_was_run(report_runs):
    out, mine = report_runs
    blocks = baselines_report.section(out, mine, None, "rvq reproduce --quick")
    text = to_markdown(blocks)
    assert "**Not run**" in text and "no baseline number here" in text
    assert tables(blocks) == []  # nothing that could pass for a measurement
    assert "rvq baseline navigation --algo $algo" in text and "rvq reproduce --baselines baselines" in text
    assert "download.pytorch.org/whl/cpu" in text
    # docs/baselines.md's measured figures are not copied in (its SAC wall clock, TD3's ratio)
    assert "2456" not in text and "1.073" not in text


def test_baseline_folders_stand_beside_the_reports_runs(report_runs, fake_baseline, tmp_path):
    out, mine = report_runs
    root = tmp_path / "baselines"
    fake_baseline(root / "nav-sac", env={"max_episode_steps": 100})
    fake_baseline(root / "nav-td3", algo="td3")  # the default 500 steps per episode: not like for like
    fake_baseline(root / "deeper" / "bar-ppo", task="bar", algo="ppo", env={"max_cycles": 60})
    blocks = baselines_report.section(out, mine, root, "rvq reproduce --quick --baselines baselines")
    (nav_header, nav_rows), (bar_header, bar_rows) = tables(blocks)
    assert nav_header == bar_header == baselines_report.HEADER
    assert [r[0] for r in nav_rows] == ["q4", "SAC (SB3)", "TD3 (SB3)"]
    assert [r[0] for r in bar_rows] == ["rvq master first", "PPO (SB3)"]
    # a baseline row: the hand-written folder's figures (tests/conftest.py)
    assert nav_rows[1][2:] == [2, "3000", "3000 / 3000", "2500", "1.00", "1.150", "240.0"]
    assert bar_rows[1][1] == f"`{root / 'deeper' / 'bar-ppo'}`"
    # an rvq row: the same yardstick, computed from its own folder
    figures = from_output_folder(mine["navigation"]["q4"]["folder"])
    shown = ["never" if v is None else f"{v:.0f}" for v in (figures["env_steps_to_greedy_success_095"],
                                                           figures["env_steps_to_greedy_success_095_held"])]
    q4 = nav_rows[0]
    assert q4[1] == "`navigation/q4`" and q4[4] == " / ".join(shown)
    assert q4[8].endswith(" (1 worker, reference engine)") and float(q4[8].split()[0]) > 0
    assert bar_rows[0][8].endswith(" (1 worker, reference engine)")
    text = to_markdown(blocks)
    assert "`nav-td3`: env.max_episode_steps = 500 (rvq's runs: 100)" in text
    assert "`nav-sac`" not in text.split("**Not the same environment settings**")[1].split("\n")[0]
    assert "Every bar baseline ran on the environment settings" in text
    assert "pretrain_master" in text  # rvq's uncounted pretraining steps are named
    assert f"rvq baseline navigation --config {root / 'nav-sac' / 'config.toml'}" in text
    assert "rvq reproduce --quick --baselines baselines   # this report" in text
    for task in ("navigation", "bar"):
        assert (out / "figures" / f"baselines_{task}.png").read_bytes()[:4] == b"\x89PNG"


def test_a_task_without_baselines_says_so(report_runs, fake_baseline, tmp_path):
    out, mine = report_runs
    fake_baseline(tmp_path / "b" / "nav-sac")
    text = to_markdown(baselines_report.section(out, mine, tmp_path / "b", "rvq reproduce"))
    assert "No `rvq baseline bar` folder under" in text


def test_find_baselines_skips_rvq_folders_and_rejects_a_folder_without_any(report_runs, fake_baseline, tmp_path):
    out, _ = report_runs
    with pytest.raises(ConfigError, match="no output folder of 'rvq baseline' in it"):
        baselines_report.find_baselines(out)  # only rvq train's folders
    with pytest.raises(ConfigError, match="no such folder"):
        baselines_report.find_baselines(tmp_path / "missing")
    fake_baseline(tmp_path / "b" / "nav-sac")
    assert baselines_report.find_baselines(tmp_path / "b") == {"navigation": [tmp_path / "b" / "nav-sac"]}


def test_reproduce_rejects_bad_baseline_options_before_training(tmp_path, monkeypatch):
    out = tmp_path / "report"
    code, _, stderr = call(["reproduce", "--quick", "--out", str(out), "--baselines", str(tmp_path / "missing")])
    assert code == 2 and stderr == f"rvq: error: --baselines {tmp_path / 'missing'}: no such folder\n"
    (tmp_path / "empty").mkdir()
    code, _, stderr = call(["reproduce", "--quick", "--out", str(out), "--baselines", str(tmp_path / "empty")])
    assert code == 2 and "no output folder of 'rvq baseline'" in stderr and stderr.count("\n") == 1
    # None in sys.modules makes `import stable_baselines3` fail, as where the extra is not installed
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    code, _, stderr = call(["reproduce", "--quick", "--out", str(out), "--run-baselines"])
    assert code == 2 and stderr.startswith("rvq: error: deep baselines need the extra") and stderr.count("\n") == 1
    assert not out.exists()
    with pytest.raises(SystemExit) as exit_info:
        main(["reproduce", "--baselines", str(tmp_path), "--run-baselines"])
    assert exit_info.value.code == 2


def test_the_section_reads_baseline_folders_without_torch(report_runs, fake_baseline, tmp_path):
    import subprocess

    out, mine = report_runs
    root = fake_baseline(tmp_path / "b" / "nav-sac").parent
    folder = mine["navigation"]["q4"]["folder"]
    code = ("import sys, json; from pathlib import Path;"
            "from rvq.report import baselines as baselines_report; from rvq.experiments import reproduce; import rvq.cli.reproduce;"
            f"s = json.loads(Path({str(folder / 'summary.json')!r}).read_text()); s['folder'] = Path({str(folder)!r});"
            f"blocks = baselines_report.section(Path({str(out)!r}), {{'navigation': {{'q4': s}}}}, Path({str(root)!r}), 'x');"
            "assert any(b[0] == 'table' for b in blocks);"
            "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"
