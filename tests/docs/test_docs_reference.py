"""The guide's generated reference pages (docs/hooks/generated.py, which the build runs) are the code's own text."""

import importlib.util
from pathlib import Path

import pytest

from rvq.cli import config_show
from rvq.cli.main import build_parser

HOOK = Path(__file__).resolve().parents[2] / "docs" / "hooks" / "generated.py"


@pytest.fixture(scope="module")
def generated():
    spec = importlib.util.spec_from_file_location("generated", HOOK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_config_page_is_every_task_as_config_show_prints_it(generated):
    page = generated.markdown_for("# Keys\n\n<!-- rvq:config-show -->\n", "reference/config.md")
    assert "<!--" not in page and page.startswith("# Keys\n\n## `rvq config show navigation`\n")
    sections = page.split("## `rvq config show ")[1:]
    assert [s.split("`")[0] for s in sections] == list(config_show.TASKS)
    for task, section in zip(config_show.TASKS, sections):
        block = section.split("```text\n")[1].split("\n```")[0]
        assert max((len(line) for line in block.splitlines() if line.startswith("    ")), default=0) <= 80
        # the same words as the command prints, a docstring wrapped to the page's width
        assert block.split() == "\n".join(config_show.lines(task)).split()
        keys = [line for line in config_show.lines(task) if not line.startswith("    ")]
        assert [line for line in block.splitlines() if not line.startswith("    ")] == keys
    assert "rvq.alpha = " in page and "sac.learning_rate" in page


def test_the_cli_page_is_every_command_s_help(generated, monkeypatch):
    monkeypatch.setenv("COLUMNS", "40")
    page = generated.markdown_for("<!-- rvq:cli-help -->", "reference/cli.md")
    commands = generated.subcommands(build_parser())
    assert {"train", "reproduce", "config", "watch"} <= set(commands)
    for name in commands:
        assert f"## `rvq {name}`\n\n```text\nusage: rvq {name}" in page
    assert "## `rvq config show`\n" in page and "--episodes" in page
    # the page's width is its own, whatever the terminal that builds it
    assert max(len(line) for line in page.splitlines()) > 60
    assert generated.os.environ["COLUMNS"] == "40"


def test_an_unknown_marker_fails_the_build_naming_the_page(generated):
    with pytest.raises(ValueError, match=r"reference/x.md: unknown generated block 'keys' \(known: config-show"):
        generated.markdown_for("<!-- rvq:keys -->", "reference/x.md")
    assert generated.markdown_for("text <!-- rvq:config-show --> inline", "x.md") == "text <!-- rvq:config-show --> inline"
