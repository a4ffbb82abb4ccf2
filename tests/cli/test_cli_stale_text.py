"""Text the command line prints or the docs say, held to what the code does."""

import ast
import contextlib
import io
import re
from pathlib import Path

from rvq.cli.main import build_parser, main
from rvq.experiments.gym_task import GymTaskConfig
from rvq.experiments.navigation import NavigationConfig

ROOT = Path(__file__).resolve().parents[2]


def call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_a_run_without_any_success_prints_dashes_not_none(tmp_path):
    # 3 steps per episode cannot reach the goal: every median is missing
    out = tmp_path / "never"
    code, _, err = call(["train", "navigation", "--agent", "q4", "--seeds", "1", "--episodes", "2", "--set",
                         "eval_every=1", "--set", "env.max_episode_steps=3", "--set", "eval_epsilon_episodes=1",
                         "--engine", "reference", "--workers", "1", "--no-progress", "--out", str(out)])
    assert code == 0 and "None" not in err
    assert "median greedy steps -" in err and "median first success episode -;" in err
    code, table, _ = call(["plot", str(out), "--out", str(tmp_path / "figs")])
    assert code == 0 and "None" not in table and " - |" in table.splitlines()[2]


def test_train_help_gives_each_tasks_seed_default():
    train = build_parser()._subparsers._group_actions[0].choices["train"]
    text = " ".join(train.format_help().split())
    assert f"default {NavigationConfig().seeds}; gym tasks {GymTaskConfig().seeds}" in text


def test_docs_name_only_commands_that_exist():
    commands = set(build_parser()._subparsers._group_actions[0].choices)
    for doc in ["README.md", *(p.relative_to(ROOT) for p in (ROOT / "docs").glob("*.md"))]:
        text = (ROOT / doc).read_text()
        assert "rvq demo" not in text, doc  # make demo is the target; rvq has no demo command
    assert "demo" not in commands


def test_install_wording_installs_from_a_checkout_never_from_the_index():
    # rvq is not on the package index: 'pip install rvq[...]' would fetch whatever holds the name there
    texts = {p: p.read_text() for p in [ROOT / "README.md", *(ROOT / "docs").glob("*.md"),
                                         *(ROOT / "src" / "rvq").rglob("*.py")]}
    # rvq.compiled's docstring and rvq.vector's numba message are their owners' to reword (not this change's)
    elsewhere = {ROOT / "src" / "rvq" / "compiled" / "__init__.py", ROOT / "src" / "rvq" / "vector" / "base.py"}
    for path, text in texts.items():
        if path in elsewhere:
            continue
        for quote in ("'", '"', ""):
            assert f"pip install {quote}rvq[" not in text, path
    assert "pip install -e '.[baselines]'" in (ROOT / "docs" / "baselines.md").read_text()
    readme = (ROOT / "README.md").read_text()
    assert ". .venv/bin/activate" in readme and ".venv/bin/rvq" in readme


TRACKER = re.compile(r"\b(issues?|sessions?|branch(es)?|engineers?|helpers?|tracker|ticket)\b|#\d+\b", re.I)
"""Words of a work log, which no explanation a user reads leans on: each stands on its own."""


def _parsers(parser, path=("rvq",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(getattr(action, "choices", None), dict):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def test_no_help_and_no_config_docstring_names_a_tracker():
    for path, parser in _parsers(build_parser()):
        assert TRACKER.findall(parser.format_help()) == [], " ".join(path)
    for task in ("navigation", "bar", "funcmax", "gym:Pendulum-v1"):
        code, shown, _ = call(["config", "show", task])
        assert code == 0 and TRACKER.findall(shown) == [], task
    # every string in the body of a dataclass: its docstring and its fields'
    for path in (ROOT / "src" / "rvq").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and any("dataclass" in ast.unparse(d) for d in node.decorator_list):
                for item in node.body:
                    if isinstance(item, ast.Expr) and isinstance(item.value, ast.Constant) and \
                            isinstance(item.value.value, str):
                        assert TRACKER.findall(item.value.value) == [], f"{path.name}: {node.name}"
