"""The fuzz suite: every hostile input ends in one clean line and exit 2, or the safe behaviour.

Refusals are judged by tests/cli_judge.py. ``python tests/fuzz/tally.py -v`` runs the same
cases and counts each outcome.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cli_judge import CLEAN, refuse  # noqa: E402
from fuzz_bounds import BOUNDS_CLI_CASES, BOUNDS_FUNCTION_CASES  # noqa: E402
from fuzz_cases import CLI_CASES  # noqa: E402
from fuzz_folders import FUNCTION_CASES  # noqa: E402
from fuzz_harness import Workspace  # noqa: E402
from fuzz_paths import PATH_CASES, PATH_FUNCTION_CASES  # noqa: E402
from fuzz_signals import SIGNAL_CASES  # noqa: E402


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    return Workspace(tmp_path_factory.mktemp("fuzz_ws"))


REFUSALS = [*CLI_CASES, *PATH_CASES]
CASES = {**FUNCTION_CASES, **PATH_FUNCTION_CASES, **SIGNAL_CASES}


@pytest.mark.parametrize(("argv", "needle"), [c[1:] for c in REFUSALS], ids=[c[0] for c in REFUSALS])
def test_refused_in_one_line(ws, tmp_path, argv, needle):
    verdict = refuse(argv(ws, tmp_path), tmp_path, needle)  # an empty --out once meant the current folder
    assert verdict.outcome == CLEAN, str(verdict)


@pytest.mark.parametrize("case", list(CASES.values()), ids=list(CASES))
def test_case_is_clean(ws, tmp_path, case):
    assert case(ws, tmp_path) == CLEAN


@pytest.mark.parametrize(("argv", "needle"), [c[1:] for c in BOUNDS_CLI_CASES], ids=[c[0] for c in BOUNDS_CLI_CASES])
def test_sizes_shapes_and_flags_refused_in_one_line(ws, tmp_path, argv, needle):
    verdict = refuse(argv(ws, tmp_path), tmp_path, needle)
    assert verdict.outcome == CLEAN, str(verdict)


@pytest.mark.parametrize("case", list(BOUNDS_FUNCTION_CASES.values()), ids=list(BOUNDS_FUNCTION_CASES))
def test_library_bound_is_clean(ws, tmp_path, case):
    assert case(ws, tmp_path) == CLEAN


def test_the_suite_is_large_enough():
    assert len(CLI_CASES) + len(FUNCTION_CASES) >= 60
