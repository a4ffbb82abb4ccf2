"""The ``rvq`` command, called in-process, plus one run of the installed console script."""

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

import rvq
from cli_judge import CLEAN, cli, refuse
from rvq.cli.common import Parser
from rvq.cli.main import build_parser, main


def test_funcmax_json(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["funcmax", "--agent", "srrv", "--eta", "0.2", "--evals", "200", "--seeds", "10",
                 "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("agent", "eta", "evals", "seeds", "success_rate"):
        assert key in summary
    assert (summary["agent"], summary["eta"], summary["evals"], summary["seeds"]) == ("srrv", 0.2, 200, 10)
    assert 0.0 <= summary["success_rate"] <= 1.0
    assert summary["successes"] == round(summary["success_rate"] * 10)
    assert json.loads(captured.out) == summary  # stdout carries exactly the same JSON
    png = out / "funcmax.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_funcmax_flags_config_file_and_overrides_layer(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text('agent = "random"\neta = 0.1\nevals = 50\nseeds = 3\n')
    out = tmp_path / "out"
    # file < explicit flag < --set
    code = main(["funcmax", "--config", str(config), "--evals", "80", "--set", "seeds=4", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["agent"], summary["eta"], summary["evals"], summary["seeds"]) == ("random", 0.1, 80, 4)


def test_funcmax_without_json_prints_nothing_on_stdout(tmp_path, capsys):
    code = main(["funcmax", "--evals", "20", "--seeds", "2", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == 0 and captured.out == ""
    assert "summary.json" in captured.err
    assert (tmp_path / "summary.json").is_file()


def malformed_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("eta = = 0.2\n[unclosed\n")
    return str(path)


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--eta", "0"], "eta"),
        (["--eta", "-1"], "eta"),
        (["--set", "nope=1"], "nope"),
        (["--set", "evals=abc"], "evals"),
        (["--set", "low=0"], "low"),
        (["--set", "novalue"], "novalue"),
        (["--config", "missing.toml"], "missing.toml"),
        ("malformed", "bad.toml"),
    ],
)
def test_bad_input_is_one_line_and_code_2(tmp_path, extra, needle):
    if extra == "malformed":
        extra = ["--config", malformed_toml(tmp_path)]
    # run in tmp_path: missing.toml is looked up there, and a stray output would land there
    verdict = refuse(["funcmax", "--evals", "10", "--seeds", "1", "--out", tmp_path / "out", *extra], tmp_path, needle)
    assert verdict.outcome == CLEAN, str(verdict)


def _parsers(parser, path=("rvq",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def test_every_parser_gives_rvq_usage_errors():
    parsers = dict(_parsers(build_parser()))
    assert ("rvq", "config", "show") in parsers and ("rvq", "baseline", "compare") in parsers
    assert [" ".join(path) for path, p in parsers.items() if not isinstance(p, Parser)] == []


@pytest.mark.parametrize(
    "argv, needle, command",
    [
        ([], "COMMAND", "rvq"),
        (["walk"], "'walk'", "rvq"),
        (["funcmax", "--bogus"], "--bogus", "rvq funcmax"),
        (["funcmax", "--eta", "x"], "--eta", "rvq funcmax"),
        (["funcmax", "--out", ""], "--out", "rvq funcmax"),
        (["config"], "ACTION", "rvq config"),
        (["config", "show"], "task", "rvq config show"),
        (["config", "show", "bar", "extra"], "extra", "rvq config show"),
        (["baseline", "nowhere"], "'nowhere'", "rvq baseline"),
    ],
)
def test_usage_error_is_one_line_and_code_2(tmp_path, argv, needle, command):
    verdict = refuse(argv, tmp_path, needle)
    assert verdict.outcome == CLEAN, str(verdict)
    assert verdict.result.err.endswith(f" ({command} --help)\n")


@pytest.mark.parametrize("argv", [["--help"], ["funcmax", "--help"], ["config", "show", "--help"]])
def test_help_is_argparse_usage_on_stdout(tmp_path, argv):
    r = cli(argv, cwd=tmp_path)
    assert (r.code, r.err, r.exc) == (0, "", None)
    assert r.out.startswith(f"usage: {' '.join(['rvq', *argv[:-1]])} [-h]")


def test_console_script_version():
    script = Path(sys.executable).parent / "rvq"
    assert script.is_file()
    done = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert done.stdout.strip() == f"rvq {rvq.__version__}"
