"""``@rule`` records the functions the compiled engine compiles, and changes nothing else."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rvq.rule import RULES, rule


def test_a_rule_is_returned_unchanged_and_recorded_with_its_reach():
    def plain(x):
        return x + 1

    def big(x):
        return x * 2

    try:
        assert rule(plain) is plain and rule(reach="called")(big) is big
        assert RULES[plain] == "inlined" and RULES[big] == "called"
        assert plain(1) == 2 and big(2) == 4
    finally:
        RULES.pop(plain, None)
        RULES.pop(big, None)


def test_an_unknown_reach_is_refused():
    with pytest.raises(ValueError, match="reach must be one of"):
        rule(reach="sometimes")


def test_the_rules_live_in_units_features_and_envs_which_import_no_numba():
    code = ("import sys, rvq.envs.bar_joint, rvq.envs.navigation, rvq.units.batch\n"
            "from rvq.rule import RULES\n"
            "print(len(RULES), sorted({f.__module__.split('.')[1] for f in RULES}), 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split(None, 1)
    assert int(out[0]) >= 80
    assert out[1].strip() == "['envs', 'features', 'units'] False"


def test_fast_rules_imports_reach_every_rule():
    """Importing every module of units/, features/ and envs/ records no rule that rvq.compiled.rules's own
    imports left out: a rule there would not be compiled, and a kernel calling it would not type."""
    pytest.importorskip("numba")
    code = ("import importlib, pkgutil\n"
            "import rvq.compiled.rules\n"
            "from rvq.rule import RULES\n"
            "before = len(RULES)\n"
            "for name in ('rvq.units', 'rvq.features', 'rvq.envs'):\n"
            "    for info in pkgutil.walk_packages(importlib.import_module(name).__path__, name + '.'):\n"
            "        importlib.import_module(info.name)\n"
            "print(before, len(RULES))")
    before, after = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                   check=True).stdout.split()
    assert before == after
