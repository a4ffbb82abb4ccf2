"""The guide's pages do what they say: every Python block runs and prints what the page shows, every
command line runs (at a tiny budget), and the run folder the page describes is the one a run writes.

Each page runs in a folder of its own, as a reader would in an empty folder: a block titled with a
file name (``corridor.py``, ``my_field.toml``) is saved there, any other Python block runs there as a script, and a
``text`` block titled "It prints" right after a block is what that block must print.
"""

import csv
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import rvq

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SNIPPETS = DOCS / "snippets"
SRC = Path(rvq.__file__).resolve().parents[1]  # the rvq these tests import, not another checkout's
SCRIPT = Path(sys.executable).parent / "rvq"
# the explanation and results pages, in the guide as they were written before it; every other page is the guide's
AS_WRITTEN = {"architecture.md", "baselines.md", "gym.md", "performance.md", "reproduction.md"}
GUIDE = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if str(p.relative_to(DOCS)) not in AS_WRITTEN)
FILE_NAME = re.compile(r"[\w.-]+\.\w+")  # a block titled so is a file the page's other blocks use
FENCE = re.compile(r'^```(\w+)(?: title="([^"]*)")?\n(.*?)^```$', re.M | re.S)
INCLUDE = re.compile(r'^--8<-- "([^"]+)"$', re.M)
# lines of a page's shell blocks that set the machine up rather than use rvq: `make demo` is the
# whole paper on small budgets, which the Makefile and CI run apart
SETUP_LINES = {"make demo", ". .venv/bin/activate"}
TINY = {"--seeds": "1", "--episodes": "2"}


def blocks(page: str) -> list[tuple[str, str, str]]:
    """(language, title, text) of each fenced block of ``page``, its included files filled in."""
    def included(match: re.Match) -> str:
        return snippet(match.group(1))

    return [(lang, title or "", INCLUDE.sub(included, body.rstrip("\n")))
            for lang, title, body in FENCE.findall((DOCS / page).read_text())]


def snippet(name: str) -> str:
    return (SNIPPETS / name).read_text().rstrip("\n")


def environ() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [env.get("PYTHONPATH")])])
    return env


def run(argv: list[str], folder: Path) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=folder, env=environ(), capture_output=True, text=True, timeout=600)


def tiny(line: str) -> list[str]:
    """A page's ``rvq`` line at the smallest budget: one seed of two episodes for a training run."""
    words = shlex.split(line, comments=True)
    if words[1] == "train":
        for flag, value in TINY.items():
            if flag in words:
                words[words.index(flag) + 1] = value
            else:
                words += [flag, value]
        words += ["--set", "eval_episodes=1", "--no-progress", "--workers", "1"]
    return [str(SCRIPT), *words[1:]]


def shell_lines(page: str) -> list[str]:
    lines = [line.split("#")[0].strip() for lang, _, body in blocks(page) if lang == "sh" for line in body.splitlines()]
    return [line for line in lines if line]


@pytest.mark.parametrize("page", GUIDE)
def test_every_python_block_of_a_page_runs_and_prints_what_the_page_shows(page, tmp_path):
    found = blocks(page)
    for i, (lang, title, body) in enumerate(found):
        if FILE_NAME.fullmatch(title):
            (tmp_path / title).write_text(body + "\n")
            continue
        if lang != "python":
            continue
        done = run([sys.executable, "-c", body], tmp_path)
        assert done.returncode == 0, f"{page}, block {i + 1}:\n{done.stderr[-3000:]}"
        after = found[i + 1] if i + 1 < len(found) else None
        if after is not None and after[:2] == ("text", "It prints"):
            assert done.stdout == after[2] + "\n", f"{page}, block {i + 1} printed something else"


def test_the_getting_started_page_has_its_blocks_and_included_files():
    found = blocks("getting-started.md")
    titles = [title for lang, title, _ in found if lang == "python"]
    assert titles == ["", "corridor.py", ""]
    assert [body for _, title, body in found if title == "corridor.py"] == [snippet("corridor.py")]
    assert sum(1 for lang, title, _ in found if (lang, title) == ("text", "It prints")) == 2


@pytest.fixture(scope="module")
def corridor_run(tmp_path_factory):
    """Every command line of the getting-started page, in order, in the folder that holds corridor.py."""
    folder = tmp_path_factory.mktemp("corridor")
    (folder / "corridor.py").write_text((SNIPPETS / "corridor.py").read_text())
    lines = [line for line in shell_lines("getting-started.md") if line not in SETUP_LINES]
    unknown = [line for line in lines if not line.startswith("rvq ")]
    assert unknown == [], "a command line of the page that this test does not run"
    return folder, [(line, run(tiny(line), folder)) for line in lines]


def test_the_getting_started_command_lines_run_at_a_tiny_budget(corridor_run):
    folder, runs = corridor_run
    assert [line.split()[1] for line, _ in runs] == ["train", "plot"]
    for line, done in runs:
        assert done.returncode == 0, f"{line}:\n{done.stderr[-3000:]}"
        assert "rvq: error" not in done.stderr
    summary = (folder / "results" / "corridor" / "summary.json").read_text()
    assert '"env_id": "corridor:Corridor-v0"' in summary and '"seeds": 1' in summary


def table_rows(page: str, header: str) -> dict[str, str]:
    """The rows of the table under the header row ``header``: first cell (without backticks) -> second."""
    text = (DOCS / page).read_text()
    table = text[text.index(header + "\n"):].split("\n\n")[0].splitlines()[2:]
    cells = [[c.strip() for c in row.strip("|").split("|")] for row in table]
    return {c[0].strip("`"): c[1] for c in cells}


def test_the_run_folder_page_names_the_files_and_columns_a_run_writes(corridor_run):
    folder, _ = corridor_run
    out = folder / "results" / "corridor"
    written = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    files = table_rows("reference/run-folder.md", "| file | what it holds |")
    assert written == sorted(name.replace("NNN", "000") for name in files)
    columns = table_rows("reference/run-folder.md", "| file | columns |")
    for name in ("episodes.csv", "checkpoints.csv"):
        with open(out / name, newline="") as f:
            header = next(csv.reader(f))
        assert ", ".join(f"`{c}`" for c in header) == columns[name]
